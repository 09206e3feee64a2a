// The generated C controller against the library's, step by step on identical inputs (issue 26:
// the generated RNMPC_MZ step <= 0.5x the library's in the same run; the library's RNMPC_MZ
// <= 50 us and NMPC_SRM <= 25 us mean in scenario 2). The library's closed loop of scenario 2
// is run once per controller and its measurements, set-points and applied inputs are recorded;
// then the library controller (fresh, MultiModelNmpc::Step) and the generated one (srmpc
// codegen, compiled here with `cc -O3 -std=c99 -ffp-contract=off`, the optimization level of the
// library's Release build, and loaded with dlopen) replay
// them in alternation, `repeats` times, each step timed on its own. Counters: mean, p99 and max
// per step [us] for both (wall clock) and their ratio, the mean and max of the thread's CPU
// time per step (the scheduler's preemptions excluded), plus the largest move difference (a check
// that both solved the same problems). Run: build/bin/bench_codegen [--benchmark_filter=...] (needs
// cc on PATH)
#include <benchmark/benchmark.h>
#include <dlfcn.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <vector>

#include "srmpc/codegen/codegen.h"
#include "srmpc/common/timing.h"
#include "srmpc/rnmpc/closed_loop.h"
#include "srmpc/rnmpc/robustness.h"

namespace {

using namespace srmpc;
using namespace srmpc::rnmpc;
namespace fs = std::filesystem;

const fs::path kManifest = fs::path(SRMPC_SOURCE_DIR) / "models" / "manifest.json";

struct Sample {
  esp::Inputs applied;
  Eigen::Vector2d y, r;
  int nominal;  // the library's nominal model at this sample (RNMPC_MZ's schedule)
  esp::Inputs commanded;
};

struct Recording {
  esp::Inputs u0;
  Eigen::Vector2d y0;
  bool tight = false;  // the envelope of the run
  std::vector<Sample> samples;
};

// The closed loop of `spec` on `plant` (default the nominal model; a robustness episode's
// perturbed plant with its setup), the controller built on the nominal model.
Recording Record(const ScenarioSpec& spec, const ControllerConfig& config,
                 const narx::ModelsManifest& manifest, const esp::Model& plant = esp::Model(),
                 const PlantSetup& setup = {}) {
  const esp::Model model;
  Controller c = MakeController(model, spec, config, &manifest);
  Recording rec;
  ClosedLoopCallbacks cb;
  cb.schedule_nominal = c.schedule_nominal;
  cb.on_sample = [&](const SampleRecord& r) {
    rec.samples.push_back({{},
                           {r.y_measured[0], r.y_measured[1]},
                           {r.setpoint[0], r.setpoint[1]},
                           c.nmpc->nominal(),
                           r.commanded});
  };
  const ClosedLoopResult result = RunClosedLoop(plant, spec, c.nmpc.get(), cb, setup);
  rec.u0 = InitialInputs(plant, spec);
  rec.tight = std::isfinite(spec.envelope.H_max_m);
  rec.y0 = {result.records[0].y_plant[0], result.records[0].y_plant[1]};
  for (std::size_t k = 0; k < rec.samples.size(); ++k) {
    rec.samples[k].applied = k == 0 ? rec.u0 : result.records[k - 1].applied;
  }
  return rec;
}

// The generated package compiled into a shared object.
struct Generated {
  void* handle = nullptr;
  void (*init)(void*, const double*, const double*) = nullptr;
  int (*step)(void*, const double*, const double*, const void*, double*) = nullptr;
  void (*set_applied)(void*, const double*) = nullptr;
  const void* tight = nullptr;  // SRMPC_ENVELOPE_TIGHT and _STANDARD
  const void* standard = nullptr;
  std::vector<unsigned char> state;
};

bool Load(const ControllerConfig& config, const narx::ModelsManifest& manifest, Generated* g) {
  const fs::path dir =
      fs::temp_directory_path() / ("srmpc_bench_codegen_" + std::to_string(::getpid()));
  codegen::CodegenOptions options;
  options.controller = config;
  codegen::WritePackage(codegen::GenerateController(esp::Model(), manifest, options), dir);
  std::ofstream(dir / "size.c") << "#include <stddef.h>\n#include \"srmpc_controller.h\"\n"
                                   "size_t bench_ctrl_size(void) { return sizeof(srmpc_ctrl); }\n";
  const fs::path so = dir / "controller.so";
  const std::string cmd = "cc -std=c99 -O3 -ffp-contract=off -shared -fPIC -I'" + dir.string() +
                          "' -o '" + so.string() + "' '" + (dir / "srmpc_models.c").string() +
                          "' '" + (dir / "srmpc_qp.c").string() + "' '" +
                          (dir / "srmpc_runtime.c").string() + "' '" + (dir / "size.c").string() +
                          "' -lm";
  if (std::system(cmd.c_str()) != 0) return false;
  g->handle = dlopen(so.c_str(), RTLD_NOW | RTLD_LOCAL);
  fs::remove_all(dir);
  if (!g->handle) return false;
  const auto size = reinterpret_cast<std::size_t (*)()>(dlsym(g->handle, "bench_ctrl_size"));
  g->init = reinterpret_cast<decltype(g->init)>(dlsym(g->handle, "srmpc_ctrl_init"));
  g->step = reinterpret_cast<decltype(g->step)>(dlsym(g->handle, "srmpc_ctrl_step"));
  g->set_applied =
      reinterpret_cast<decltype(g->set_applied)>(dlsym(g->handle, "srmpc_ctrl_set_applied"));
  g->tight = dlsym(g->handle, "SRMPC_ENVELOPE_TIGHT");
  g->standard = dlsym(g->handle, "SRMPC_ENVELOPE_STANDARD");
  if (!size || !g->init || !g->step || !g->set_applied || !g->tight || !g->standard) return false;
  g->state.assign(size(), 0);
  return true;
}

struct Stats {
  std::vector<double> us;
  void Add(double v) { us.push_back(v); }
  double Mean() const {
    double s = 0;
    for (double v : us) s += v;
    return us.empty() ? 0 : s / us.size();
  }
  double Quantile(double q) const {
    std::vector<double> v = us;
    std::sort(v.begin(), v.end());
    return v.empty() ? 0 : v[std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()))];
  }
  double Max() const { return us.empty() ? 0 : *std::max_element(us.begin(), us.end()); }
};

