// srmpc::codegen: the generated C99 controller against the library's own controller runs.
// Each test generates a package from the shipped manifest, compiles it with the system C
// compiler (strict C99, warnings as errors) together with a replay driver written against the
// package's API, and replays the library's closed-loop runs of the scenarios: the measurements,
// set-points, applied inputs and envelope go in, and the generated controller must command the
// library's moves with the library's statuses.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <sstream>

#include "common/test_util.h"
#include "narx/runtime_test_util.h"
#include "srmpc/codegen/codegen.h"
#include "srmpc/common/atomic_file.h"
#include "srmpc/common/error.h"
#include "srmpc/common/format.h"
#include "srmpc/esp_model/envelope.h"
#include "srmpc/esp_model/steady_state.h"
#include "srmpc/rnmpc/closed_loop.h"
#include "srmpc/rnmpc/controllers.h"
#include "srmpc/rnmpc/robustness.h"

namespace srmpc {
namespace {

namespace fs = std::filesystem;
using rnmpc::ControllerKind;

const fs::path kManifest = fs::path(SRMPC_SOURCE_DIR) / "models" / "manifest.json";
constexpr const char* kStrictFlags =
    "-std=c99 -pedantic -Wall -Wextra -Werror -O2 -ffp-contract=off";

bool Have(const std::string& tool) {
  return std::system((tool + " --version > /dev/null 2>&1").c_str()) == 0;
}

// The replay driver: reads "k H_meas qc_meas H_sp qc_sp f_applied zc_applied" lines and prints
// "f zc code fallback" per step. It uses stdio; the package itself must not.
const char* kDriver = R"(#include <stdio.h>
#include <string.h>
#include "srmpc_controller.h"
static srmpc_ctrl c;
int main(int argc, char** argv) {
  const srmpc_envelope* env = strcmp(argv[1], "tight") == 0 ? &SRMPC_ENVELOPE_TIGHT
                                                            : &SRMPC_ENVELOPE_STANDARD;
  double u0[2], y0[2], y[2], sp[2], ua[2], u[2];
  int k;
  (void)argc;
  if (scanf("%lf %lf %lf %lf", &u0[0], &u0[1], &y0[0], &y0[1]) != 4) return 2;
  srmpc_ctrl_init(&c, u0, y0);
  while (scanf("%d %lf %lf %lf %lf %lf %lf", &k, &y[0], &y[1], &sp[0], &sp[1], &ua[0], &ua[1]) ==
         7) {
    int code;
    srmpc_ctrl_set_applied(&c, ua);
    code = srmpc_ctrl_step(&c, y, sp, env, u);
    printf("%d %.17g %.17g %d %d %d %d %d\n", k, u[0], u[1], code, c.fallback, c.iterations,
           c.elastic_qps, c.backtracks);
  }
  return 0;
}
)";

struct LibraryRun {
  std::string input;  // the driver's stdin
  std::vector<std::array<double, 2>> moves;
  std::vector<int> codes, fallbacks;
};

int StatusCode(const std::string& s) {
  static const std::map<std::string, int> codes = {
      {"converged", 0},          {"iteration_limit", 1}, {"time_limit", 2},       {"infeasible", 3},
      {"line_search_failed", 4}, {"qp_failed", 5},       {"prediction_failed", 6}};
  const auto it = codes.find(s);
  return it == codes.end() ? -1 : it->second;
}

// The library's closed loop of `spec` with the controller built on the nominal model, on
// `plant` (the nominal plant, or a robustness episode's perturbed one with its setup).
LibraryRun RunLibrary(const rnmpc::ScenarioSpec& spec, const esp::Model& plant,
                      const rnmpc::ControllerConfig& config, const rnmpc::NmpcOptions& options,
                      const rnmpc::PlantSetup& setup = {},
                      const fs::path& manifest_path = kManifest) {
  const esp::Model nominal;
  const narx::ModelsManifest manifest = narx::ReadManifest(manifest_path);
  rnmpc::Controller c = rnmpc::MakeController(nominal, spec, config, &manifest, options);
  rnmpc::ClosedLoopCallbacks cb;
  cb.schedule_nominal = c.schedule_nominal;
  const rnmpc::ClosedLoopResult result = rnmpc::RunClosedLoop(plant, spec, c.nmpc.get(), cb, setup);
  const esp::Inputs u0 = rnmpc::InitialInputs(plant, spec);
  LibraryRun run;
  std::ostringstream in;
  in.precision(17);
  in << u0.f_Hz << " " << u0.zc << " " << result.records[0].y_plant[0] << " "
     << result.records[0].y_plant[1] << "\n";
  for (std::size_t k = 0; k < result.records.size(); ++k) {
    const rnmpc::SampleRecord& r = result.records[k];
    const esp::Inputs applied = k == 0 ? u0 : result.records[k - 1].applied;
    in << k << " " << r.y_measured[0] << " " << r.y_measured[1] << " " << r.setpoint[0] << " "
       << r.setpoint[1] << " " << applied.f_Hz << " " << applied.zc << "\n";
    run.moves.push_back({r.commanded.f_Hz, r.commanded.zc});
    run.codes.push_back(StatusCode(r.status));
    run.fallbacks.push_back(r.fallback ? 1 : 0);
  }
  run.input = in.str();
  return run;
}

LibraryRun RunLibrary(const std::string& scenario, const rnmpc::ControllerConfig& config,
                      const rnmpc::NmpcOptions& options) {
  rnmpc::ScenarioSpec spec = rnmpc::ScenarioSpec::Builtin(scenario);
  spec.constraint_correction = options.constraint_correction;
  spec.envelope_backoff_m = options.envelope_backoff_m;
  return RunLibrary(spec, esp::Model(), config, options);
}

// Generates the package into dir/pkg and builds the driver with `cc` (a compiler, possibly with
// extra flags); returns the binary.
fs::path BuildReplay(const codegen::CodegenOptions& options, const fs::path& dir,
                     const std::string& cc, const fs::path& manifest_path = kManifest) {
  const narx::ModelsManifest manifest = narx::ReadManifest(manifest_path);
  const codegen::GeneratedPackage p = codegen::GenerateController(esp::Model(), manifest, options);
  const fs::path pkg = dir / "pkg";
  codegen::WritePackage(p, pkg);
  std::ofstream(dir / "driver.c") << kDriver;
  const fs::path bin = dir / "replay";
  const std::string cmd =
      cc + " " + kStrictFlags + " -I'" + pkg.string() + "' -o '" + bin.string() + "' '" +
      (dir / "driver.c").string() + "' '" + (pkg / "srmpc_models.c").string() + "' '" +
      (pkg / "srmpc_qp.c").string() + "' '" + (pkg / "srmpc_runtime.c").string() + "' -lm > '" +
      (dir / "cc.log").string() + "' 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd << "\n" << test::ReadFile(dir / "cc.log");
  return bin;
}

struct ReplayResult {
  double max_df = 0, max_dzc = 0;
  int status_mismatches = 0, steps = 0, nonzero_codes = 0;
  int sqp_iterations = 0, elastic_qps = 0, backtracks = 0;  // paths the replay went through
};

ReplayResult Replay(const fs::path& bin, const std::string& envelope, const LibraryRun& run,
                    const fs::path& dir) {
  std::ofstream(dir / "in.txt") << run.input;
  const std::string cmd = "'" + bin.string() + "' " + envelope + " < '" +
                          (dir / "in.txt").string() + "' > '" + (dir / "out.txt").string() + "'";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::istringstream out(test::ReadFile(dir / "out.txt"));
  ReplayResult r;
  int k, code, fallback, iterations, elastic, backtracks;
  double f, zc;
  while (out >> k >> f >> zc >> code >> fallback >> iterations >> elastic >> backtracks) {
    r.sqp_iterations += iterations;
    r.elastic_qps += elastic;
    r.backtracks += backtracks;
    if (k < 0 || k >= static_cast<int>(run.moves.size())) break;
    r.max_df = std::max(r.max_df, std::abs(f - run.moves[k][0]));
    r.max_dzc = std::max(r.max_dzc, std::abs(zc - run.moves[k][1]));
    if (code != run.codes[k] || fallback != run.fallbacks[k]) ++r.status_mismatches;
    if (code != 0) ++r.nonzero_codes;
    ++r.steps;
  }
  return r;
}

// Checks one replay against its library run (moves within 1e-6 Hz / 1e-8, same statuses).
void ExpectMatches(const ReplayResult& r, const LibraryRun& run, const std::string& what) {
  std::printf(
      "[codegen] %s: %d steps, max |df| %.3g Hz, max |dZc| %.3g, %d non-converged steps, "
      "%d status mismatches; %d SQP iterations, %d elastic QPs, %d backtracks\n",
      what.c_str(), r.steps, r.max_df, r.max_dzc, r.nonzero_codes, r.status_mismatches,
      r.sqp_iterations, r.elastic_qps, r.backtracks);
  EXPECT_EQ(r.steps, static_cast<int>(run.moves.size())) << what;
  EXPECT_LE(r.max_df, 1e-6) << what;
  EXPECT_LE(r.max_dzc, 1e-8) << what;
  EXPECT_EQ(r.status_mismatches, 0) << what;
}

std::string EnvelopeOf(const std::string& scenario) {
  return std::isfinite(rnmpc::ScenarioSpec::Builtin(scenario).envelope.H_max_m) ? "tight"
                                                                                : "standard";
}

// Generates, builds and replays every scenario for one controller; moves within 1e-6 Hz and
// 1e-8, same statuses at every step.
void ExpectEquivalent(const rnmpc::ControllerConfig& config, const rnmpc::NmpcOptions& nmpc,
                      const std::vector<std::string>& scenarios, const std::string& cc = "cc") {
  if (!Have(cc)) GTEST_SKIP() << "no C compiler '" << cc << "' on PATH";
  test::TempDir dir;
  codegen::CodegenOptions options;
  options.controller = config;
  options.nmpc = nmpc;
  const fs::path bin = BuildReplay(options, dir.path(), cc);
  ASSERT_TRUE(fs::exists(bin));
  for (const std::string& s : scenarios) {
    const LibraryRun run = RunLibrary(s, config, nmpc);
    const ReplayResult r = Replay(bin, EnvelopeOf(s), run, dir.path());
    ExpectMatches(r, run,
                  std::string(rnmpc::ToString(config.kind)) + " scenario " + s + " (" + cc + ")");
  }
}

const std::vector<std::string> kScenarios = {"1", "1n", "2", "3", "3t"};

rnmpc::ControllerConfig Config(ControllerKind kind, std::vector<int> ensemble = {1, 2, 3, 4}) {
  rnmpc::ControllerConfig c;
  c.kind = kind;
  c.ensemble = std::move(ensemble);
  return c;
}

TEST(CodegenEquivalence, NmpcSrmReplaysEveryScenario) {
  ExpectEquivalent(Config(ControllerKind::kNmpcSrm), rnmpc::NmpcOptions(), kScenarios);
}

TEST(CodegenEquivalence, RnmpcSzReplaysEveryScenario) {
  ExpectEquivalent(Config(ControllerKind::kRnmpcSz), rnmpc::NmpcOptions(), kScenarios);
}

TEST(CodegenEquivalence, RnmpcMzReplaysEveryScenario) {
  ExpectEquivalent(Config(ControllerKind::kRnmpcMz), rnmpc::NmpcOptions(), kScenarios);
}

TEST(CodegenEquivalence, RnmpcMzZoneOneAloneReplaysTheTightScenarios) {
  ExpectEquivalent(Config(ControllerKind::kRnmpcMz, {1}), rnmpc::NmpcOptions(), {"3", "3t"});
}

TEST(CodegenEquivalence, CorrectedConstraintFormsReplay) {
  for (const auto form :
       {rnmpc::ConstraintCorrection::kOwn, rnmpc::ConstraintCorrection::kNominal}) {
    rnmpc::NmpcOptions o;
    o.constraint_correction = form;
    o.envelope_backoff_m = 0.01;
    ExpectEquivalent(Config(ControllerKind::kRnmpcMz), o, {"2", "3t"});
    ExpectEquivalent(Config(ControllerKind::kRnmpcSz), o, {"2"});
  }
}

// Starts outside the tight band (60 Hz with the choke nearly shut: H above k_dt q^2 and H_max):
// the rate limits keep the first predictions outside, the linearized envelope is infeasible
// and the SQP runs elastic QPs (the QP's proximal loop). (Their accepted steps are all full
// ones; FailedEvaluationsAndFallbacksReplay covers the backtracking.)
TEST(CodegenEquivalence, StartsOutsideTheBandReplayElasticMode) {
  if (!Have("cc")) GTEST_SKIP() << "no C compiler (cc) on PATH";
  int elastic = 0, backtracks = 0;
  for (const auto kind :
       {ControllerKind::kNmpcSrm, ControllerKind::kRnmpcSz, ControllerKind::kRnmpcMz}) {
    test::TempDir dir;
    codegen::CodegenOptions options;
    options.controller = Config(kind);
    const fs::path bin = BuildReplay(options, dir.path(), "cc");
    for (const esp::Inputs u0 :
         {esp::Inputs{60.0, 0.12}, esp::Inputs{58.0, 0.10}, esp::Inputs{31.0, 0.58}}) {
      rnmpc::ScenarioSpec spec = rnmpc::ScenarioSpec::Builtin("2");
      spec.initial_inputs = u0;
      spec.samples = 130;  // past the second set-point change (k = 120)
      const LibraryRun run = RunLibrary(spec, esp::Model(), options.controller, {});
      const ReplayResult r = Replay(bin, "tight", run, dir.path());
      ExpectMatches(r, run,
                    std::string(rnmpc::ToString(kind)) + " from (" + FormatNumber(u0.f_Hz) +
                        " Hz, " + FormatNumber(u0.zc) + ")");
      elastic += r.elastic_qps;
      backtracks += r.backtracks;
    }
  }
  EXPECT_GT(elastic, 0) << "no elastic QP: the test no longer covers elastic mode";
  std::printf("[codegen] outside starts: %d elastic QPs, %d line-search backtracks\n", elastic,
              backtracks);
}

TEST(CodegenEquivalence, ClangBuildsAndReplaysToo) {
  ExpectEquivalent(Config(ControllerKind::kRnmpcMz), rnmpc::NmpcOptions(), {"2", "3t"}, "clang");
}

// The portable scalar sweeps (what a target without SSE2 compiles) replay as the SSE2 ones.
TEST(CodegenEquivalence, ScalarBuildWithoutSimdReplaysToo) {
  ExpectEquivalent(Config(ControllerKind::kRnmpcMz), rnmpc::NmpcOptions(), {"2", "3t"},
                   "cc -DSRMPC_NO_SIMD");
}

// Robustness episodes (perturbed plants, biases, noise, both envelopes; campaign seed 2026):
// they drive the controllers into elastic QPs and line-search backtracks, the paths the
// scenarios do not reach, and the replay must still command the library's moves.
TEST(CodegenEquivalence, RnmpcMzReplaysRobustnessEpisodes) {
  if (!Have("cc")) GTEST_SKIP() << "no C compiler (cc) on PATH";
  test::TempDir dir;
  codegen::CodegenOptions options;
  options.controller = Config(ControllerKind::kRnmpcMz);
  const fs::path bin = BuildReplay(options, dir.path(), "cc");
  const esp::Model nominal;
  const rnmpc::CampaignConfig campaign;
  int elastic = 0, backtracks = 0, non_converged = 0;
  for (int i = 0; i < 12; ++i) {
    const rnmpc::EpisodeDraw draw = rnmpc::DrawEpisode(campaign, nominal, 2026, i);
    rnmpc::PlantSetup setup;
    setup.envelope_model = &nominal;
    setup.disturbances = draw.plant_disturbances;
    const LibraryRun run = RunLibrary(draw.spec, esp::Model(draw.plant_params), options.controller,
                                      rnmpc::NmpcOptions(), setup);
    const ReplayResult r = Replay(
        bin, std::isfinite(draw.spec.envelope.H_max_m) ? "tight" : "standard", run, dir.path());
    ExpectMatches(r, run, "RNMPC_MZ episode " + std::to_string(i));
    elastic += r.elastic_qps;
    backtracks += r.backtracks;
    non_converged += r.nonzero_codes;
  }
  std::printf("[codegen] episodes: %d elastic QPs, %d backtracks, %d non-converged steps\n",
              elastic, backtracks, non_converged);
}

// A pair whose H model cannot be evaluated once Zc exceeds 0.30 (an exact 0 times the square
// root of 0.30 - Zc, in scaled units, added to an incremental model with the plant's gains at
// SP1): scenario 2 asks for Zc 0.36, so the controller meets failed evaluations, rejected
// trial steps and the safe fallback. The generated controller must take the same paths.
TEST(CodegenEquivalence, FailedEvaluationsAndFallbacksReplay) {
  if (!Have("cc")) GTEST_SKIP() << "no C compiler (cc) on PATH";
  namespace nt = srmpc::narx::test;
  test::TempDir dir;
  const nt::ScaleMap scales = {
      {"H", {69.1, 32.2}}, {"qc", {2.2, 0.7}}, {"f", {45.6, 9.2}}, {"zc", {0.35, 0.144}}};
  const esp::Model model;
  const esp::Inputs u1 = esp::SolveInverse(model, 38.0, 1.2).u;
  nlohmann::json pairs = nlohmann::json::object();
  for (int o = 0; o < 2; ++o) {
    const std::string y = o == 0 ? "H" : "qc";
    double g[2];
    for (int j = 0; j < 2; ++j) {  // the plant's steady-state gains (central differences)
      const double h = j == 0 ? 0.05 : 0.001;
      esp::Inputs up = u1, um = u1;
      (j == 0 ? up.f_Hz : up.zc) += h;
      (j == 0 ? um.f_Hz : um.zc) -= h;
      const auto sp = esp::SolveSteadyState(model, up), sm = esp::SolveSteadyState(model, um);
      g[j] = ((o == 0 ? sp.y.H_m : sp.y.qc_m3h) - (o == 0 ? sm.y.H_m : sm.y.qc_m3h)) / (2 * h);
    }
    const double sy = scales.at(y).second, sf = 9.2, sz = 0.144;
    sr::Expression e =
        nt::Add(nt::Add(nt::V(0), nt::Mul(nt::C(g[0] * sf / sy), nt::Sub(nt::V(1), nt::V(2)))),
                nt::Mul(nt::C(g[1] * sz / sy), nt::Sub(nt::V(3), nt::V(4))));
    if (o == 0) {
      const double zc_limit = (0.30 - 0.35) / 0.144;
      e = nt::Add(
          e, nt::Mul(nt::C(0.0), sr::MakeUnary(sr::Op::kSqrt, nt::Sub(nt::C(zc_limit), nt::V(3)))));
    }
    const std::vector<std::string> features = {y + "_t1", "f_t0", "f_t1", "zc_t0", "zc_t1"};
    sr::WriteFront(
        dir / ("a_" + y + ".json"),
        nt::MakeFront(features, y + "_t0", nt::DatasetJson(y, {y}, {"f", "zc"}, scales), {e}));
  }
  pairs["a"] = {{"H", {{"front", "a_H.json"}}}, {"qc", {{"front", "a_qc.json"}}}};
  const nlohmann::json manifest = {{"schema", "srmpc.models_manifest"},
                                   {"schema_version", 1},
                                   {"inputs", {"f", "zc"}},
                                   {"outputs", {"H", "qc"}},
                                   {"pairs", pairs},
                                   {"controllers", {{"NMPC_SRM", {{"nominal", "a"}}}}}};
  WriteFileAtomically(dir / "manifest.json", manifest.dump(2));
  codegen::CodegenOptions options;
  options.controller = Config(ControllerKind::kNmpcSrm);
  const fs::path bin = BuildReplay(options, dir.path(), "cc", dir / "manifest.json");
  // Scenario 2 from SP1, and from Zc 0.32 where not even the zero move can be predicted.
  int fallbacks = 0, failed = 0, backtracks = 0;
  for (const bool start_above : {false, true}) {
    rnmpc::ScenarioSpec spec = rnmpc::ScenarioSpec::Builtin("2");
    if (start_above) {
      spec.initial_inputs = esp::Inputs{40.0, 0.32};
      spec.samples = 130;
    }
    const LibraryRun run = RunLibrary(spec, model, options.controller, rnmpc::NmpcOptions(), {},
                                      dir / "manifest.json");
    const ReplayResult r = Replay(bin, "tight", run, dir.path());
    ExpectMatches(r, run,
                  std::string("NMPC_SRM with a model undefined above Zc 0.30, scenario 2") +
                      (start_above ? " from Zc 0.32" : ""));
    for (std::size_t k = 0; k < run.codes.size(); ++k) {
      fallbacks += run.fallbacks[k];
      failed += run.codes[k] == 6 ? 1 : 0;
    }
    backtracks += r.backtracks;
  }
  std::printf("[codegen] library: %d fallbacks, %d prediction_failed steps; %d backtracks\n",
              fallbacks, failed, backtracks);
  EXPECT_GT(fallbacks, 0) << "the runs no longer reach the safe fallback";
  EXPECT_GT(backtracks, 0) << "the runs no longer reach the line search's backtracking";
}

// The generated objects reference only libm (and the compiler's memset/memcpy): no allocation,
// no stdio, no C++ runtime, no threads.
TEST(CodegenPackage, ObjectsReferenceOnlyLibm) {
  if (!Have("cc") || !Have("nm")) GTEST_SKIP() << "no cc or nm on PATH";
  test::TempDir dir;
  codegen::CodegenOptions options;
  options.controller = Config(ControllerKind::kRnmpcMz);
  codegen::WritePackage(
      codegen::GenerateController(esp::Model(), narx::ReadManifest(kManifest), options),
      dir.path());
  const std::set<std::string> libm = {
      "sin", "cos",   "tan",      "sinh",  "cosh",   "tanh", "exp",    "log",    "sqrt",   "fabs",
      "pow", "floor", "copysign", "ldexp", "lround", "log2", "memset", "memcpy", "memmove"};
  std::set<std::string> defined, undefined;
  for (const char* c : {"srmpc_models.c", "srmpc_qp.c", "srmpc_runtime.c"}) {
    const fs::path obj = dir / (std::string(c) + ".o");
    const std::string cmd = std::string("cc ") + kStrictFlags + " -c -I'" + dir.path().string() +
                            "' -o '" + obj.string() + "' '" + (dir / c).string() + "'";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    for (const char* mode : {"--defined-only", "-u"}) {
      const std::string list = (dir / "nm.txt").string();
      ASSERT_EQ(
          std::system(
              ("nm " + std::string(mode) + " '" + obj.string() + "' > '" + list + "'").c_str()),
          0);
      std::istringstream in(test::ReadFile(list));
      std::string line;
      while (std::getline(in, line)) {
        std::istringstream words(line);
        std::vector<std::string> w{std::istream_iterator<std::string>(words), {}};
        if (w.empty()) continue;
        (std::string(mode) == "-u" ? undefined : defined).insert(w.back());
      }
    }
  }
  int external = 0;
  for (const std::string& symbol : undefined) {
    if (defined.count(symbol)) continue;  // defined by another object of the package
    EXPECT_TRUE(libm.count(symbol)) << "the package references " << symbol;
    ++external;
  }
  EXPECT_TRUE(defined.count("srmpc_ctrl_step"));
  std::printf("[codegen] package objects: %d external symbols, all libm or mem*\n", external);
}

// RNMPC_MZ's schedule in C (tabulated zone splits) against esp::SolveInverse's zone on a grid
// of reachable set-points inside the standard envelope, and on the scenarios' set-points.
TEST(CodegenPackage, SetpointZoneMatchesTheSteadyStateInverse) {
  if (!Have("cc")) GTEST_SKIP() << "no C compiler (cc) on PATH";
  test::TempDir dir;
  codegen::CodegenOptions options;
  options.controller = Config(ControllerKind::kRnmpcMz);
  codegen::WritePackage(
      codegen::GenerateController(esp::Model(), narx::ReadManifest(kManifest), options),
      dir / "pkg");
  std::ofstream(dir / "zone.c") << R"(#include <stdio.h>
#include "srmpc_internal.h"
int main(void) {
  double H, q;
  while (scanf("%lf %lf", &H, &q) == 2) printf("%d\n", srmpc_setpoint_zone(H, q));
  return 0;
}
)";
  const std::string cmd = std::string("cc ") + kStrictFlags + " -I'" + (dir / "pkg").string() +
                          "' -o '" + (dir / "zone").string() + "' '" + (dir / "zone.c").string() +
                          "' '" + (dir / "pkg" / "srmpc_models.c").string() + "' -lm";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const esp::Model model;
  std::vector<std::pair<double, double>> points = {{38.0, 1.2},  {67.19, 2.27}, {49.4, 2.3},
                                                   {108.0, 3.5}, {48.3, 2.3},   {97.6, 3.3},
                                                   {121.7, 1.4}, {108.0, 2.0}};
  for (double H = 20; H <= 160; H += 2.5) {
    for (double q = 0.6; q <= 4.4; q += 0.05) points.push_back({H, q});
  }
  std::ostringstream in;
  in.precision(17);
  std::vector<int> want;
  for (const auto& [H, q] : points) {
    const esp::InverseSolution inv = esp::SolveInverse(model, H, q);
    if (!inv.IsSolutionUsable() || !inv.reachable) continue;
    in << H << " " << q << "\n";
    want.push_back(inv.zone);
  }
  std::ofstream(dir / "in.txt") << in.str();
  ASSERT_EQ(std::system(("'" + (dir / "zone").string() + "' < '" + (dir / "in.txt").string() +
                         "' > '" + (dir / "out.txt").string() + "'")
                            .c_str()),
            0);
  std::istringstream out(test::ReadFile(dir / "out.txt"));
  int got = 0, n = 0, wrong = 0;
  while (out >> got) {
    ASSERT_LT(n, static_cast<int>(want.size()));
    if (got != want[n]) ++wrong;
    EXPECT_EQ(got, want[n]) << "set-point " << n;
    ++n;
  }
  EXPECT_EQ(n, static_cast<int>(want.size()));
  std::printf("[codegen] set-point zones: %d reachable set-points, %d differ\n", n, wrong);
  EXPECT_GT(n, 100);
}

