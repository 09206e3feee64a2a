// srmpc calibrate — conformal back-offs for the envelope rows (docs/robustness.md "Calibrated
// back-offs"): runs calibration episodes, records the controller's constraint prediction errors
// over the horizon, and writes a copy of the manifest whose controller_options hold the back-off
// table at the risk asked, the estimator and the calibration's provenance.
#include <cstdio>
#include <filesystem>

#include "command.h"
#include "srmpc/common/error.h"
#include "srmpc/narx/manifest.h"
#include "srmpc/selection/calibration.h"

namespace srmpc::cli {
namespace {

namespace po = boost::program_options;
namespace fs = std::filesystem;

po::options_description CalibrateFlags() {
  const selection::CalibrationOptions d;
  po::options_description flags("flags");
  flags.add_options()("models", po::value<std::string>(),
                      "models manifest (default: the shipped models/manifest.json)")(
      "risk", po::value<double>()->required(),
      "risk EPS in (0, 1): the share of episodes allowed "
      "a prediction error above the back-off")(
      "episodes", po::value<int>()->default_value(d.episodes), "calibration episodes (>= 4)")(
      "seed", po::value<std::uint64_t>()->required(),
      "calibration campaign seed (evaluate on another one)")(
      "config", po::value<std::string>(), "campaign JSON (srmpc robustness --config format)")(
      "controller", po::value<std::string>()->default_value(d.controller),
      "the SR controller calibrated (KIND[:ENTRY])")(
      "ensemble", po::value<std::string>()->default_value("1,2,3,4"),
      "RNMPC_MZ's constraint zones")(
      "offset-filter", po::value<std::string>()->default_value("kalman"),
      "estimator the calibrated controller runs: kalman (variances estimated from a first pass) "
      "or paper")("threads", po::value<int>()->default_value(0), "worker threads (0: all cores)")(
      "out", po::value<std::string>()->required(), "the calibrated manifest to write");
  return flags;
}

void PrintSummary(const selection::Calibration& cal, const nlohmann::json& options,
                  const fs::path& out) {
  const auto& c = options["calibration"];
  std::printf("calibrate: %d episodes (seed %llu), %d scores, risk %g: rank %d, q = %.4g -> %s\n",
              cal.options.episodes, static_cast<unsigned long long>(cal.options.seed),
              c["n"].get<int>(), c["risk"].get<double>(), c["rank"].get<int>(),
              c["q"].get<double>(), out.string().c_str());
  for (const auto& [limit, values] : options["backoff_m"].items()) {
    std::printf("  backoff %-10s", limit.c_str());
    for (const auto& v : values) std::printf(" %.3f", v.get<double>());
    std::printf(" m\n");
  }
}

int CalibrateCommand(int argc, char** argv) {
  const po::options_description flags = CalibrateFlags();
  po::variables_map vm;
  int code = kExitOk;
  if (!ParseFlags(argv[0],
                  "--risk EPS --seed S [--episodes N] [--models M] [--config C] [--threads T] "
                  "--out FILE",
                  flags, argc, argv, &vm, &code)) {
    return code;
  }
  return RunGuarded(argv[0], [&] {
    selection::CalibrationOptions o;
    o.risk = vm["risk"].as<double>();
    o.episodes = vm["episodes"].as<int>();
    o.seed = vm["seed"].as<std::uint64_t>();
    o.controller = vm["controller"].as<std::string>();
    o.ensemble = ParseIntList("ensemble", vm["ensemble"].as<std::string>(), 1, 4);
    if (!rnmpc::Parse(vm["offset-filter"].as<std::string>(), &o.offset_filter)) {
      throw FlagError("--offset-filter: must be kalman or paper");
    }
    o.threads = vm["threads"].as<int>();
    std::string error;
    if (!o.IsValid(&error)) throw FlagError(error);
    const fs::path manifest_file =
        FindManifest(vm.count("models") ? vm["models"].as<std::string>() : "");
    const fs::path out = vm["out"].as<std::string>();
    OutputGuard guard;
    guard.Input("--models", manifest_file);
    if (vm.count("config")) guard.Input("--config", vm["config"].as<std::string>());
    guard.Output("--out", out);
    guard.Check();
    if (vm.count("config")) o.config = rnmpc::LoadCampaignConfig(vm["config"].as<std::string>());
    const narx::ModelsManifest manifest = narx::ReadManifest(manifest_file);
    const esp::Model nominal;
    const selection::Calibration cal = selection::Calibrate(nominal, manifest, o);
    const nlohmann::json options = selection::CalibratedControllerOptions(cal, o.risk);
    narx::WriteManifest(out, selection::RebasedManifest(manifest, out, options));
    PrintSummary(cal, options, out);
    return kExitOk;
  });
}

SRMPC_REGISTER_COMMAND("calibrate",
                       "conformal envelope back-offs at a chosen risk, into a calibrated manifest",
                       CalibrateCommand);

}  // namespace
}  // namespace srmpc::cli