// This thread's CPU time [us]: unlike the wall clock it does not count the time the scheduler
// gives to other processes, so its maximum is the step's own worst case.
double ThreadCpuUs() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e6 * t.tv_sec + 1e-3 * t.tv_nsec;
}

struct Timings {
  Stats wall, cpu;
};

// One replay by the library's controller: per-step times into *t.
void ReplayLibrary(const ScenarioSpec& spec, const ControllerConfig& config,
                   const narx::ModelsManifest& manifest, const Recording& rec, Timings* t,
                   double* max_df) {
  const esp::Model model;
  Controller c = MakeController(model, spec, config, &manifest);
  c.nmpc->Reset(rec.u0, rec.y0);
  for (const Sample& s : rec.samples) {
    c.nmpc->SetNominal(s.nominal);
    SqpSummary summary;
    const double c0 = ThreadCpuUs();
    const auto t0 = Clock::now();
    const esp::Inputs u = c.nmpc->Step(s.applied, s.y, s.r, &summary);
    t->wall.Add(1e3 * MsSince(t0));
    t->cpu.Add(ThreadCpuUs() - c0);
    *max_df = std::max(*max_df, std::abs(u.f_Hz - s.commanded.f_Hz));
  }
}

void ReplayGenerated(Generated* g, const Recording& rec, Timings* t, double* max_df) {
  void* c = g->state.data();
  const double u0[2] = {rec.u0.f_Hz, rec.u0.zc}, y0[2] = {rec.y0[0], rec.y0[1]};
  g->init(c, u0, y0);
  for (const Sample& s : rec.samples) {
    const double ua[2] = {s.applied.f_Hz, s.applied.zc}, y[2] = {s.y[0], s.y[1]},
                 r[2] = {s.r[0], s.r[1]};
    double u[2];
    g->set_applied(c, ua);
    const double c0 = ThreadCpuUs();
    const auto t0 = Clock::now();
    g->step(c, y, r, rec.tight ? g->tight : g->standard, u);
    t->wall.Add(1e3 * MsSince(t0));
    t->cpu.Add(ThreadCpuUs() - c0);
    *max_df = std::max(*max_df, std::abs(u[0] - s.commanded.f_Hz));
  }
}

// A built-in scenario, or "2-outside": scenario 2's first 130 samples from 60 Hz with the choke
// at 0.12, outside the tight band, where the linearized envelope is infeasible for a while and
// the SQP solves elastic QPs (the largest QPs of the controller: a slack per envelope row).
ScenarioSpec SpecFor(const std::string& id) {
  if (id != "2-outside") return ScenarioSpec::Builtin(id);
  ScenarioSpec spec = ScenarioSpec::Builtin("2");
  spec.initial_inputs = esp::Inputs{60.0, 0.12};
  spec.samples = 130;
  return spec;
}

