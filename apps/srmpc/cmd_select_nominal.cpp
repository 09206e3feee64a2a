// srmpc select-nominal — pick the nominal single-zone pair by closed-loop test (scenario 1 by
// default): every candidate (H, q_c) member pair runs as NMPC_SRM; the best tracking with no
// violation wins. --write puts the winner into the manifest (atomically).
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "command.h"
#include "srmpc/common/error.h"
#include "srmpc/narx/manifest.h"
#include "srmpc/selection/select_nominal.h"

namespace srmpc::cli {
namespace {

namespace po = boost::program_options;
using namespace srmpc::rnmpc;
using namespace srmpc::selection;

int SelectNominalCommand(int argc, char** argv) {
  SelectNominalOptions o;
  po::options_description flags("flags");
  flags.add_options()("models", po::value<std::string>(),
                      "models manifest (default: models/manifest.json here, else the installed "
                      "share/srmpc/models, else in the source tree)")(
      "scenario", po::value<std::string>()->default_value("1"), "scenario id the candidates run")(
      "config", po::value<std::string>(), "scenario JSON overriding the built-in values")(
      "pair", po::value<std::string>()->default_value(o.pair), "manifest pair to choose for")(
      "per-output", po::value<int>()->default_value(o.per_output), "candidate members per output")(
      "max-loss-ratio", po::value<double>()->default_value(o.max_loss_ratio),
      "candidates' loss at most this times the front's best")(
      "min-complexity", po::value<int>()->default_value(o.min_complexity),
      "smallest candidate complexity")("write", "write the winner into the manifest")(
      "json", "print the result as JSON");
  po::variables_map vm;
  int code = kExitOk;
  if (!ParseFlags(argv[0],
                  "[--models manifest.json] [--scenario 1] [--per-output 4] [--write] [--json]",
                  flags, argc, argv, &vm, &code)) {
    return code;
  }
  return RunGuarded(argv[0], [&] {
    RequireChoice("--scenario", vm["scenario"].as<std::string>(), BuiltinScenarioIds());
    o.pair = vm["pair"].as<std::string>();
    o.per_output = vm["per-output"].as<int>();
    o.max_loss_ratio = vm["max-loss-ratio"].as<double>();
    o.min_complexity = vm["min-complexity"].as<int>();
    const std::filesystem::path manifest_file =
        FindManifest(vm.count("models") ? vm["models"].as<std::string>() : "");
    const narx::ModelsManifest manifest = narx::ReadManifest(manifest_file);
    const ScenarioSpec spec = LoadScenario(
        vm["scenario"].as<std::string>(), vm.count("config") ? vm["config"].as<std::string>() : "");
    const esp::Model model;
    const SelectNominalResult r = SelectNominal(model, manifest, spec, o);

    nlohmann::json out = {
        {"scenario", spec.id}, {"pair", o.pair}, {"candidates", nlohmann::json::array()}};
    for (int i = 0; i < static_cast<int>(r.candidates.size()); ++i) {
      const auto& c = r.candidates[i];
      nlohmann::json cj = {{"H_complexity", c.H_complexity},
                           {"qc_complexity", c.qc_complexity},
                           {"admissible", c.admissible},
                           {"tracking", c.tracking},
                           {"violation_samples", c.metrics.violation_samples},
                           {"fallbacks", c.metrics.fallbacks},
                           {"solve_time_mean_ms", c.metrics.solve_time_mean_ms}};
      if (!c.error.empty()) cj["error"] = c.error;
      out["candidates"].push_back(cj);
    }
    out["best"] = r.best;
    if (vm.count("json")) {
      PrintJson(out);
    } else {
      std::printf("   H_cx  qc_cx  admissible  tracking     violations  fallbacks  mean_ms\n");
      for (int i = 0; i < static_cast<int>(r.candidates.size()); ++i) {
        const auto& c = r.candidates[i];
        std::printf("%s %4d  %5d  %-10s  %-11.5g  %-10d  %-9d  %.3f%s%s\n",
                    i == r.best ? ">>" : "  ", c.H_complexity, c.qc_complexity,
                    c.admissible ? "yes" : "no", c.tracking, c.metrics.violation_samples,
                    c.metrics.fallbacks, c.metrics.solve_time_mean_ms,
                    c.error.empty() ? "" : "  error: ", c.error.c_str());
      }
    }
    if (r.best < 0) {
      throw Error("no candidate pair ran scenario " + spec.id + " without violation or fallback");
    }
    if (vm.count("write")) {
      narx::WriteManifest(manifest_file, WithNominal(manifest, o.pair, r.candidates[r.best]));
      std::fprintf(stderr,
                   "srmpc select-nominal: wrote %s (%s: H complexity %d, qc complexity %d)\n",
                   manifest_file.string().c_str(), o.pair.c_str(),
                   r.candidates[r.best].H_complexity, r.candidates[r.best].qc_complexity);
    }
    return kExitOk;
  });
}

}  // namespace

SRMPC_REGISTER_COMMAND("select-nominal",
                       "choose the nominal single-zone pair by closed-loop test (scenario 1)",
                       SelectNominalCommand);

}  // namespace srmpc::cli
