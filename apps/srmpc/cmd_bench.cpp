// srmpc bench — the paper's tables on this machine in one run: per-iteration solve times of the
// four controllers (our SQP and the IPOPT backend) in scenarios 1, 1n and 2, the side-by-side
// comparison (scenarios x controllers x ensembles x constraint forms), RNMPC_MZ against
// ensemble size, and the SR models behind them. Writes OUT/bench.json, OUT/bench.md and every
// run's folder under OUT/runs/ (for srmpc report).
#include <cstdio>
#include <iostream>
#include <sstream>

#include "command.h"
#include "srmpc/common/atomic_file.h"
#include "srmpc/common/error.h"
#include "srmpc/narx/manifest.h"
#include "srmpc/results/bench_suite.h"

namespace srmpc::cli {
namespace {

namespace po = boost::program_options;
using namespace srmpc::rnmpc;
using namespace srmpc::results;

po::options_description BenchFlags() {
  po::options_description flags("flags");
  flags.add_options()("models", po::value<std::string>(),
                      "models manifest (default: models/manifest.json here, else the installed "
                      "share/srmpc/models, else in the source tree)")(
      "out", po::value<std::string>()->default_value("build/bench"), "output folder")(
      "scenarios", po::value<std::string>()->default_value("1,1n,2"), "timing-table scenarios")(
      "comparison-scenarios", po::value<std::string>()->default_value("1,1n,2,3,3t"),
      "scenarios of the side-by-side comparison table (our SQP; 'none' for no table)")(
      "constraint-forms", po::value<std::string>()->default_value("none,own"),
      "constraint forms of the comparison table: none, own, nominal")(
      "controllers", po::value<std::string>()->default_value("NMPC_MM,NMPC_SRM,RNMPC_SZ,RNMPC_MZ"),
      "controllers")("solvers", po::value<std::string>()->default_value("sqp,ipopt"),
                     "sqp and/or ipopt")(
      "ensemble-sizes", po::value<std::string>()->default_value("1,2,3,4,8,16"),
      "RNMPC_MZ ensemble sizes (1..4 zones, then multiples of 4 models)")(
      "ensemble-scenario", po::value<std::string>()->default_value("3"),
      "scenario of the ensemble sweep")(
      "calibrated-models", po::value<std::string>(),
      "a calibrated manifest whose RNMPC_MZ joins the comparison as RNMPC_MZ_CAL (default: "
      "manifest_calibrated.json beside the models manifest, if present; 'none': skip)");
  return flags;
}

int Bench(int argc, char** argv) {
  const po::options_description flags = BenchFlags();
  po::variables_map vm;
  int code = kExitOk;
  if (!ParseFlags(argv[0],
                  "[--models manifest.json] [--out DIR] [--scenarios 1,1n,2] [--controllers ...] "
                  "[--solvers sqp,ipopt] [--ensemble-sizes 1,2,3,4,8,16] "
                  "[--comparison-scenarios 1,1n,2,3,3t|none] [--constraint-forms none,own]",
                  flags, argc, argv, &vm, &code)) {
    return code;
  }
  return RunGuarded(argv[0], [&] {
    BenchSuiteOptions o;
    o.scenarios = ParseNameList("scenarios", vm["scenarios"].as<std::string>());
    const std::string comparison = vm["comparison-scenarios"].as<std::string>();
    o.comparison_scenarios = comparison == "none"
                                 ? std::vector<std::string>()
                                 : ParseNameList("comparison-scenarios", comparison);
    o.constraint_forms.clear();
    for (const auto& f :
         ParseNameList("constraint-forms", vm["constraint-forms"].as<std::string>())) {
      ConstraintCorrection form;
      if (!Parse(f, &form))
        throw FlagError("--constraint-forms: unknown form '" + f + "' (use none, own or nominal)");
      o.constraint_forms.push_back(form);
    }
    o.controllers.clear();
    for (const auto& c : ParseNameList("controllers", vm["controllers"].as<std::string>())) {
      try {
        o.controllers.push_back(ParseControllerKind(c));
      } catch (const Error& e) {
        throw FlagError(std::string("--controllers: ") + e.what());
      }
    }
    o.solvers.clear();
    for (const auto& s : ParseNameList("solvers", vm["solvers"].as<std::string>())) {
      NlpSolver solver;
      if (!Parse(s, &solver))
        throw FlagError("--solvers: unknown solver '" + s + "' (use sqp or ipopt)");
      o.solvers.push_back(solver);
    }
    o.ensemble_sizes = ParseIntList("ensemble-sizes", vm["ensemble-sizes"].as<std::string>());
    o.ensemble_scenario = vm["ensemble-scenario"].as<std::string>();
    std::string error;
    if (!o.IsValid(&error)) throw Error(error);
    const std::filesystem::path out = vm["out"].as<std::string>();
    o.runs_dir = out / "runs";
    o.progress = [](const std::string& line) {
      std::fprintf(stderr, "[bench] %s\n", line.c_str());
    };
    const std::filesystem::path manifest_file =
        FindManifest(vm.count("models") ? vm["models"].as<std::string>() : "");
    const narx::ModelsManifest manifest = narx::ReadManifest(manifest_file);
    const std::string calibrated =
        vm.count("calibrated-models") ? vm["calibrated-models"].as<std::string>() : "";
    if (calibrated.empty()) {
      const auto beside = manifest_file.parent_path() / "manifest_calibrated.json";
      if (std::filesystem::is_regular_file(beside)) o.calibrated_models = beside;
    } else if (calibrated != "none") {
      o.calibrated_models = calibrated;
    }
    const esp::Model model;
    const BenchReport report = RunBenchSuite(model, manifest, o);
    const std::string md = BenchMarkdown(report);
    std::filesystem::create_directories(out);
    WriteFileAtomically(out / "bench.json", BenchJson(report).dump(2) + "\n");
    WriteFileAtomically(out / "bench.md", md);
    std::cout << md;
    std::fprintf(stderr, "srmpc bench: wrote %s and %s\n", (out / "bench.json").string().c_str(),
                 (out / "bench.md").string().c_str());
    // What was measured is kept (written above); a failed entry still makes the run a failure,
    // so scripts cannot take a partial table for a complete one.
    int failed = 0;
    for (const auto* runs : {&report.timing, &report.comparison, &report.ensemble}) {
      for (const BenchRun& run : *runs) {
        if (run.error.empty()) continue;
        ++failed;
        std::fprintf(stderr, "srmpc bench: error: entry %s failed: %s\n", run.name.c_str(),
                     run.error.c_str());
      }
    }
    if (failed > 0) {
      std::fprintf(stderr, "srmpc bench: error: %d entr%s failed (the files hold the rest)\n",
                   failed, failed == 1 ? "y" : "ies");
      return kExitError;
    }
    return kExitOk;
  });
}

}  // namespace

SRMPC_REGISTER_COMMAND("bench", "the paper's timing tables and ensemble scaling on this machine",
                       Bench);

}  // namespace srmpc::cli
