// bench_qp — latency of srmpc::qp::Solver.
//
//  * Mpc/Cold, Mpc/Warm: MPC-shaped QPs (n = 12, m = 200, mpc_problem.h). Each iteration
//    times Update(q, l, u) + Solve() of one instance; Cold forgets the working set first,
//    Warm follows a closed-loop trajectory and hot starts from the previous step. Per-solve
//    times are collected and reported as median_us / p99_us counters.
//  * MarosMeszaros/<name>/srmpc and /ipopt: Setup() + Solve() (resp. IPOPT's OptimizeTNLP) on
//    each problem of tests/data/qp/maros_meszaros; after the run a table of median times and
//    the IPOPT / srmpc time ratio is printed.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <time.h>

#include <benchmark/benchmark.h>

#include "mpc_problem.h"
#include "srmpc/qp/problem_io.h"
#include "srmpc/qp/solver.h"
#ifdef SRMPC_HAVE_IPOPT
#include "ipopt_qp.h"
#endif

namespace srmpc::qp::bench {
namespace {

using Clock = std::chrono::steady_clock;

// CPU time of this thread in seconds: less sensitive than wall time to other processes on a
// shared machine (reported next to the wall-time figures).
double ThreadCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = p * (v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - lo) * (v[hi] - v[lo]);
}

void Report(benchmark::State& state, const std::vector<double>& us,
            const std::vector<double>& cpu_us, double iters, int failed) {
  state.counters["cpu_median_us"] = Percentile(cpu_us, 0.5);
  state.counters["cpu_p99_us"] = Percentile(cpu_us, 0.99);
  state.counters["median_us"] = Percentile(us, 0.5);
  state.counters["p99_us"] = Percentile(us, 0.99);
  state.counters["max_us"] = Percentile(us, 1.0);
  state.counters["qp_iters"] = us.empty() ? 0.0 : iters / us.size();
  state.counters["not_solved"] = failed;
}

// Feasible instances of one MPC system (initial states whose QP is solvable).
struct MpcSet {
  MpcQp mpc;
  std::vector<Eigen::VectorXd> x0;
};

const MpcSet& Instances() {
  static const MpcSet set = [] {
    MpcSet s;
    s.mpc = MakeMpcQp(2026);
    Rng rng(7);
    Solver solver;
    Eigen::VectorXd q, l, u;
    s.mpc.Vectors(Eigen::VectorXd::Zero(2 * s.mpc.nx), &q, &l, &u);
    solver.Setup(s.mpc.P, q, s.mpc.A, l, u);
    while (s.x0.size() < 500) {
      const Eigen::VectorXd x0 = RandomState(s.mpc, &rng);
      s.mpc.Vectors(x0, &q, &l, &u);
      solver.Update(q, l, u);
      solver.ColdStart();
      if (solver.Solve() == Status::kSolved) s.x0.push_back(x0);
    }
    return s;
  }();
  return set;
}

void BM_MpcCold(benchmark::State& state) {
  const MpcSet& set = Instances();
  Solver solver;
  Eigen::VectorXd q, l, u;
  set.mpc.Vectors(set.x0[0], &q, &l, &u);
  solver.Setup(set.mpc.P, q, set.mpc.A, l, u);
  std::vector<double> us, cpu_us;
  us.reserve(1 << 16);
  cpu_us.reserve(1 << 16);
  double iters = 0;
  int failed = 0;
  size_t k = 0;
  for (auto _ : state) {
    set.mpc.Vectors(set.x0[k++ % set.x0.size()], &q, &l, &u);
    const double c0 = ThreadCpuSeconds();
    const auto t0 = Clock::now();
    solver.Update(q, l, u);
    solver.ColdStart();
    const Status st = solver.Solve();
    const double dt = std::chrono::duration<double>(Clock::now() - t0).count();
    const double dc = ThreadCpuSeconds() - c0;
    state.SetIterationTime(dt);
    us.push_back(dt * 1e6);
    cpu_us.push_back(dc * 1e6);
    iters += solver.info().iterations;
    failed += st != Status::kSolved;
  }
  Report(state, us, cpu_us, iters, failed);
}

// Closed loop: apply the first input, add a small disturbance (0.002 per state), re-solve from the
// previous working set. Restarts from a fresh instance every 50 steps so many active sets are
// visited. Only instances with a solution are timed: a disturbed state whose QP is infeasible is
// found by an untimed probe solve (a second solver) and replaced by a restart, and is counted apart
// in `not_solved` (the timed solves that still fail, expected 0) and `skipped_infeasible`.
void BM_MpcWarm(benchmark::State& state) {
  const MpcSet& set = Instances();
  const MpcQp& mpc = set.mpc;
  Solver solver;
  Eigen::VectorXd q, l, u;
  Eigen::VectorXd x = set.x0[0];
  mpc.Vectors(x, &q, &l, &u);
  solver.Setup(mpc.P, q, mpc.A, l, u);
  solver.Solve();
  Rng rng(11);
  std::vector<double> us, cpu_us;
  us.reserve(1 << 16);
  cpu_us.reserve(1 << 16);
  double iters = 0;
  int failed = 0, skipped = 0;
  size_t step = 0, restart = 0;
  Solver probe;
  for (auto _ : state) {
    if (++step % 50 == 0) {
      x = set.x0[++restart % set.x0.size()];
    } else {
      const Eigen::VectorXd u0 = solver.solution().x.head(mpc.nu);
      x.head(mpc.nx) = mpc.Ad * x.head(mpc.nx) + mpc.Bd * u0;
      for (int i = 0; i < mpc.nx; ++i) x[i] += 0.002 * rng.Normal();
      mpc.Vectors(x, &q, &l, &u);
      probe.Setup(mpc.P, q, mpc.A, l, u);
      if (probe.Solve() != Status::kSolved) {
        // Infeasible disturbed state: restart from a known-feasible instance instead.
        ++skipped;
        x = set.x0[++restart % set.x0.size()];
      }
    }
    mpc.Vectors(x, &q, &l, &u);
    const double c0 = ThreadCpuSeconds();
    const auto t0 = Clock::now();
    solver.Update(q, l, u);
    const Status st = solver.Solve();
    const double dt = std::chrono::duration<double>(Clock::now() - t0).count();
    const double dc = ThreadCpuSeconds() - c0;
    state.SetIterationTime(dt);
    if (st != Status::kSolved) {
      ++failed;  // a solvable instance the warm-started solver failed on (reported)
      continue;
    }
    us.push_back(dt * 1e6);
    cpu_us.push_back(dc * 1e6);
    iters += solver.info().iterations;
  }
  Report(state, us, cpu_us, iters, failed);
  state.counters["skipped_infeasible"] = skipped;
}

void BM_MpcSetupAndSolve(benchmark::State& state) {
  const MpcSet& set = Instances();
  Eigen::VectorXd q, l, u;
  std::vector<double> us, cpu_us;
  size_t k = 0;
  double iters = 0;
  int failed = 0;
  for (auto _ : state) {
    set.mpc.Vectors(set.x0[k++ % set.x0.size()], &q, &l, &u);
    const double c0 = ThreadCpuSeconds();
    const auto t0 = Clock::now();
    Solver solver;
    solver.Setup(set.mpc.P, q, set.mpc.A, l, u);
    const Status st = solver.Solve();
    const double dt = std::chrono::duration<double>(Clock::now() - t0).count();
    const double dc = ThreadCpuSeconds() - c0;
    state.SetIterationTime(dt);
    us.push_back(dt * 1e6);
    cpu_us.push_back(dc * 1e6);
    iters += solver.info().iterations;
    failed += st != Status::kSolved;
  }
  Report(state, us, cpu_us, iters, failed);
}

BENCHMARK(BM_MpcCold)->Name("Mpc/Cold")->UseManualTime()->Iterations(20000);
BENCHMARK(BM_MpcWarm)->Name("Mpc/Warm")->UseManualTime()->Iterations(20000);
BENCHMARK(BM_MpcSetupAndSolve)->Name("Mpc/SetupAndSolve")->UseManualTime()->Iterations(5000);

// ------------------------------------------------------------------ Maros–Mészáros

struct MmRow {
  int n = 0, m = 0;
  double ref = 0.0;
  std::vector<double> ours_s, ipopt_s, ours_cpu_s, ipopt_cpu_s;
  double ours_obj = NAN, ipopt_obj = NAN;
  std::string ours_status = "-", ipopt_status = "-";
  int ours_iters = 0, ipopt_iters = 0;
};
std::map<std::string, MmRow>& Table() {
  static std::map<std::string, MmRow> t;
  return t;
}

void RegisterMarosMeszaros() {
  const std::filesystem::path dir =
      std::filesystem::path(SRMPC_TEST_DATA_DIR) / "qp" / "maros_meszaros";
  if (!std::filesystem::exists(dir)) {
    std::fprintf(stderr, "bench_qp: %s is absent; skipping the Maros-Meszaros benchmarks\n",
                 dir.c_str());
    return;
  }
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() == ".json") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  for (const auto& path : files) {
    auto problem = std::make_shared<Problem>(ReadProblemJson(path));
    const std::string name = problem->name;
    MmRow& row = Table()[name];
    row.n = static_cast<int>(problem->q.size());
    row.m = static_cast<int>(problem->A.rows());
    row.ref = problem->reference_objective.value_or(NAN);
    benchmark::RegisterBenchmark(
        ("MarosMeszaros/" + name + "/srmpc").c_str(),
        [problem, name](benchmark::State& state) {
          MmRow& r = Table()[name];
          for (auto _ : state) {
            const double c0 = ThreadCpuSeconds();
            const auto t0 = Clock::now();
            Solver s;
            s.Setup(problem->P, problem->q, problem->A, problem->l, problem->u);
            const Status st = s.Solve();
            const double dt = std::chrono::duration<double>(Clock::now() - t0).count();
            r.ours_cpu_s.push_back(ThreadCpuSeconds() - c0);
            state.SetIterationTime(dt);
            r.ours_s.push_back(dt);
            r.ours_obj = s.info().objective + problem->r;
            r.ours_status = ToString(st);
            r.ours_iters = s.info().iterations;
          }
        })
        ->UseManualTime()
        ->MinTime(0.05)
        ->Unit(benchmark::kMicrosecond);
#ifdef SRMPC_HAVE_IPOPT
    benchmark::RegisterBenchmark(("MarosMeszaros/" + name + "/ipopt").c_str(),
                                 [problem, name](benchmark::State& state) {
                                   MmRow& r = Table()[name];
                                   for (auto _ : state) {
                                     const double c0 = ThreadCpuSeconds();
                                     const IpoptResult res = SolveWithIpopt(*problem);
                                     r.ipopt_cpu_s.push_back(ThreadCpuSeconds() - c0);
                                     state.SetIterationTime(res.seconds);
                                     r.ipopt_s.push_back(res.seconds);
                                     r.ipopt_obj = res.objective;
                                     r.ipopt_status = res.status;
                                     r.ipopt_iters = res.iterations;
                                   }
                                 })
        ->UseManualTime()
        ->Iterations(3)
        ->Unit(benchmark::kMillisecond);
#endif
  }
}

