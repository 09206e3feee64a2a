// srmpc ensemble select — automatic choice of a constraint ensemble (docs/robustness.md,
// "Choosing the ensemble"), in two modes:
//   --fronts: constraint members chosen from the Pareto fronts by the coverage of their k-step
//             prediction band on validation data from perturbed plants; writes a manifest;
//   --campaign: the smallest RNMPC_MZ zone ensemble of a finished campaign not significantly
//             worse than its best.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>

#include <tbb/task_arena.h>

#include "command.h"
#include "srmpc/common/error.h"
#include "srmpc/common/json_io.h"
#include "srmpc/common/json_reader.h"
#include "srmpc/narx/manifest.h"
#include "srmpc/rnmpc/robustness.h"
#include "srmpc/selection/ensemble_cover.h"

namespace srmpc::cli {
namespace {

namespace po = boost::program_options;

int SelectFromCampaign(const po::variables_map& vm) {
  const std::filesystem::path path =
      std::filesystem::path(vm["campaign"].as<std::string>()) / "robustness.json";
  const nlohmann::json report = ReadJsonFile(path);
  CheckSchema(report, "srmpc.robustness", rnmpc::kRobustnessSchemaVersion, path.string());
  const rnmpc::EnsembleChoice c =
      rnmpc::SelectEnsemble(report, vm["alpha"].as<double>(), path.string());
  if (vm["json"].as<bool>()) {
    nlohmann::json j = {
        {"best", c.best}, {"chosen", c.chosen}, {"alpha", vm["alpha"].as<double>()}};
    for (const auto& e : c.candidates) {
      if (e.key == c.chosen) j["ensemble"] = e.ensemble;
      j["candidates"].push_back({{"key", e.key},
                                 {"ensemble", e.ensemble},
                                 {"violation_episode_rate", e.rate},
                                 {"violation_episode_rate_ci95", {e.ci95.first, e.ci95.second}},
                                 {"solve_time_ms_mean", e.solve_mean_ms},
                                 {"mcnemar_p_vs_best", e.p_vs_best},
                                 {"acceptable", e.acceptable}});
    }
    PrintJson(j);
    return kExitOk;
  }
  for (const auto& e : c.candidates) {
    std::printf("  %-16s rate %.3f [%.3f, %.3f]  p vs best %.4g  %.3f ms%s%s\n", e.key.c_str(),
                e.rate, e.ci95.first, e.ci95.second, e.p_vs_best, e.solve_mean_ms,
                e.acceptable ? "  acceptable" : "", e.key == c.chosen ? "  <- chosen" : "");
  }
  std::string zones;
  for (const auto& e : c.candidates) {
    if (e.key != c.chosen) continue;
    for (size_t i = 0; i < e.ensemble.size(); ++i)
      zones += (i ? "," : "") + std::to_string(e.ensemble[i]);
  }
  std::printf("chosen ensemble: %s (srmpc scenario --controller RNMPC_MZ --ensemble %s)\n",
              c.chosen.c_str(), zones.c_str());
  return kExitOk;
}

// Every Pareto front file (schema srmpc.pareto_front) in the --fronts folders, in name order.
std::vector<std::filesystem::path> FrontFiles(const std::vector<std::string>& dirs) {
  std::vector<std::filesystem::path> files;
  for (const std::string& d : dirs) {
    std::vector<std::filesystem::path> here;
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(d, ec)) {
      if (!e.is_regular_file() || e.path().extension() != ".json") continue;
      const nlohmann::json j = ReadJsonFile(e.path());
      // Other JSON files (manifests, options) are skipped, whatever their shape.
      const JsonReader r(j, e.path().string());
      if (r.IsObject() && r.Has("schema") && r.String("schema") == "srmpc.pareto_front")
        here.push_back(e.path());
    }
    if (ec) throw Error("--fronts: cannot list " + d + ": " + ec.message());
    if (here.empty())
      throw Error("--fronts: " + d + " holds no Pareto front (srmpc.pareto_front JSON)");
    std::sort(here.begin(), here.end());
    files.insert(files.end(), here.begin(), here.end());
  }
  return files;
}

nlohmann::json CoverJson(const selection::FrontCoverResult& r,
                         const selection::FrontCoverOptions& o) {
  nlohmann::json j = {{"horizon", o.horizon},
                      {"max_models", o.max_models},
                      {"target", o.target},
                      {"near_limit_m", o.near_limit_m},
                      {"series", r.series},
                      {"samples", r.samples},
                      {"near_samples", r.near_samples},
                      {"outputs", nlohmann::json::array()}};
  for (const auto& oc : r.outputs) {
    nlohmann::json picks = nlohmann::json::array();
    for (const auto& p : oc.picks) {
      const auto& c = oc.candidates[p.candidate];
      picks.push_back({{"front", c.front.generic_string()},
                       {"complexity", c.complexity},
                       {"nominal", c.nominal},
                       {"free_run_nrmse", c.nrmse},
                       {"coverage", p.coverage.all()},
                       {"coverage_near", p.coverage.near()}});
    }
    const long eligible =
        std::count_if(oc.candidates.begin(), oc.candidates.end(),
                      [](const selection::CoverCandidate& c) { return c.eligible; });
    j["outputs"].push_back({{"output", oc.output},
                            {"candidates", oc.candidates.size()},
                            {"eligible", eligible},
                            {"target_met", oc.target_met},
                            {"picks", picks}});
  }
  return j;
}

int SelectFromFronts(const po::variables_map& vm) {
  selection::FrontCoverOptions o;
  o.horizon = vm["horizon"].as<int>();
  o.max_models = vm["max-models"].as<int>();
  o.target = vm["target"].as<double>();
  o.near_limit_m = vm["near-limit"].as<double>();
  o.max_member_nrmse = vm["max-member-nrmse"].as<double>();
  o.min_complexity = vm["min-complexity"].as<int>();
  o.require_inputs = !vm["allow-input-free"].as<bool>();
  std::string error;
  if (!o.IsValid(&error)) {
    std::fprintf(stderr, "srmpc ensemble select: %s (see srmpc ensemble select --help)\n",
                 error.c_str());
    return kExitUsage;
  }
  if (!vm.count("validation") || !vm.count("out")) {
    std::fprintf(stderr,
                 "srmpc ensemble select: --fronts needs --validation and --out (see srmpc ensemble "
                 "select --help)\n");
    return kExitUsage;
  }
  const std::filesystem::path base_file =
      FindManifest(vm.count("models") ? vm["models"].as<std::string>() : "");
  const std::filesystem::path out = vm["out"].as<std::string>();
  OutputGuard guard;
  guard.Input("--models", base_file).Output("--out", out);
  const narx::ModelsManifest base = narx::ReadManifest(base_file);
  const auto front_files = FrontFiles(vm["fronts"].as<std::vector<std::string>>());
  for (const auto& f : front_files) guard.Input("--fronts", f);
  std::vector<std::filesystem::path> series_dirs;
  for (const std::string& d : vm["validation"].as<std::vector<std::string>>()) {
    for (const auto& s : selection::FindCoverSeries(d, base.outputs)) {
      series_dirs.push_back(s);
      for (const auto& out_name : base.outputs) guard.InputDataset("--validation", s / out_name);
    }
  }
  guard.Check();
  std::vector<selection::CoverSeries> series;
  for (const auto& d : series_dirs)
    series.push_back(selection::ReadCoverSeries(d, base.outputs, o));
  const int threads = vm["threads"].as<int>();
  std::optional<tbb::task_arena> arena;
  if (threads > 0)
    arena.emplace(threads);
  else
    arena.emplace();
  selection::FrontCoverResult r;
  arena->execute([&] { r = selection::SelectFromFronts(base, front_files, series, o); });
  narx::WriteManifest(out, selection::WithSelectedEnsemble(base, r, out));
  if (vm["json"].as<bool>()) {
    PrintJson(CoverJson(r, o));
  } else {
    std::printf("%d validation series, %ld samples (%ld near a limit), %d-step free runs\n",
                r.series, r.samples, r.near_samples, o.horizon);
    for (const auto& oc : r.outputs) {
      std::printf("%s: %s\n", oc.output.c_str(), oc.target_met ? "target met" : "target NOT met");
      for (const auto& p : oc.picks) {
        const auto& c = oc.candidates[p.candidate];
        std::printf("  %-28s complexity %2d  NRMSE %6.2f %%  coverage %.3f  near limits %.3f%s\n",
                    c.front.filename().string().c_str(), c.complexity, c.nrmse, p.coverage.all(),
                    p.coverage.near(), c.nominal ? "  (nominal)" : "");
      }
    }
  }
  std::fflush(stdout);
  std::fprintf(stderr, "srmpc ensemble select: wrote %s (controllers.%s; run it as RNMPC_SZ:%s)\n",
               out.string().c_str(), selection::kSelectedEntry, selection::kSelectedEntry);
  return kExitOk;
}

int Select(int argc, char** argv) {
  const selection::FrontCoverOptions d;
  po::options_description flags("flags");
  flags.add_options()("fronts", po::value<std::vector<std::string>>()->multitoken(),
                      "folders of Pareto fronts whose members are the candidates (mode 1)")(
      "validation", po::value<std::vector<std::string>>()->multitoken(),
      "validation data: folders with one srmpc narx data set per output, or folders of such "
      "folders")("max-models", po::value<int>()->default_value(d.max_models),
                 "constraint models per output, the nominal included")(
      "out", po::value<std::string>(),
      "the manifest to write (the --models manifest plus the selection)")(
      "models", po::value<std::string>(),
      "the manifest the selection extends (default: models/manifest.json here, else the installed "
      "share/srmpc/models, else in the source tree)")("horizon",
                                                      po::value<int>()->default_value(d.horizon),
                                                      "steps of each free run (the MPC horizon)")(
      "target", po::value<double>()->default_value(d.target),
      "coverage wanted, overall and near the limits")(
      "near-limit", po::value<double>()->default_value(d.near_limit_m),
      "samples within this many m of a band limit are the constraint-relevant region")(
      "max-member-nrmse", po::value<double>()->default_value(d.max_member_nrmse),
      "candidates with a larger k-step free-run NRMSE [%] are not eligible")(
      "min-complexity", po::value<int>()->default_value(d.min_complexity),
      "smallest eligible complexity")(
      "allow-input-free", po::bool_switch(),
      "admit members that read no input (by default they are not eligible: their rows constrain "
      "no move)")("threads", po::value<int>()->default_value(0),
                  "TBB worker threads (0 = all cores); results do not depend on it")(
      "campaign", po::value<std::string>(),
      "mode 2: a finished `srmpc robustness --ensembles ...` folder")(
      "alpha", po::value<double>()->default_value(0.05),
      "mode 2: significance level: an ensemble is acceptable unless it violates significantly more "
      "often than the best one (paired exact McNemar p < alpha)")("json", po::bool_switch(),
                                                                  "print the choice as JSON");
  po::variables_map vm;
  int code = kExitOk;
  if (!ParseFlags(argv[0],
                  "--fronts DIR... --validation DATA... [--max-models 4] --out manifest.json | "
                  "--campaign DIR [--alpha 0.05] [--json]",
                  flags, argc, argv, &vm, &code)) {
    return code;
  }
  if (vm.count("fronts") == vm.count("campaign")) {
    std::fprintf(
        stderr,
        "srmpc ensemble select: give either --fronts (with --validation, --out) or --campaign "
        "(see srmpc ensemble select --help)\n");
    return kExitUsage;
  }
  return RunGuarded(
      argv[0], [&] { return vm.count("fronts") ? SelectFromFronts(vm) : SelectFromCampaign(vm); });
}

int Ensemble(int argc, char** argv) {
  return RunAction(argc, argv,
                   "usage: srmpc ensemble select --fronts DIR... --validation DATA... "
                   "[--max-models 4] --out manifest.json\n"
                   "       srmpc ensemble select --campaign DIR [--alpha 0.05] [--json]\n",
                   "select", Select);
}

}  // namespace

SRMPC_REGISTER_COMMAND("ensemble",
                       "choose a constraint ensemble from the Pareto fronts or from a robustness "
                       "campaign (ensemble select)",
                       Ensemble);

}  // namespace srmpc::cli
