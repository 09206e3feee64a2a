// Run metrics on synthetic runs whose metrics are known in closed form.
#include "srmpc/rnmpc/metrics.h"

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "srmpc/common/error.h"

namespace srmpc::rnmpc {
namespace {

// A run on a two-segment schedule where each output approaches its set-point geometrically:
// y_k = r - (r - y_start) a^(k - start).
std::vector<SampleRecord> GeometricRun(const ScenarioSpec& spec, double a) {
  std::vector<SampleRecord> rec;
  double y[2] = {spec.setpoints[0].H_m, spec.setpoints[0].qc_m3h};
  double start[2] = {y[0], y[1]};
  int seg_start = 0;
  for (int k = 0; k < spec.samples; ++k) {
    const auto& sp = spec.SetpointAt(k);
    if (sp.k == k && k > 0) {
      start[0] = y[0];
      start[1] = y[1];
      seg_start = k;
    }
    const double r[2] = {sp.H_m, sp.qc_m3h};
    SampleRecord s;
    s.k = k;
    for (int i = 0; i < 2; ++i) {
      y[i] = r[i] - (r[i] - start[i]) * std::pow(a, k - seg_start);
      s.y_plant[i] = y[i];
      s.setpoint[i] = r[i];
    }
    s.solve_time_ms = k + 1;  // 1, 2, ..., n
    s.sqp_iterations = 2;
    s.qp_iterations = 3 + k % 2;
    s.margin_m = k == 5 ? -0.7 : (k == 6 ? -0.2 : 1.0 + k);
    s.stage_cost = 0.5;
    rec.push_back(s);
  }
  return rec;
}

TEST(RnmpcMetrics, GeometricApproachHasClosedFormMetrics) {
  ScenarioSpec spec;
  spec.id = "test";
  spec.samples = 100;
  spec.setpoints = {{0, 40.0, 1.5}, {30, 60.0, 2.5}};
  const double a = 0.8;
  const RunMetrics m = ComputeMetrics(spec, GeometricRun(spec, a));
  ASSERT_EQ(m.segments.size(), 2u);
  const auto& s0 = m.segments[0];
  EXPECT_EQ(s0.start_k, 0);
  EXPECT_EQ(s0.end_k, 29);
  EXPECT_EQ(s0.iae[0], 0.0);
  EXPECT_EQ(s0.settling_samples[0], 0);
  const auto& s1 = m.segments[1];
  EXPECT_EQ(s1.start_k, 30);
  EXPECT_EQ(s1.end_k, 99);
  for (int i = 0; i < 2; ++i) {
    const double step = i == 0 ? 20.0 : 1.0, r = i == 0 ? 60.0 : 2.5;
    // IAE = step * sum a^j for j = 0..69
    EXPECT_NEAR(s1.iae[i], step * (1 - std::pow(a, 70)) / (1 - a), 1e-9);
    // |e_j| = step a^j <= 0.02 r  <=>  j >= log(0.02 r / step) / log(a)
    const int expected = static_cast<int>(std::ceil(std::log(0.02 * r / step) / std::log(a)));
    EXPECT_EQ(s1.settling_samples[i], expected) << i;
    EXPECT_NEAR(s1.final_offset[i], step * std::pow(a, 69), 1e-12);
  }
  EXPECT_DOUBLE_EQ(m.solve_time_mean_ms, 50.5);
  EXPECT_DOUBLE_EQ(m.solve_time_median_ms, 50.0);
  EXPECT_DOUBLE_EQ(m.solve_time_p99_ms, 99.0);
  EXPECT_DOUBLE_EQ(m.solve_time_max_ms, 100.0);
  EXPECT_DOUBLE_EQ(m.qp_iterations_mean, 3.5);
  EXPECT_EQ(m.violation_samples, 2);
  EXPECT_DOUBLE_EQ(m.worst_violation_m, 0.7);
  EXPECT_DOUBLE_EQ(m.min_margin_m, -0.7);
  EXPECT_DOUBLE_EQ(m.total_cost, 50.0);
}

TEST(RnmpcMetrics, NeverSettledIsMinusOne) {
  ScenarioSpec spec;
  spec.samples = 20;
  spec.setpoints = {{0, 40.0, 1.5}, {10, 60.0, 2.5}};
  const RunMetrics m = ComputeMetrics(spec, GeometricRun(spec, 0.99));
  EXPECT_EQ(m.segments[1].settling_samples[0], -1);
}

TEST(RnmpcMetrics, EverySetpointBiasOrDisturbanceEventStartsASegment) {
  ScenarioSpec spec;
  spec.samples = 100;
  spec.setpoints = {{0, 40.0, 1.5}, {30, 60.0, 2.5}};
  spec.bias_steps = {{50, -1.5, 0.0},
                     {30, 0.0, -0.02}};  // the second one coincides with a set-point
  spec.disturbance_steps = {{70, 0.5e5, 0.0},
                            {120, 0.0, -0.2e5}};  // the second one is after the run
  const auto run = GeometricRun(spec, 0.8);
  const RunMetrics m = ComputeMetrics(spec, run);
  ASSERT_EQ(m.segments.size(), 4u);
  const int start[] = {0, 30, 50, 70}, end[] = {29, 49, 69, 99};
  const char* event[] = {"setpoint", "setpoint", "bias", "disturbance"};
  double iae_total[2] = {0, 0};
  for (int s = 0; s < 4; ++s) {
    EXPECT_EQ(m.segments[s].start_k, start[s]);
    EXPECT_EQ(m.segments[s].end_k, end[s]);
    EXPECT_EQ(m.segments[s].event, event[s]);
    // The set-point in force, not the one of the last set-point change only.
    EXPECT_EQ(m.segments[s].setpoint[0], s == 0 ? 40.0 : 60.0);
    for (int i = 0; i < 2; ++i) iae_total[i] += m.segments[s].iae[i];
  }
  // The segments partition the run: their IAEs add up to the run's.
  for (int i = 0; i < 2; ++i) {
    double direct = 0;
    for (const auto& r : run) direct += std::abs(r.setpoint[i] - r.y_plant[i]);
    EXPECT_NEAR(iae_total[i], direct, 1e-9);
  }
  // The final offset of a segment is the error at its last sample.
  EXPECT_DOUBLE_EQ(m.segments[2].final_offset[0], run[69].setpoint[0] - run[69].y_plant[0]);
}

// The one reader gives back what the one writer wrote, field by field; a foreign schema, a newer
// version and a mistyped field are errors naming the file and the field.
TEST(RnmpcMetrics, SummaryReadsBackWhatItWrote) {
  ScenarioSpec spec = ScenarioSpec::Builtin("3t");
  spec.constraint_correction = ConstraintCorrection::kNominal;
  spec.envelope_backoff_m = 0.125;
  RunMetrics m = ComputeMetrics(spec, GeometricRun(spec, 0.4));
  m.fallbacks = 3;
  m.solve_time_p99_ms = 1.25;
  const RunSummary back =
      RunSummaryFromJson(SummaryJson(spec, "RNMPC_MZ", "ipopt", {1, 3}, m), "s.json");
  EXPECT_EQ(back.scenario, "3t");
  EXPECT_EQ(back.controller, "RNMPC_MZ");
  EXPECT_EQ(back.solver, "ipopt");
  EXPECT_EQ(back.ensemble, (std::vector<int>{1, 3}));
  EXPECT_FALSE(back.noise);
  EXPECT_EQ(back.samples, 260);
  EXPECT_EQ(back.constraint_correction, "nominal");
  EXPECT_EQ(back.envelope_backoff_m, 0.125);
  EXPECT_EQ(back.metrics.fallbacks, 3);
  EXPECT_EQ(back.metrics.solve_time_p99_ms, 1.25);
  EXPECT_EQ(back.metrics.total_cost, m.total_cost);
  EXPECT_EQ(back.metrics.min_margin_m, m.min_margin_m);
  ASSERT_EQ(back.metrics.segments.size(), m.segments.size());
  for (size_t i = 0; i < m.segments.size(); ++i) {
    EXPECT_EQ(back.metrics.segments[i].event, m.segments[i].event);
    EXPECT_EQ(back.metrics.segments[i].end_k, m.segments[i].end_k);
    EXPECT_EQ(back.metrics.segments[i].iae[1], m.segments[i].iae[1]);
    EXPECT_EQ(back.metrics.segments[i].settling_samples[0], m.segments[i].settling_samples[0]);
  }
  const nlohmann::json good = SummaryJson(spec, "RNMPC_MZ", "sqp", {1}, m);
  const auto error_of = [](const nlohmann::json& j) {
    try {
      RunSummaryFromJson(j, "s.json");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  nlohmann::json bad = good;
  bad["schema"] = "srmpc.bench";
  EXPECT_NE(error_of(bad).find("s.json: schema: is not"), std::string::npos);
  bad = good;
  bad["version"] = 2;
  EXPECT_NE(error_of(bad).find("s.json: version: must be an integer in 1.."), std::string::npos);
  bad = good;
  bad["segments"][1]["settling_samples"][0] = "soon";
  EXPECT_NE(error_of(bad).find("segments[1].settling_samples[0]"), std::string::npos);
  bad = good;
  bad.erase("schema");
  bad.erase("version");
  bad.erase("constraint_correction");
  EXPECT_EQ(RunSummaryFromJson(bad, "old.json").constraint_correction,
            "");  // pre-schema files load
}

TEST(RnmpcMetrics, SummaryHasTheDocumentedKeys) {
  ScenarioSpec spec = ScenarioSpec::Builtin("2");
  const RunMetrics m = ComputeMetrics(spec, GeometricRun(spec, 0.5));
  const auto j = SummaryJson(spec, "RNMPC_MZ", "sqp", {1, 2, 3, 4}, m);
  for (const char* key :
       {"scenario", "controller", "solver", "ensemble", "noise", "samples", "solve_time_ms",
        "sqp_iterations_mean", "qp_iterations_mean", "fallbacks", "violation_samples",
        "worst_violation_m", "min_margin_m", "segments", "total_cost", "constraint_correction",
        "envelope_backoff_m", "schema", "version"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j.size(), 19u);
  EXPECT_EQ(j["schema"], "srmpc.run_summary");
  EXPECT_EQ(j["version"], 1);
  EXPECT_EQ(j["constraint_correction"], "none");
  EXPECT_EQ(j["envelope_backoff_m"], 0.0);
  spec.constraint_correction = ConstraintCorrection::kOwn;
  spec.envelope_backoff_m = 0.3;
  const auto j_own = SummaryJson(spec, "RNMPC_MZ", "sqp", {1, 2, 3, 4}, m);
  EXPECT_EQ(j_own["constraint_correction"], "own");
  EXPECT_EQ(j_own["envelope_backoff_m"], 0.3);
  for (const char* key : {"mean", "median", "p99", "max"}) {
    EXPECT_TRUE(j["solve_time_ms"].contains(key));
  }
  EXPECT_EQ(j["segments"].size(), 3u);
  EXPECT_EQ(j["segments"][1]["start_k"], 10);
  EXPECT_EQ(j["segments"][1]["end_k"], 119);
  EXPECT_EQ(j["segments"][1]["setpoint"][0], 49.4);
  EXPECT_EQ(j["scenario"], "2");
  EXPECT_EQ(j["noise"], false);
}

TEST(RnmpcMetrics, PercentileNearestRank) {
  EXPECT_EQ(Percentile({}, 50), 0.0);
  EXPECT_EQ(Percentile({3, 1, 2}, 50), 2.0);
  EXPECT_EQ(Percentile({5}, 99), 5.0);
  std::vector<double> v(1000);
  for (int i = 0; i < 1000; ++i) v[i] = 1000 - i;
  EXPECT_EQ(Percentile(v, 99), 990.0);
}

}  // namespace
}  // namespace srmpc::rnmpc
