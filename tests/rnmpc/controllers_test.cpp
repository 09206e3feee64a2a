// The SR controllers assembled from a models manifest: which models each controller gets, the
// nominal scheduling of RNMPC_MZ, the SR predictor against the runtime it wraps, and a short
// closed loop on the ESP plant with an incremental-gain SR pair (offset-free tracking).
#include "srmpc/rnmpc/controllers.h"

#include <cmath>

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "narx/runtime_test_util.h"
#include "srmpc/common/atomic_file.h"
#include "srmpc/common/error.h"
#include "srmpc/esp_model/steady_state.h"
#include "srmpc/esp_model/zones.h"
#include "srmpc/results/bench_suite.h"
#include "srmpc/rnmpc/closed_loop.h"
#include "srmpc/rnmpc/nmpc_problem.h"
#include "srmpc/rnmpc/sr_predictor.h"
#include "srmpc/selection/select_nominal.h"

namespace srmpc::rnmpc {
namespace {

namespace nt = srmpc::narx::test;
using nlohmann::json;

// Steady-state gains dH/df, dH/dZc, dq/df, dq/dZc of the plant at u (central differences of the
// steady-state map: an independent computation, not the model under test).
Eigen::Matrix2d SteadyGain(const esp::Model& model, const esp::Inputs& u) {
  Eigen::Matrix2d G;
  const double h[2] = {0.05, 0.001};
  for (int j = 0; j < 2; ++j) {
    esp::Inputs up = u, um = u;
    (j == 0 ? up.f_Hz : up.zc) += h[j];
    (j == 0 ? um.f_Hz : um.zc) -= h[j];
    const auto sp = esp::SolveSteadyState(model, up), sm = esp::SolveSteadyState(model, um);
    G(0, j) = (sp.y.H_m - sm.y.H_m) / (2 * h[j]);
    G(1, j) = (sp.y.qc_m3h - sm.y.qc_m3h) / (2 * h[j]);
  }
  return G;
}

// Realistic scales (those of the single-zone data set).
const nt::ScaleMap kScales = {
    {"H", {69.1, 32.2}}, {"qc", {2.2, 0.7}}, {"f", {45.6, 9.2}}, {"zc", {0.35, 0.144}}};

// y(t) = y(t-1) + g_f (f(t) - f(t-1)) + g_z (Zc(t) - Zc(t-1)) written on scaled variables, as a
// one-member front for output `y` ("H" or "qc"); `gain` scales the plant gains (model error).
// With several `factors`, one member per factor (increasing complexities), gains multiplied by it.
sr::ParetoFront IncrementalFront(const std::string& y, double g_f, double g_z,
                                 const std::vector<double>& factors = {1.0}) {
  const double sy = kScales.at(y).second, sf = kScales.at("f").second, sz = kScales.at("zc").second;
  std::vector<sr::Expression> members;
  for (double k : factors) {
    members.push_back(
        nt::Add(nt::Add(nt::V(0), nt::Mul(nt::C(k * g_f * sf / sy), nt::Sub(nt::V(1), nt::V(2)))),
                nt::Mul(nt::C(k * g_z * sz / sy), nt::Sub(nt::V(3), nt::V(4)))));
  }
  const std::vector<std::string> features = {y + "_t1", "f_t0", "f_t1", "zc_t0", "zc_t1"};
  return nt::MakeFront(features, y + "_t0", nt::DatasetJson(y, {y}, {"f", "zc"}, kScales), members);
}

// A manifest folder with pairs "p_<name>" of incremental models with the plant's gains at SP1
// times `gain_error[name]`.
struct ManifestFixture {
  test::TempDir dir;
  std::filesystem::path file;
  narx::ModelsManifest manifest;

