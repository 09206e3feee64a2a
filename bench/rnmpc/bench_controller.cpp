// Controller iteration time in closed loop (issue 7 targets: NMPC_MM mean <= 50 ms; the
// paper's MATLAB NMPC_MM took 4.7 s). Each benchmark iteration is one whole scenario run; the
// counters are the per-controller-iteration statistics of that run.
// Run: build/bin/bench_controller --benchmark_repetitions=3
#include <benchmark/benchmark.h>

#include "srmpc/rnmpc/closed_loop.h"
#include "srmpc/rnmpc/controllers.h"

namespace {

using namespace srmpc;
using namespace srmpc::rnmpc;

void BM_ScenarioNmpcMm(benchmark::State& state, const char* id) {
  const esp::Model model;
  const ScenarioSpec spec = ScenarioSpec::Builtin(id);
  RunMetrics m;
  for (auto _ : state) {
    // Built as the CLI builds it (MakeController: the scenario's tuning, envelope, constraint
    // form, back-off and cost scaling), so the benchmark times the controller users run.
    ControllerConfig config;
    config.kind = ControllerKind::kNmpcMm;
    Controller c = MakeController(model, spec, config, nullptr);
    m = RunClosedLoop(model, spec, c.nmpc.get()).metrics;
  }
  state.counters["iter_mean_ms"] = m.solve_time_mean_ms;
  state.counters["iter_median_ms"] = m.solve_time_median_ms;
  state.counters["iter_p99_ms"] = m.solve_time_p99_ms;
  state.counters["iter_max_ms"] = m.solve_time_max_ms;
  state.counters["sqp_iters"] = m.sqp_iterations_mean;
  state.counters["violations"] = m.violation_samples;
}
BENCHMARK_CAPTURE(BM_ScenarioNmpcMm, scenario_1, "1")->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_ScenarioNmpcMm, scenario_2, "2")->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_ScenarioNmpcMm, scenario_3, "3")->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