TEST(CodegenPackage, HoldsTheDocumentedFiles) {
  codegen::CodegenOptions options;
  options.controller = Config(ControllerKind::kRnmpcSz);
  const auto p = codegen::GenerateController(esp::Model(), narx::ReadManifest(kManifest), options);
  std::set<std::string> names;
  for (const auto& f : p.files) names.insert(f.name);
  for (const char* f : {"srmpc_controller.h", "srmpc_config.h", "srmpc_models.c", "srmpc_qp.c",
                        "srmpc_runtime.c", "CMakeLists.txt", "README.md"}) {
    EXPECT_TRUE(names.count(f)) << f;
  }
  ASSERT_EQ(p.model_names.size(), 3u);  // nominal + two alternates
  EXPECT_EQ(p.model_names[0], "single_nominal");
}

TEST(CodegenRefusals, NmpcMmAndUnimplementedOptionsAreNamed) {
  const narx::ModelsManifest manifest = narx::ReadManifest(kManifest);
  codegen::CodegenOptions o;
  o.controller = Config(ControllerKind::kNmpcMm);
  EXPECT_NE(test::ErrorMessage([&] {
              codegen::GenerateController(esp::Model(), manifest, o);
            }).find("NMPC_MM"),
            std::string::npos);
  o.controller = Config(ControllerKind::kRnmpcSz);
  o.nmpc.solver = rnmpc::NlpSolver::kIpopt;
  EXPECT_NE(test::ErrorMessage([&] {
              codegen::GenerateController(esp::Model(), manifest, o);
            }).find("ipopt"),
            std::string::npos);
  nlohmann::json j = {
      {"controllers", {{"RNMPC_MZ", {{"zones", {{"1", "zone1"}}}, {"offset_filter", "kalman"}}}}}};
  EXPECT_NE(test::ErrorMessage([&] {
              codegen::CheckManifestEntryKeys(j, "RNMPC_MZ", "m.json");
            }).find("controllers.RNMPC_MZ.offset_filter"),
            std::string::npos);
  // A calibrated manifest (its estimator and back-off table) is refused, not dropped; so are
  // the same options set directly.
  narx::ModelsManifest calibrated = manifest;
  calibrated.controller_options = {{"offset_filter", "kalman"}};
  o = codegen::CodegenOptions();
  o.controller = Config(ControllerKind::kRnmpcMz);
  EXPECT_NE(test::ErrorMessage([&] {
              codegen::GenerateController(esp::Model(), calibrated, o);
            }).find("controller_options"),
            std::string::npos);
  o.nmpc.tuning.offset_filter = rnmpc::OffsetFilterKind::kKalman;
  EXPECT_NE(test::ErrorMessage([&] {
              codegen::GenerateController(esp::Model(), manifest, o);
            }).find("offset_filter"),
            std::string::npos);
  o.nmpc.tuning.offset_filter = rnmpc::OffsetFilterKind::kPaper;
  o.nmpc.backoff_table.meters[0] = {1.0};
  EXPECT_NE(test::ErrorMessage([&] {
              codegen::GenerateController(esp::Model(), manifest, o);
            }).find("backoff_table"),
            std::string::npos);
}

TEST(CodegenCli, WritesThePackageAndRefusesNmpcMmWithExitOne) {
  test::TempDir dir;
  const auto ok = test::RunSrmpc({"codegen", "--models", kManifest.string(), "--controller",
                                  "NMPC_SRM", "--out", (dir / "pkg").string()});
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_TRUE(fs::exists(dir / "pkg" / "srmpc_controller.h"));
  const auto mm = test::RunSrmpc({"codegen", "--models", kManifest.string(), "--controller",
                                  "NMPC_MM", "--out", (dir / "mm").string()});
  EXPECT_EQ(mm.exit_code, 1);
  EXPECT_NE(mm.err.find("NMPC_MM"), std::string::npos) << mm.err;
  EXPECT_FALSE(fs::exists(dir / "mm" / "srmpc_controller.h"));
  const auto usage = test::RunSrmpc({"codegen", "--controller", "RNMPC_MZ"});
  EXPECT_EQ(usage.exit_code, 2);
}

}  // namespace
}  // namespace srmpc