  // `factors`: the members of every front (see IncrementalFront).
  explicit ManifestFixture(const std::map<std::string, double>& gain_error,
                           const std::vector<double>& factors = {1.0}) {
    const esp::Model model;
    const auto inv = esp::SolveInverse(model, kSetpoint1.H_m, kSetpoint1.qc_m3h);
    const Eigen::Matrix2d G = SteadyGain(model, inv.u);
    json pairs = json::object();
    for (const auto& [name, k] : gain_error) {
      for (int o = 0; o < 2; ++o) {
        const std::string y = o == 0 ? "H" : "qc";
        sr::WriteFront(dir / (name + "_" + y + ".json"),
                       IncrementalFront(y, k * G(o, 0), k * G(o, 1), factors));
      }
      pairs[name] = {{"H", {{"front", name + "_H.json"}}}, {"qc", {{"front", name + "_qc.json"}}}};
    }
    json j = {{"schema", "srmpc.models_manifest"},
              {"schema_version", 1},
              {"inputs", {"f", "zc"}},
              {"outputs", {"H", "qc"}},
              {"pairs", pairs},
              {"controllers",
               {{"NMPC_SRM", {{"nominal", "a"}, {"constraints", {"a"}}}},
                {"RNMPC_SZ", {{"nominal", "a"}, {"constraints", {"a", "b", "c", "a"}}}},
                {"RNMPC_MZ", {{"zones", {{"1", "z1"}, {"2", "z2"}, {"3", "z3"}, {"4", "z4"}}}}}}}};
    file = dir / "manifest.json";
    WriteFileAtomically(file, j.dump(2));
    manifest = narx::ReadManifest(file);
  }
};

const std::map<std::string, double> kPairs = {{"a", 1.0},  {"b", 0.8},  {"c", 1.25}, {"z1", 1.0},
                                              {"z2", 1.0}, {"z3", 1.0}, {"z4", 1.0}};

TEST(RnmpcControllers, NamesRoundTripAndUnknownNamesAreRejected) {
  for (auto k : {ControllerKind::kNmpcMm, ControllerKind::kNmpcSrm, ControllerKind::kRnmpcSz,
                 ControllerKind::kRnmpcMz}) {
    EXPECT_EQ(ParseControllerKind(ToString(k)), k);
  }
  EXPECT_FALSE(NeedsModels(ControllerKind::kNmpcMm));
  EXPECT_TRUE(NeedsModels(ControllerKind::kRnmpcMz));
  try {
    ParseControllerKind("PID");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("RNMPC_MZ"), std::string::npos) << e.what();
  }
}

TEST(RnmpcControllers, EachControllerGetsItsModels) {
  ManifestFixture fx(kPairs);
  const esp::Model model;
  const ScenarioSpec spec = ScenarioSpec::Builtin("2");
  ControllerConfig cfg;
  cfg.kind = ControllerKind::kNmpcSrm;
  Controller srm = MakeController(model, spec, cfg, &fx.manifest);
  EXPECT_EQ(srm.model_names, std::vector<std::string>({"a"}));
  EXPECT_FALSE(srm.schedule_nominal);
  cfg.kind = ControllerKind::kRnmpcSz;  // the nominal once, then the others in manifest order
  Controller sz = MakeController(model, spec, cfg, &fx.manifest);
  EXPECT_EQ(sz.model_names, std::vector<std::string>({"a", "b", "c"}));
  EXPECT_EQ(sz.nmpc->nominal(), 0);
  cfg.nominal_pair = "b";  // select-nominal's override keeps the others as constraint models
  Controller sz_b = MakeController(model, spec, cfg, &fx.manifest);
  EXPECT_EQ(sz_b.model_names, std::vector<std::string>({"b", "a", "c"}));
  cfg.kind = ControllerKind::kNmpcMm;
  Controller mm = MakeController(model, spec, cfg, nullptr);
  EXPECT_EQ(mm.model_names, std::vector<std::string>({"mechanistic"}));
  cfg.kind = ControllerKind::kNmpcSrm;
  EXPECT_THROW(MakeController(model, spec, cfg, nullptr), Error);
  cfg.nominal_pair = "nope";
  EXPECT_THROW(MakeController(model, spec, cfg, &fx.manifest), Error);
}

// No controller has settings of its own: the constraint form, the envelope back-off and the
// cost scaling come from the run (ScenarioSpec) for all four, and the stage cost of the same
// sample is therefore the same number whichever controller computes it.
TEST(RnmpcControllers, BackoffConstraintFormAndCostScalingAreTheSameForAll) {
  ManifestFixture fx(kPairs);
  const esp::Model model;
  ScenarioSpec spec = ScenarioSpec::Builtin("3t");
  spec.envelope_backoff_m = 0.37;
  spec.constraint_correction = ConstraintCorrection::kNominal;
  spec.tuning.y_scale = {20.0, 0.5};
  spec.tuning.u_scale = {7.0, 0.2};
  std::vector<double> costs;
  for (auto k : {ControllerKind::kNmpcMm, ControllerKind::kNmpcSrm, ControllerKind::kRnmpcSz,
                 ControllerKind::kRnmpcMz}) {
    ControllerConfig cfg;
    cfg.kind = k;
    const Controller c = MakeController(model, spec, cfg, &fx.manifest);
    const NmpcOptions& o = c.nmpc->options();
    EXPECT_EQ(o.envelope_backoff_m, 0.37) << ToString(k);
    EXPECT_EQ(o.constraint_correction, ConstraintCorrection::kNominal) << ToString(k);
    EXPECT_EQ(o.y_scale, Eigen::Vector2d(20.0, 0.5)) << ToString(k);
    EXPECT_EQ(o.u_scale, Eigen::Vector2d(7.0, 0.2)) << ToString(k);
    costs.push_back(c.nmpc->StageCost({50.0, 2.0}, {48.3, 2.3}, {0.5, -0.01}));
  }
  // Q (250, 800) on (1.7 / 20, -0.3 / 0.5), R (1, 1) on (0.5 / 7, -0.01 / 0.2).
  const double expected = 250 * std::pow(1.7 / 20, 2) + 800 * std::pow(0.3 / 0.5, 2) +
                          std::pow(0.5 / 7, 2) + std::pow(0.01 / 0.2, 2);
  for (double c : costs) EXPECT_NEAR(c, expected, 1e-12 * expected);
}

TEST(RnmpcControllers, MultiZoneSchedulesTheZoneOfEachSetpoint) {
  ManifestFixture fx(kPairs);
  const esp::Model model;
  const ScenarioSpec spec = ScenarioSpec::Builtin("3");  // set-points in zones 4, 3, 2, 1
  std::vector<int> zone_of;
  for (const auto& sp : spec.setpoints) {
    zone_of.push_back(esp::ClassifyZone(esp::SolveInverse(model, sp.H_m, sp.qc_m3h).u));
  }
  ASSERT_EQ(zone_of, std::vector<int>({4, 3, 2, 1}));
  ControllerConfig cfg;
  cfg.kind = ControllerKind::kRnmpcMz;
  cfg.ensemble = {1};
  Controller mz = MakeController(model, spec, cfg, &fx.manifest);
  // The ensemble's pairs, then the scheduled zones not in it.
  EXPECT_EQ(mz.model_names, std::vector<std::string>({"z1", "z4", "z3", "z2"}));
  EXPECT_EQ(mz.ensemble, std::vector<int>({1}));
  // Only the ensemble's pair is a constraint model; the other zones are there for the cost.
  EXPECT_EQ(mz.constrained, std::vector<bool>({true, false, false, false}));
  const auto& problem = mz.nmpc->problem();
  EXPECT_TRUE(problem.constrained(0));
  EXPECT_FALSE(problem.constrained(3));
  Eigen::VectorXd xl, xu, cl, cu;
  problem.GetBounds(&xl, &xu, &cl, &cu);
  for (int p = 0; p < problem.num_models(); ++p) {
    for (int j = 0; j < problem.horizon(); ++j) {
      const double lower = cl[problem.envelope_row(p, j, 0)];
      if (p == 0) {
        EXPECT_EQ(lower, 0.0);
      } else {
        EXPECT_TRUE(std::isinf(lower) && lower < 0) << "model " << p << " step " << j;
      }
    }
  }
  EXPECT_THROW(mz.nmpc->SetConstrained({false, false, false, false}), Error);
  EXPECT_THROW(mz.nmpc->SetConstrained({true}), Error);
  ASSERT_TRUE(mz.schedule_nominal);
  for (size_t i = 0; i < spec.setpoints.size(); ++i) {
    const int index = mz.schedule_nominal(spec.setpoints[i]);
    ASSERT_GE(index, 0);
    EXPECT_EQ(mz.model_names[index], "z" + std::to_string(zone_of[i])) << "set-point " << i;
  }
  EXPECT_EQ(mz.model_names[mz.nmpc->nominal()], "z4");  // the first set-point's zone
  cfg.ensemble = {1, 2, 3, 4};
  Controller full = MakeController(model, spec, cfg, &fx.manifest);
  EXPECT_EQ(full.model_names.size(), 4u);
  cfg.ensemble = {1, 5};
  EXPECT_THROW(MakeController(model, spec, cfg, &fx.manifest), Error);
  cfg.ensemble = {2, 2};
  EXPECT_THROW(MakeController(model, spec, cfg, &fx.manifest), Error);
}

TEST(RnmpcControllers, SrPredictorIsTheRuntimeBehindThePredictorInterface) {
  ManifestFixture fx(kPairs);
  SrPredictor p(narx::LoadPair(fx.manifest, "a"), "a");
  narx::NarxPredictor reference = narx::LoadPair(fx.manifest, "a");
  const esp::Inputs u0{40.0, 0.3};
  const Eigen::Vector2d y0(60.0, 1.8);
  p.Reset(u0, y0);
  Eigen::VectorXd u(2), y(2);
  u << u0.f_Hz, u0.zc;
  reference.ResetSteady(u, y0);
  // Advance returns the one-step prediction made before the measurement, then realigns.
  const esp::Inputs applied{41.0, 0.31};
  Eigen::VectorXd ua(2);
  ua << applied.f_Hz, applied.zc;
  Eigen::VectorXd expected(2);
  ASSERT_TRUE(reference.PredictOneStep(ua, &expected));
  const Eigen::Vector2d measured(62.0, 1.9);
  const Eigen::Vector2d got = p.Advance(applied, measured);
  EXPECT_EQ(got[0], expected[0]);
  EXPECT_EQ(got[1], expected[1]);
  reference.Push(ua, measured);
  Eigen::MatrixXd U(4, 2);
  U << 41.5, 0.31, 42.0, 0.32, 42.0, 0.33, 42.0, 0.33;
  Prediction pr;
  ASSERT_TRUE(p.Predict(U, &pr));
  Eigen::MatrixXd Y, dYdU;
  ASSERT_TRUE(reference.Predict(U, &Y, &dYdU));
  EXPECT_EQ((pr.Y - Y).norm(), 0.0);
  EXPECT_EQ((pr.dYdU - dYdU).norm(), 0.0);
  // An incremental model of the measured output: the first prediction is measured + gain * du.
  const double dH = pr.Y(0, 0) - measured[0];
  EXPECT_NEAR(dH, dYdU(0, 0) * 0.5 + dYdU(0, 1) * 0.0, 1e-9);
}

TEST(RnmpcControllers, SrControllersTrackOffsetFreeOnThePlant) {
  // Incremental-gain models with 20-25 % gain error: the offset-free correction must still take
  // the plant to the set-point with no offset, inside the envelope.
  ManifestFixture fx(kPairs);
  const esp::Model model;
  ScenarioSpec spec = ScenarioSpec::Builtin("1");
  spec.samples = 70;
  spec.setpoints = {kSetpoint1, {5, 42.0, 1.35}};
  spec.bias_steps = {{40, -0.5, 0.0}};
  spec.disturbance_steps = {};
  for (auto kind : {ControllerKind::kNmpcSrm, ControllerKind::kRnmpcSz}) {
    ControllerConfig cfg;
    cfg.kind = kind;
    Controller c = MakeController(model, spec, cfg, &fx.manifest);
    const ClosedLoopResult run = RunClosedLoop(model, spec, c.nmpc.get());
    EXPECT_EQ(run.metrics.fallbacks, 0) << ToString(kind);
    EXPECT_EQ(run.metrics.violation_samples, 0) << ToString(kind);
    for (int k : {39, 69}) {
      const auto& r = run.records[k];
      EXPECT_LT(std::abs(r.setpoint[0] - r.y_plant[0]), 0.005 * r.setpoint[0])
          << ToString(kind) << " H at " << k;
      EXPECT_LT(std::abs(r.setpoint[1] - r.y_plant[1]), 0.005 * r.setpoint[1])
          << ToString(kind) << " q_c at " << k;
    }
  }
}

TEST(RnmpcSelectNominal, TheClosedLoopPicksTheRightGainAndWritesItIntoTheManifest) {
  // Every front holds three members: the plant's gains x1 (the simplest), x4 (next: sluggish
  // moves) and x-1 (the most complex: the wrong sign). Only the first tracks well in closed loop.
  ManifestFixture fx(
      {{"a", 1.0}, {"b", 1.0}, {"c", 1.0}, {"z1", 1.0}, {"z2", 1.0}, {"z3", 1.0}, {"z4", 1.0}},
      {1.0, 4.0, -1.0});
  const esp::Model model;
  ScenarioSpec spec = ScenarioSpec::Builtin("1");
  spec.samples = 40;
  spec.setpoints = {kSetpoint1, {3, 42.0, 1.35}};
  spec.bias_steps = {{25, -0.5, 0.0}};
  spec.disturbance_steps = {};
  selection::SelectNominalOptions o;
  o.pair = "a";
  o.min_complexity = 1;
  o.max_loss_ratio = 100;
  const selection::SelectNominalResult r = selection::SelectNominal(model, fx.manifest, spec, o);
  ASSERT_EQ(r.candidates.size(), 9u);  // 3 x 3 pairs (the current member is one of them)
  ASSERT_GE(r.best, 0);
  // the labels of the first members (what their nodes give)
  const int c_H = sr::ReadFront(fx.dir / "a_H.json").members[0].complexity;
  const int c_qc = sr::ReadFront(fx.dir / "a_qc.json").members[0].complexity;
  EXPECT_EQ(r.candidates[r.best].H_complexity, c_H);
  EXPECT_EQ(r.candidates[r.best].qc_complexity, c_qc);
  for (const auto& c : r.candidates) {
    EXPECT_TRUE(c.error.empty()) << c.error;
    if (&c != &r.candidates[r.best] && c.admissible) {
      EXPECT_GT(c.tracking, r.candidates[r.best].tracking);
    }
  }
  // per_output limits the candidates to the lowest losses (the last member here), plus the
  // pair's current member (rule "best" here), which always competes.
  o.per_output = 1;
  const selection::SelectNominalResult one = selection::SelectNominal(model, fx.manifest, spec, o);
  const int current = sr::SelectMember(sr::ReadFront(fx.dir / "a_H.json"), "best");
  const size_t expected = current == 2 ? 1u : 4u;  // index 2: the lowest loss
  EXPECT_EQ(one.candidates.size(), expected);
  // The winner goes into the manifest by complexity, and the pair then loads those members.
  const narx::ModelsManifest m = selection::WithNominal(fx.manifest, "a", r.candidates[r.best]);
  narx::WriteManifest(fx.dir / "chosen.json", m);
  const narx::ModelsManifest back = narx::ReadManifest(fx.dir / "chosen.json");
  EXPECT_EQ(back.pairs.at("a").models.at("H").select.kind, sr::MemberSelection::Kind::kComplexity);
  EXPECT_EQ(back.pairs.at("a").models.at("H").select.value, c_H);
  EXPECT_EQ(narx::LoadPair(back, "a").models()[0].complexity(), c_H);
  // Bad options and pairs are errors.
  o.per_output = 0;
  EXPECT_THROW(selection::SelectNominal(model, fx.manifest, spec, o), Error);
  o.per_output = 4;
  o.pair = "missing";
  EXPECT_THROW(selection::SelectNominal(model, fx.manifest, spec, o), Error);
}

TEST(RnmpcBenchSuite, TablesAndRunFoldersAgreeWithTheRuns) {
  ManifestFixture fx(kPairs, {1.0, 0.9, 1.1});
  const esp::Model model;
  results::BenchSuiteOptions o;
  o.scenarios = {"2"};
  o.controllers = {ControllerKind::kNmpcSrm, ControllerKind::kRnmpcSz};
  o.solvers = {NlpSolver::kSqp};
  o.ensemble_sizes = {1, 4, 8};
  o.comparison_scenarios = {"3t"};  // x 2 controllers x forms none, own
  o.runs_dir = fx.dir / "runs";
  int lines = 0;
  o.progress = [&](const std::string&) { ++lines; };
  const results::BenchReport r = results::RunBenchSuite(model, fx.manifest, o);
  ASSERT_EQ(r.timing.size(), 2u);
  ASSERT_EQ(r.ensemble.size(), 3u);
  ASSERT_EQ(r.comparison.size(), 4u);
  EXPECT_EQ(lines, 9);
  // The comparison: every controller in every form, each run recorded with its form.
  EXPECT_EQ(r.comparison[0].name, "cmp_s3t_NMPC_SRM_none");
  EXPECT_EQ(r.comparison[3].name, "cmp_s3t_RNMPC_SZ_own");
  for (const auto& run : r.comparison) {
    EXPECT_TRUE(run.error.empty()) << run.error;
    EXPECT_EQ(run.scenario, "3t");
    const auto s =
        nlohmann::json::parse(test::ReadFile(fx.dir / "runs" / run.name / "summary.json"));
    EXPECT_EQ(s["constraint_correction"], run.constraint_correction);
    EXPECT_EQ(s["scenario"], "3t");
    EXPECT_DOUBLE_EQ(s["total_cost"].get<double>(), run.metrics.total_cost);
  }
  EXPECT_EQ(r.comparison[1].constraint_correction, "own");
  for (const auto& run : r.timing) EXPECT_TRUE(run.error.empty()) << run.error;
  EXPECT_EQ(r.timing[0].name, "s2_NMPC_SRM_sqp");
  EXPECT_EQ(r.timing[1].num_models, 3);
  // Constraint models: 1 zone, 4 zones, then 4 zones x 2 members (the fronts' other members).
  EXPECT_EQ(r.ensemble[0].num_models, 1);
  EXPECT_EQ(r.ensemble[1].num_models, 4);
  EXPECT_TRUE(r.ensemble[2].error.empty()) << r.ensemble[2].error;
  EXPECT_EQ(r.ensemble[2].num_models, 8);
  // Each run's folder holds its summary, with the metrics the report holds.
  const auto summary =
      nlohmann::json::parse(test::ReadFile(fx.dir / "runs" / "s2_RNMPC_SZ_sqp" / "summary.json"));
  EXPECT_EQ(summary["controller"], "RNMPC_SZ");
  EXPECT_DOUBLE_EQ(summary["solve_time_ms"]["mean"].get<double>(),
                   r.timing[1].metrics.solve_time_mean_ms);
  const nlohmann::json j = results::BenchJson(r);
  EXPECT_EQ(j["schema"], "srmpc.bench");
  EXPECT_EQ(j["timing"].size(), 2u);
  EXPECT_EQ(j["fits"].size(), 2 * fx.manifest.pairs.size());
  const std::string md = results::BenchMarkdown(r);
  EXPECT_NE(md.find("| 2 | NMPC_SRM | sqp | 1 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 8 | 1,2,3,4 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 3t | RNMPC_SZ | - | own | "), std::string::npos) << md;
  ASSERT_EQ(j["comparison"].size(), 4u);
  EXPECT_EQ(j["comparison"][2]["constraint_correction"], "none");
  // The IAE column is the sum over the run's segments.
  double iae_h = 0;
  for (const auto& seg : r.comparison[2].metrics.segments) iae_h += seg.iae[0];
  EXPECT_DOUBLE_EQ(j["comparison"][2]["iae"][0].get<double>(), iae_h);
  o.ensemble_sizes = {6};
  EXPECT_THROW(results::RunBenchSuite(model, fx.manifest, o), Error);
}

// The fit table reads each front's "search" and "options" through JsonReader: an ill-typed field
// fails naming the front file and the field's path.
TEST(RnmpcBenchSuite, IllTypedFrontSearchFieldIsNamedWithItsPath) {
  ManifestFixture fx(kPairs, {1.0, 0.9, 1.1});
  const std::filesystem::path front = fx.dir / "a_H.json";
  nlohmann::json j = nlohmann::json::parse(test::ReadFile(front));
  j["search"]["evaluations"] = "many";
  WriteFileAtomically(front, j.dump());
  const narx::ModelsManifest manifest = narx::ReadManifest(fx.file);
  results::BenchSuiteOptions o;
  o.scenarios = {};
  o.controllers = {};
  o.ensemble_sizes = {};
  o.comparison_scenarios = {};
  const std::string m =
      test::ErrorMessage([&] { results::RunBenchSuite(esp::Model(), manifest, o); });
  EXPECT_EQ(m.rfind(front.string() + ": search.evaluations: must be", 0), 0u) << m;
}

}  // namespace
}  // namespace srmpc::rnmpc