void PrintTable() {
  if (Table().empty()) return;
  std::printf(
      "\nMaros-Meszaros: median wall time of Setup+Solve (srmpc) and OptimizeTNLP (IPOPT)\n");
  std::printf("(wall medians; cpu = thread CPU time medians; ratio = IPOPT / srmpc)\n");
  std::printf("%-10s %4s %5s  %-10s %10s %10s %6s  %-10s %9s %9s %5s  %8s %8s  %8s %8s\n",
              "problem", "n", "m", "srmpc", "wall_us", "cpu_us", "iters", "ipopt", "wall_ms",
              "cpu_ms", "iters", "ratio", "ratio_cpu", "relerr", "relerr_ip");
  std::vector<double> ratios, ratios_cpu;
  int ours_ok = 0;
  for (auto& [name, r] : Table()) {
    const double ours = Percentile(r.ours_s, 0.5), ip = Percentile(r.ipopt_s, 0.5);
    const double ours_c = Percentile(r.ours_cpu_s, 0.5), ip_c = Percentile(r.ipopt_cpu_s, 0.5);
    const double ratio_c = ours_c > 0 && ip_c > 0 ? ip_c / ours_c : NAN;
    if (std::isfinite(ratio_c)) ratios_cpu.push_back(ratio_c);
    const double scale = std::max(1.0, std::abs(r.ref));
    const double err = std::abs(r.ours_obj - r.ref) / scale;
    const double err_ip = std::abs(r.ipopt_obj - r.ref) / scale;
    const double ratio = ours > 0 && ip > 0 ? ip / ours : NAN;
    if (std::isfinite(ratio)) ratios.push_back(ratio);
    ours_ok += r.ours_status == "solved" && err <= 1e-6;
    std::printf(
        "%-10s %4d %5d  %-10s %10.1f %10.1f %6d  %-10s %9.2f %9.2f %5d  %8.1f %8.1f  "
        "%8.1e %8.1e\n",
        name.c_str(), r.n, r.m, r.ours_status.c_str(), ours * 1e6, ours_c * 1e6, r.ours_iters,
        r.ipopt_status.substr(0, 10).c_str(), ip * 1e3, ip_c * 1e3, r.ipopt_iters, ratio, ratio_c,
        err, err_ip);
  }
  std::printf(
      "srmpc solved to 1e-6 relative: %d / %zu; IPOPT/srmpc wall-time ratio: median "
      "%.1f, min %.1f, max %.1f; CPU-time ratio: median %.1f, min %.1f, max %.1f\n",
      ours_ok, Table().size(), Percentile(ratios, 0.5), Percentile(ratios, 0.0),
      Percentile(ratios, 1.0), Percentile(ratios_cpu, 0.5), Percentile(ratios_cpu, 0.0),
      Percentile(ratios_cpu, 1.0));
}

}  // namespace
}  // namespace srmpc::qp::bench

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  srmpc::qp::bench::RegisterMarosMeszaros();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  srmpc::qp::bench::PrintTable();
  return 0;
}
