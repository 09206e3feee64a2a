// srmpc risk-curve — the risk–performance curve of a calibrated manifest on fresh episodes
// (docs/robustness.md): the paper form, the estimator alone and the calibrated controller at each
// risk, paired on the same episodes. Writes DIR/risk_curve.json, risk_curve.md and episodes.csv
// as one set.
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "command.h"
#include "srmpc/common/atomic_file.h"
#include "srmpc/common/error.h"
#include "srmpc/narx/manifest.h"
#include "srmpc/selection/risk_curve.h"

namespace srmpc::cli {
namespace {

namespace po = boost::program_options;
namespace fs = std::filesystem;

int RiskCurveCommand(int argc, char** argv) {
  const selection::RiskCurveOptions d;
  po::options_description flags("flags");
  flags.add_options()("models", po::value<std::string>()->required(),
                      "a calibrated manifest (srmpc calibrate --out)")(
      "risks", po::value<std::string>()->default_value("0.2,0.1,0.05,0.02,0.01"),
      "risks EPS, each in (0, 1)")("episodes", po::value<int>()->default_value(d.episodes),
                                   "evaluation episodes (>= 1)")(
      "seed", po::value<std::uint64_t>()->required(),
      "evaluation seed (must differ from the calibration's)")(
      "config", po::value<std::string>(), "campaign JSON (srmpc robustness --config format)")(
      "threads", po::value<int>()->default_value(0), "worker threads (0: all cores)")(
      "out", po::value<std::string>()->required(), "output folder");
  po::variables_map vm;
  int code = kExitOk;
  if (!ParseFlags(argv[0],
                  "--models CALIBRATED.json --seed S [--risks 0.2,0.1] [--episodes N] "
                  "[--config C] [--threads T] --out DIR",
                  flags, argc, argv, &vm, &code)) {
    return code;
  }
  return RunGuarded(argv[0], [&] {
    selection::RiskCurveOptions o;
    o.risks = ParseNumberList("risks", vm["risks"].as<std::string>(), 1e-9, 1 - 1e-9);
    o.episodes = vm["episodes"].as<int>();
    o.seed = vm["seed"].as<std::uint64_t>();
    o.threads = vm["threads"].as<int>();
    std::string error;
    if (!o.IsValid(&error)) throw FlagError(error);
    const fs::path manifest_file = vm["models"].as<std::string>();
    const fs::path out = vm["out"].as<std::string>();
    OutputGuard guard;
    guard.Input("--models", manifest_file);
    if (vm.count("config")) guard.Input("--config", vm["config"].as<std::string>());
    guard.OutputFolder("--out", out, {"risk_curve.json", "risk_curve.md", "episodes.csv"});
    guard.Check();
    if (vm.count("config")) o.config = rnmpc::LoadCampaignConfig(vm["config"].as<std::string>());
    const narx::ModelsManifest manifest = narx::ReadManifest(manifest_file);
    const esp::Model nominal;
    const selection::RiskCurveResult r = selection::RunRiskCurve(nominal, manifest, o);
    fs::create_directories(out);
    std::string csv = rnmpc::EpisodeCsvHeader() + "\n";
    for (const auto& row : r.rows) csv += rnmpc::FormatEpisodeRow(row) + "\n";
    AtomicFileSet files;
    files.Add(out / "risk_curve.json", r.report.dump(2) + "\n");
    const std::string md = selection::RiskCurveMarkdown(r.report);
    files.Add(out / "risk_curve.md", md);
    files.Add(out / "episodes.csv", csv);
    files.Commit();
    std::cout << md;
    return kExitOk;
  });
}

SRMPC_REGISTER_COMMAND("risk-curve",
                       "violation rate and tracking against the calibrated risk, on fresh episodes",
                       RiskCurveCommand);

}  // namespace
}  // namespace srmpc::cli
