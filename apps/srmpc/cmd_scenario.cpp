// srmpc scenario — one closed-loop scenario of docs/scenarios.md with one controller.
#include <unistd.h>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <sstream>

#include "command.h"
#include "srmpc/common/error.h"
#include "srmpc/narx/manifest.h"
#include "srmpc/rnmpc/closed_loop.h"
#include "srmpc/rnmpc/controllers.h"
#include "srmpc/rnmpc/run_files.h"

namespace srmpc::cli {
namespace {

namespace po = boost::program_options;
namespace esp = srmpc::esp;
using namespace srmpc::rnmpc;

po::options_description ScenarioFlags() {
  po::options_description flags("flags");
  flags.add_options()("id", po::value<std::string>()->required(), "scenario: 1, 1n, 2, 3 or 3t")(
      "controller", po::value<std::string>()->required(),
      "NMPC_MM, NMPC_SRM, RNMPC_SZ or RNMPC_MZ; an SR controller may name the manifest entry it "
      "reads, e.g. RNMPC_SZ:RNMPC_SEL")("ensemble",
                                        po::value<std::string>()->default_value("1,2,3,4"),
                                        "RNMPC_MZ constraint zones, e.g. 1,2")(
      "solver", po::value<std::string>()->default_value("sqp"),
      "sqp (ours) or ipopt (the peer backend on the same NLP)")(
      "config", po::value<std::string>(), "scenario JSON overriding the built-in values")(
      "envelope-backoff", po::value<double>(),
      "tighten the predicted envelope band by this much on each side [m], the same for every "
      "controller (default: the scenario's envelope_backoff_m, 0)")(
      "constraint-correction", po::value<std::string>(),
      "offset correction of the constraint models: none (the paper's form, default), own or "
      "nominal")("models", po::value<std::string>(),
                 "models manifest (default: models/manifest.json here, else the installed "
                 "share/srmpc/models, else in the source tree)")(
      "out", po::value<std::string>()->required(), "output folder");
  return flags;
}

int Scenario(int argc, char** argv) {
  const po::options_description flags = ScenarioFlags();
  po::variables_map vm;
  int code = kExitOk;
  if (!ParseFlags(argv[0],
                  "--id 1|1n|2|3|3t --controller NMPC_MM|NMPC_SRM|RNMPC_SZ|RNMPC_MZ "
                  "[--ensemble 1,2,3,4] [--solver sqp|ipopt] [--config scenario.json] "
                  "[--constraint-correction none|own|nominal] [--envelope-backoff M] "
                  "[--models manifest.json] --out DIR",
                  flags, argc, argv, &vm, &code)) {
    return code;
  }
  return RunGuarded(argv[0], [&] {
    OutputGuard guard;  // outputs never destroy an input (docs/reliability.md)
    if (vm.count("config")) guard.Input("--config", vm["config"].as<std::string>());
    guard
        .OutputFolder("--out", vm["out"].as<std::string>(),
                      {"samples.csv", "scenario.json", "summary.json"})
        .Check();
    const std::string controller = vm["controller"].as<std::string>();
    const std::string solver = vm["solver"].as<std::string>();
    RequireChoice("--id", vm["id"].as<std::string>(), BuiltinScenarioIds());  // exit 2
    ScenarioSpec spec = LoadScenario(vm["id"].as<std::string>(),
                                     vm.count("config") ? vm["config"].as<std::string>() : "");
    if (vm.count("envelope-backoff")) spec.envelope_backoff_m = vm["envelope-backoff"].as<double>();
    if (vm.count("constraint-correction")) {
      const std::string form = vm["constraint-correction"].as<std::string>();
      if (!Parse(form, &spec.constraint_correction)) {
        UsageError("--constraint-correction: unknown form '" + form +
                   "' (use none, own or nominal)");
      }
    }
    {
      std::string error;
      if (!spec.IsValid(&error)) UsageError("--envelope-backoff: " + error);
    }
    ControllerConfig config;
    try {
      config = ParseControllerSpec(controller);
    } catch (const Error& e) {
      UsageError(std::string("--controller: ") + e.what());
    }
    config.ensemble = ParseIntList("ensemble", vm["ensemble"].as<std::string>(), 1, 4);
    NmpcOptions base;
    if (!Parse(solver, &base.solver))
      UsageError("--solver: unknown solver '" + solver + "' (use sqp or ipopt)");
    const esp::Model model;
    std::optional<narx::ModelsManifest> manifest;
    if (NeedsModels(config.kind)) {
      manifest = narx::ReadManifest(
          FindManifest(vm.count("models") ? vm["models"].as<std::string>() : ""));
    }
    Controller c = MakeController(model, spec, config, manifest ? &*manifest : nullptr, base);
    MultiModelNmpc& nmpc = *c.nmpc;
    const bool tty = ::isatty(STDERR_FILENO);
    ClosedLoopCallbacks cb;
    cb.on_sample = [&](const SampleRecord& r) {
      if (tty || r.k % 20 == 0 || r.k + 1 == spec.samples) {
        std::fprintf(stderr, "%sscenario %s %s: sample %d/%d  H %.2f m  q_c %.3f m3/h  %.1f ms%s",
                     tty ? "\r" : "", spec.id.c_str(), controller.c_str(), r.k + 1, spec.samples,
                     r.y_plant[0], r.y_plant[1], r.solve_time_ms, tty ? "   " : "\n");
      }
    };
    cb.schedule_nominal = c.schedule_nominal;
    const ClosedLoopResult result = RunClosedLoop(model, spec, &nmpc, cb);
    if (tty) std::fprintf(stderr, "\n");
    WriteRunFiles(vm["out"].as<std::string>(), spec, controller, solver, c.ensemble, result);
    const auto& m = result.metrics;
    std::printf(
        "scenario %s, %s: %d samples, solve time mean %.2f ms (p99 %.2f, max %.2f), "
        "violations %d (worst %.4f m), min margin %.3f m, fallbacks %d\n",
        spec.id.c_str(), controller.c_str(), spec.samples, m.solve_time_mean_ms,
        m.solve_time_p99_ms, m.solve_time_max_ms, m.violation_samples, m.worst_violation_m,
        m.min_margin_m, m.fallbacks);
    for (const auto& s : m.segments) {
      std::printf(
          "  k %3d-%3d  %-11s  set-point (%.2f m, %.3f m3/h)  final offset (%.4f, %.5f)  "
          "settling (%d, %d) samples\n",
          s.start_k, s.end_k, s.event.c_str(), s.setpoint[0], s.setpoint[1], s.final_offset[0],
          s.final_offset[1], s.settling_samples[0], s.settling_samples[1]);
    }
    return kExitOk;
  });
}

}  // namespace

SRMPC_REGISTER_COMMAND("scenario",
                       "run a closed-loop scenario (docs/scenarios.md) with a controller",
                       Scenario);

}  // namespace srmpc::cli