void BM_GeneratedAgainstLibrary(benchmark::State& state, ControllerKind kind, const char* id) {
  const narx::ModelsManifest manifest = narx::ReadManifest(kManifest);
  const ScenarioSpec spec = SpecFor(id);
  ControllerConfig config;
  config.kind = kind;
  const Recording rec = Record(spec, config, manifest);
  Generated g;
  if (!Load(config, manifest, &g)) {
    state.SkipWithError("cannot generate or compile the package (cc on PATH?)");
    return;
  }
  Timings lib_t, gen_t;
  double lib_df = 0, gen_df = 0;
  const int repeats = static_cast<int>(state.range(0));
  for (auto _ : state) {
    for (int i = 0; i < repeats; ++i) {  // alternated, so that both see the same machine load
      ReplayLibrary(spec, config, manifest, rec, &lib_t, &lib_df);
      ReplayGenerated(&g, rec, &gen_t, &gen_df);
    }
  }
  const Stats &lib = lib_t.wall, &gen = gen_t.wall;
  state.counters["lib_cpu_mean_us"] = lib_t.cpu.Mean();
  state.counters["lib_cpu_max_us"] = lib_t.cpu.Max();
  state.counters["gen_cpu_mean_us"] = gen_t.cpu.Mean();
  state.counters["gen_cpu_max_us"] = gen_t.cpu.Max();
  state.counters["lib_mean_us"] = lib.Mean();
  state.counters["lib_p99_us"] = lib.Quantile(0.99);
  state.counters["lib_max_us"] = lib.Max();
  state.counters["gen_mean_us"] = gen.Mean();
  state.counters["gen_p99_us"] = gen.Quantile(0.99);
  state.counters["gen_max_us"] = gen.Max();
  state.counters["ratio_mean"] = gen.Mean() / lib.Mean();
  state.counters["ratio_p99"] = gen.Quantile(0.99) / lib.Quantile(0.99);
  state.counters["steps"] = static_cast<double>(gen.us.size());
  state.counters["max_df_lib_Hz"] = lib_df;
  state.counters["max_df_gen_Hz"] = gen_df;
  dlclose(g.handle);
}
BENCHMARK_CAPTURE(BM_GeneratedAgainstLibrary, RNMPC_MZ_scenario_2, ControllerKind::kRnmpcMz, "2")
    ->Arg(20)
    ->Iterations(1)
    ->Unit(benchmark::kSecond);
BENCHMARK_CAPTURE(BM_GeneratedAgainstLibrary, NMPC_SRM_scenario_2, ControllerKind::kNmpcSrm, "2")
    ->Arg(20)
    ->Iterations(1)
    ->Unit(benchmark::kSecond);
BENCHMARK_CAPTURE(BM_GeneratedAgainstLibrary, RNMPC_SZ_scenario_2, ControllerKind::kRnmpcSz, "2")
    ->Arg(20)
    ->Iterations(1)
    ->Unit(benchmark::kSecond);
BENCHMARK_CAPTURE(BM_GeneratedAgainstLibrary, RNMPC_MZ_scenario_3t, ControllerKind::kRnmpcMz, "3t")
    ->Arg(20)
    ->Iterations(1)
    ->Unit(benchmark::kSecond);

BENCHMARK_CAPTURE(BM_GeneratedAgainstLibrary, RNMPC_MZ_outside_band, ControllerKind::kRnmpcMz,
                  "2-outside")
    ->Arg(20)
    ->Iterations(1)
    ->Unit(benchmark::kSecond);

// The first `episodes` robustness episodes of campaign seed 2026 (perturbed plants, set-points
// near the limits, both envelopes), RNMPC_MZ on every zone: the campaign's steps, replayed by
// both controllers. The CPU-time maximum is the steps' own worst case; the wall-clock one adds
// whatever the scheduler gave other processes.
void BM_GeneratedAgainstLibraryEpisodes(benchmark::State& state) {
  const narx::ModelsManifest manifest = narx::ReadManifest(kManifest);
  const esp::Model nominal;
  const CampaignConfig campaign;
  ControllerConfig config;
  config.kind = ControllerKind::kRnmpcMz;
  std::vector<std::pair<ScenarioSpec, Recording>> runs;
  for (int i = 0; i < state.range(0); ++i) {
    const EpisodeDraw draw = DrawEpisode(campaign, nominal, 2026, i);
    PlantSetup setup;
    setup.envelope_model = &nominal;
    setup.disturbances = draw.plant_disturbances;
    runs.emplace_back(draw.spec,
                      Record(draw.spec, config, manifest, esp::Model(draw.plant_params), setup));
  }
  Generated g;
  if (!Load(config, manifest, &g)) {
    state.SkipWithError("cannot generate or compile the package (cc on PATH?)");
    return;
  }
  Timings lib, gen;
  double lib_df = 0, gen_df = 0;
  for (auto _ : state) {
    for (const auto& [spec, rec] : runs) {
      ReplayLibrary(spec, config, manifest, rec, &lib, &lib_df);
      ReplayGenerated(&g, rec, &gen, &gen_df);
    }
  }
  state.counters["lib_cpu_mean_us"] = lib.cpu.Mean();
  state.counters["lib_cpu_p99_us"] = lib.cpu.Quantile(0.99);
  state.counters["lib_cpu_max_us"] = lib.cpu.Max();
  state.counters["lib_wall_max_us"] = lib.wall.Max();
  state.counters["gen_cpu_mean_us"] = gen.cpu.Mean();
  state.counters["gen_cpu_p99_us"] = gen.cpu.Quantile(0.99);
  state.counters["gen_cpu_max_us"] = gen.cpu.Max();
  state.counters["gen_wall_max_us"] = gen.wall.Max();
  state.counters["steps"] = static_cast<double>(gen.cpu.us.size());
  state.counters["max_df_gen_Hz"] = gen_df;
  dlclose(g.handle);
}
BENCHMARK(BM_GeneratedAgainstLibraryEpisodes)->Arg(60)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
