// Short closed loops of the mechanistic NMPC: offset-free tracking through input bias and
// unmeasured disturbances, the envelope respected, warm iterations, and bad options.
#include "srmpc/rnmpc/nmpc.h"

#include <gtest/gtest.h>

#include "srmpc/common/error.h"
#include "srmpc/esp_model/steady_state.h"
#include "srmpc/rnmpc/closed_loop.h"
#include "srmpc/rnmpc/mechanistic_predictor.h"

namespace srmpc::rnmpc {
namespace {

std::unique_ptr<MultiModelNmpc> MechanisticController(const esp::Model& model,
                                                      const ScenarioSpec& spec) {
  NmpcOptions o;
  o.tuning = spec.tuning;
  o.envelope = spec.envelope;
  std::vector<std::unique_ptr<Predictor>> models;
  models.push_back(std::make_unique<MechanisticPredictor>(model));
  return std::make_unique<MultiModelNmpc>(model, o, std::move(models));
}

TEST(RnmpcNmpc, MechanisticTracksThroughBiasAndDisturbances) {
  const esp::Model model;
  ScenarioSpec spec = ScenarioSpec::Builtin("1");
  spec.id = "short-1";
  spec.samples = 90;
  spec.bias_steps = {{30, -1.5, 0.0}, {45, 0.0, -0.02}};
  spec.disturbance_steps = {{60, 0.5e5, 0.0}, {75, 0.0, -0.2e5}};
  auto nmpc = MechanisticController(model, spec);
  const ClosedLoopResult run = RunClosedLoop(model, spec, nmpc.get());
  ASSERT_EQ(run.records.size(), 90u);
  // One record per sample of the plant's run of the sampled-simulation loop, none failed.
  EXPECT_TRUE(run.plant_run.ok);
  EXPECT_EQ(run.plant_run.samples, 90);
  EXPECT_EQ(run.plant_run.failed_intervals, 0);
  EXPECT_GT(run.plant_run.integrator_steps, 89);  // at least one BDF step per interval
  EXPECT_EQ(run.metrics.fallbacks, 0);
  EXPECT_EQ(run.metrics.violation_samples, 0);
  // Each disturbance is rejected before the next one: offset below 0.5 % of the set-point
  // just before each event and at the end.
  for (int k : {29, 44, 59, 74, 89}) {
    const auto& r = run.records[k];
    EXPECT_LT(std::abs(r.setpoint[0] - r.y_plant[0]), 0.005 * r.setpoint[0]) << "H at " << k;
    EXPECT_LT(std::abs(r.setpoint[1] - r.y_plant[1]), 0.005 * r.setpoint[1]) << "q_c at " << k;
  }
  // Inputs respect their bounds and rate limits.
  for (size_t k = 1; k < run.records.size(); ++k) {
    const auto& a = run.records[k - 1].commanded;
    const auto& b = run.records[k].commanded;
    EXPECT_LE(std::abs(b.f_Hz - a.f_Hz), 1.0 + 1e-9);
    EXPECT_LE(std::abs(b.zc - a.zc), 0.03 + 1e-9);
    EXPECT_GE(b.f_Hz, 30.0 - 1e-9);
    EXPECT_LE(b.zc, 0.58 + 1e-9);
  }
}

TEST(RnmpcNmpc, MechanisticRespectsTheTightEnvelope) {
  // Scenario 2's last set-point (108 m, 3.5 m3/h) sits 0.09 Hz below f_max; the controller must
  // get there without leaving the tight band. With no back-off (the default) the exact model's
  // optimum rides the upthrust limit, so the plant may touch it within the SQP's feasibility
  // tolerance (1e-6 m) and the integrator's error: nothing beyond that counts.
  const esp::Model model;
  ScenarioSpec spec = ScenarioSpec::Builtin("2");
  spec.samples = 80;
  spec.setpoints = {kSetpoint1, {5, 49.4, 2.3}, {35, 108.0, 3.5}};
  auto nmpc = MechanisticController(model, spec);
  const ClosedLoopResult run = RunClosedLoop(model, spec, nmpc.get());
  EXPECT_EQ(spec.envelope_backoff_m, 0.0);
  EXPECT_LE(run.metrics.worst_violation_m, 1e-6) << run.metrics.violation_samples << " samples";
  EXPECT_GT(run.metrics.min_margin_m, -1e-6);
  EXPECT_LT(run.metrics.min_margin_m, 0.05);  // it does use the band up to its edge
  EXPECT_EQ(run.metrics.fallbacks, 0);
  const auto& last = run.metrics.segments.back();
  EXPECT_LT(std::abs(last.final_offset[0]), 0.005 * 108.0);
  EXPECT_LT(std::abs(last.final_offset[1]), 0.005 * 3.5);
}

TEST(RnmpcNmpc, CommandsStayInTheInputBoxForUnreachableTargetsAndStarts) {
  // 500 m at 10 m3/h needs far more than 60 Hz and a choke beyond 1; a start at 70 Hz, Zc 0.7
  // lies outside the box (and the rate limits cannot reach it in one move). Whatever the
  // solver makes of it, every command lies in [30, 60] Hz x [0.10, 0.58].
  const esp::Model model;
  const ScenarioSpec spec = ScenarioSpec::Builtin("1");
  auto nmpc = MechanisticController(model, spec);
  const esp::Inputs start{70.0, 0.7};
  const esp::SteadyState ss = esp::SolveSteadyState(model, start);
  ASSERT_TRUE(ss.IsSolutionUsable()) << ss.message;
  nmpc->Reset(start, Eigen::Vector2d(ss.y.H_m, ss.y.qc_m3h));
  esp::Inputs applied = start;
  for (int k = 0; k < 6; ++k) {
    SqpSummary summary;
    const esp::Inputs u = nmpc->Step(applied, Eigen::Vector2d(ss.y.H_m, ss.y.qc_m3h),
                                     Eigen::Vector2d(500.0, 10.0), &summary);
    EXPECT_GE(u.f_Hz, spec.tuning.u_min[0]) << "k = " << k << ": " << summary.message;
    EXPECT_LE(u.f_Hz, spec.tuning.u_max[0]) << "k = " << k;
    EXPECT_GE(u.zc, spec.tuning.u_min[1]) << "k = " << k;
    EXPECT_LE(u.zc, spec.tuning.u_max[1]) << "k = " << k;
    applied = u;
  }
}

TEST(RnmpcNmpc, InvalidOptionsAreRejected) {
  const esp::Model model;
  NmpcOptions o;
  std::string error;
  EXPECT_TRUE(o.IsValid(&error)) << error;
  o.y_scale[1] = 0;
  EXPECT_FALSE(o.IsValid(&error));
  o = NmpcOptions();
  o.sqp.backtrack = 1.5;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("backtrack"), std::string::npos);
  EXPECT_THROW(MultiModelNmpc(model, NmpcOptions(), {}), srmpc::Error);
}

}  // namespace
}  // namespace srmpc::rnmpc
