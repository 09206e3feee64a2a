// Our SQP against the IPOPT peer backend on identical NLP instances (issue 7 target: ours >= 10x
// faster, same optimum to 1e-6). A closed-loop run of NMPC_MM (our specialised SQP in the loop)
// stops at every `stride`-th sample; the NLP of that controller iteration (NmpcProblem, the
// same model evaluations and derivatives) is solved from the same start point (the shifted
// previous solution) by SqpSolver (Gauss-Newton Hessian) and by IPOPT (tol 1e-8; the same
// Gauss-Newton Hessian, or its limited-memory approximation), each `reps` times. Counters:
// mean/median solve times, the ratio of the means, mean iterations and evaluations, and the worst
// disagreement of the optima in scaled moves |dz / u_scale|_inf and in relative cost. `step_*` is
// the controller's own specialised SQP (MultiModelNmpc::Step, whole controller iteration including
// the models' Advance) on the same instance from the same start, and `worst_first_move_scaled`
// compares its first move with IPOPT's. Run: build/bin/bench_sqp_ipopt
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include <benchmark/benchmark.h>

#include "srmpc/nlp/ipopt_backend.h"
#include "srmpc/nlp/sqp_solver.h"
#include "srmpc/rnmpc/closed_loop.h"
#include "srmpc/rnmpc/mechanistic_predictor.h"
#include "srmpc/rnmpc/nmpc_problem.h"

namespace {

using namespace srmpc;
using namespace srmpc::rnmpc;
using Clock = std::chrono::steady_clock;

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / v.size();
}

void BM_SqpVsIpopt(benchmark::State& state, const char* id) {
  const int stride = static_cast<int>(state.range(0));
  const int samples = static_cast<int>(state.range(1));
  const int reps = 3;
  nlp::IpoptBackend::Options io;
  io.use_problem_hessian = state.range(2) != 0;
  if (!nlp::IpoptBackend::Available()) {
    state.SkipWithError("built without IPOPT");
    return;
  }
  const esp::Model model;
  ScenarioSpec spec = ScenarioSpec::Builtin(id);
  // The first `samples` samples of the scenario: the set-point changes after them go too (a
  // schedule that names a sample past the end is not a valid scenario).
  spec.samples = std::min(spec.samples, samples);
  std::erase_if(spec.setpoints, [&](const SetpointChange& c) { return c.k >= spec.samples; });
  std::vector<double> t_sqp, t_ip, it_sqp, it_ip, ev_sqp, ev_ip;
  double worst_dz = 0, worst_df = 0, worst_first_move = 0;
  std::vector<double> t_step;  // the controller's own (specialised) SQP on the same instance
  int instances = 0, sqp_failed = 0, ipopt_failed = 0;
  for (auto _ : state) {
    NmpcOptions o;
    o.tuning = spec.tuning;
    o.envelope = spec.envelope;
    std::vector<std::unique_ptr<Predictor>> models;
    models.push_back(std::make_unique<MechanisticPredictor>(model));
    MultiModelNmpc nmpc(model, o, std::move(models));
    nlp::SqpSolver sqp;
    nlp::IpoptBackend ipopt(io);
    ClosedLoopCallbacks cb;
    esp::Inputs prev_cmd = InitialInputs(model, spec);
    cb.on_sample = [&](const SampleRecord& rec) {
      const esp::Inputs before = prev_cmd;
      prev_cmd = rec.commanded;
      if (rec.k % stride != 0) return;
      // The Step that produced `rec` solved exactly this NLP from the same start point.
      t_step.push_back(rec.solve_time_ms);
      NmpcProblem& p = nmpc.problem();
      const Eigen::VectorXd z0 = nmpc.initial_guess();
      Eigen::VectorXd z_sqp, z_ip;
      nlp::SqpSolver::Summary s;
      nlp::IpoptBackend::Summary is;
      for (int r = 0; r < reps; ++r) {
        z_sqp = z0;
        auto t0 = Clock::now();
        sqp.Solve(&p, &z_sqp, &s);
        t_sqp.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
        z_ip = z0;
        t0 = Clock::now();
        ipopt.Solve(&p, &z_ip, &is);
        t_ip.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
      }
      ++instances;
      if (!s.IsSolutionUsable()) ++sqp_failed;
      if (!is.IsSolutionUsable()) ++ipopt_failed;
      it_sqp.push_back(s.iterations);
      it_ip.push_back(is.iterations);
      ev_sqp.push_back(s.evaluations);
      ev_ip.push_back(is.evaluations);
      if (s.IsSolutionUsable() && is.IsSolutionUsable()) {
        const double dz =
            ((z_sqp - z_ip).array() / o.u_scale.replicate(z_sqp.size() / 2, 1).array())
                .abs()
                .maxCoeff();
        worst_dz = std::max(worst_dz, dz);
        worst_df = std::max(worst_df, std::abs(s.f - is.f) / std::max(1.0, std::abs(is.f)));
      }
      if (is.IsSolutionUsable() && !rec.fallback) {
        // The controller's first move against IPOPT's (clamping aside they are z[0], z[1]).
        const double df = (rec.commanded.f_Hz - before.f_Hz - z_ip[0]) / o.u_scale[0];
        const double dzc = (rec.commanded.zc - before.zc - z_ip[1]) / o.u_scale[1];
        worst_first_move = std::max({worst_first_move, std::abs(df), std::abs(dzc)});
      }
    };
    RunClosedLoop(model, spec, &nmpc, cb);
  }
  state.counters["instances"] = instances;
  state.counters["sqp_mean_ms"] = Mean(t_sqp);
  state.counters["sqp_median_ms"] = Median(t_sqp);
  state.counters["ipopt_mean_ms"] = Mean(t_ip);
  state.counters["ipopt_median_ms"] = Median(t_ip);
  state.counters["ratio_mean"] = Mean(t_ip) / std::max(1e-12, Mean(t_sqp));
  state.counters["step_mean_ms"] = Mean(t_step);
  state.counters["step_median_ms"] = Median(t_step);
  state.counters["ratio_vs_step_mean"] = Mean(t_ip) / std::max(1e-12, Mean(t_step));
  state.counters["worst_first_move_scaled"] = worst_first_move;
  state.counters["sqp_iters"] = Mean(it_sqp);
  state.counters["ipopt_iters"] = Mean(it_ip);
  state.counters["sqp_evals"] = Mean(ev_sqp);
  state.counters["ipopt_evals"] = Mean(ev_ip);
  state.counters["worst_dz_scaled"] = worst_dz;
  state.counters["worst_df_rel"] = worst_df;
  state.counters["sqp_failed"] = sqp_failed;
  state.counters["ipopt_failed"] = ipopt_failed;
}
// Scenario 2 (tight envelope: the upthrust row is active on the way to 108 m) and scenario 3
// (all zones), every 8th sample of the first 160.
// Third argument: 1 = IPOPT gets the problem's Gauss-Newton Hessian (as our SQP), 0 = its
// limited-memory approximation.
BENCHMARK_CAPTURE(BM_SqpVsIpopt, scenario_2, "2")
    ->Args({8, 160, 1})
    ->Args({40, 160, 0})
    ->Unit(benchmark::kSecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_SqpVsIpopt, scenario_3, "3")
    ->Args({8, 160, 1})
    ->Unit(benchmark::kSecond)
    ->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
