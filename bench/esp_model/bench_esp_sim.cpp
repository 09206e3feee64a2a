// Plant simulation cost: one 30 s sample (with a fresh input move, as in closed loop), 24 h of
// plant time, and the algebraic kernels. Target (issue 2): one step <= 200 us median at
// rtol 1e-8. Run: build/bin/bench_esp_sim --benchmark_repetitions=5
#include <benchmark/benchmark.h>

#include <vector>

#include "srmpc/esp_model/simulator.h"
#include "srmpc/esp_model/steady_state.h"

namespace {

using namespace srmpc::esp;

// A closed-loop-like input sequence inside the box: rate-limited moves (|df| <= 1 Hz,
// |dZc| <= 0.03) that sweep the envelope.
std::vector<Inputs> MoveSequence(int n) {
  std::vector<Inputs> u(n);
  double f = 30, zc = 0.2, df = 1.0, dz = 0.03;
  for (int k = 0; k < n; ++k) {
    if (f + df > 60 || f + df < 30) df = -df;
    if (zc + dz > 0.58 || zc + dz < 0.10) dz = -dz;
    f += (k % 3 == 0) ? df : 0.3 * df;
    zc += (k % 5 == 0) ? dz : 0.2 * dz;
    u[k] = {f, zc};
  }
  return u;
}

void BM_PlantStep30s(benchmark::State& state) {
  const Model model;
  SimulatorOptions o;
  o.rtol = state.range(0) == 8 ? 1e-8 : 1e-9;
  Simulator sim(model, o);
  const auto moves = MoveSequence(2880);
  State x = SolveSteadyState(model, moves[0]).x;
  size_t k = 0;
  long steps = 0;
  for (auto _ : state) {
    StepSummary s;
    sim.Advance(moves[k], {}, 30.0, &x, &s);
    steps += s.steps;
    benchmark::DoNotOptimize(x);
    if (++k == moves.size()) k = 0;
  }
  state.counters["bdf_steps_per_sample"] =
      benchmark::Counter(static_cast<double>(steps) / state.iterations());
  state.SetLabel(state.range(0) == 8 ? "rtol 1e-8" : "rtol 1e-9");
}
BENCHMARK(BM_PlantStep30s)->Arg(8)->Arg(9)->Unit(benchmark::kMicrosecond);

void BM_Plant24h(benchmark::State& state) {
  const Model model;
  Simulator sim(model);
  const auto moves = MoveSequence(2880);  // 24 h of 30 s samples
  for (auto _ : state) {
    State x = SolveSteadyState(model, moves[0]).x;
    for (const auto& u : moves) sim.Advance(u, {}, 30.0, &x);
    benchmark::DoNotOptimize(x);
  }
  state.SetLabel("2880 samples, rtol 1e-8");
}
BENCHMARK(BM_Plant24h)->Unit(benchmark::kMillisecond);

void BM_SteadyState(benchmark::State& state) {
  const Model model;
  double f = 30;
  for (auto _ : state) {
    benchmark::DoNotOptimize(SolveSteadyState(model, {f, 0.3}));
    f = f >= 60 ? 30 : f + 0.37;
  }
}
BENCHMARK(BM_SteadyState)->Unit(benchmark::kMicrosecond);

void BM_Inverse(benchmark::State& state) {
  const Model model;
  for (auto _ : state) benchmark::DoNotOptimize(SolveInverse(model, 97.6, 3.3));
}
BENCHMARK(BM_Inverse)->Unit(benchmark::kMicrosecond);

void BM_RhsAndJacobian(benchmark::State& state) {
  const Model model;
  const State x = SolveSteadyState(model, {45, 0.3}).x;
  for (auto _ : state) {
    benchmark::DoNotOptimize(model.Rhs(x, {45, 0.3}, {}));
    benchmark::DoNotOptimize(model.Jacobian(x, {45, 0.3}, {}));
  }
}
BENCHMARK(BM_RhsAndJacobian);

}  // namespace

BENCHMARK_MAIN();
