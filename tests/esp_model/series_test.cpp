// The sampled-series convention of docs/plant.md section 5: row k holds the output at t_k produced
// by the input of row k-1.
#include "srmpc/esp_model/series.h"

#include <vector>

#include <gtest/gtest.h>

#include "srmpc/esp_model/sampled.h"
#include "srmpc/esp_model/steady_state.h"

namespace srmpc::esp {
namespace {

TEST(EspSeries, RowsFollowTheReportingConvention) {
  const Model model;
  std::vector<SeriesInput> in;
  for (int k = 0; k < 8; ++k) {
    in.push_back({30.0 * k,
                  {40.0 + (k >= 2) * 3.0 + (k >= 5) * 2.0, 0.3 - (k >= 4) * 0.05},
                  {kNominalPm + (k >= 6) * 1e4, kNominalPr}});
  }
  const SeriesResult r = SimulateSeries(model, SimulatorOptions(), in);
  ASSERT_TRUE(r.ok) << r.message;
  ASSERT_EQ(r.rows.size(), in.size());
  // Row 0 is the steady state of the first inputs.
  const SteadyState ss = SolveSteadyState(model, in[0].u, in[0].d);
  EXPECT_NEAR(r.rows[0].y.H_m, ss.y.H_m, 1e-12 * ss.y.H_m);
  // Independent stepping with the simulator reproduces every row, with H evaluated at the
  // frequency of the previous interval.
  Simulator sim(model);
  State x = ss.x;
  for (size_t k = 1; k < in.size(); ++k) {
    ASSERT_TRUE(sim.Advance(in[k - 1].u, in[k - 1].d, 30.0, &x));
    EXPECT_DOUBLE_EQ(r.rows[k].y.q_m_m3s, x[2]);
    EXPECT_DOUBLE_EQ(r.rows[k].y.H_m, model.Head(in[k - 1].u.f_Hz, x[2]));
    EXPECT_EQ(r.rows[k].u.f_Hz, in[k].u.f_Hz);
  }
  // The frequency step at k = 2 shows in the output at k = 3, not at k = 2.
  EXPECT_DOUBLE_EQ(r.rows[2].y.H_m, r.rows[1].y.H_m);
  EXPECT_GT(r.rows[3].y.H_m, r.rows[2].y.H_m + 1.0);
}

TEST(EspSeries, StartsFromAGivenState) {
  const Model model;
  const State x0(14.0, 2.6e5, 3.0e-4);
  const SeriesResult r =
      SimulateSeries(model, SimulatorOptions(), {{0, {30, 0.22}, {}}, {30, {30, 0.22}, {}}}, x0);
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.rows[0].y.h_m, 14.0);
  EXPECT_NE(r.rows[1].y.h_m, 14.0);
}

TEST(EspSeries, BadRowsAreNamed) {
  const Model model;
  SeriesResult r =
      SimulateSeries(model, SimulatorOptions(), {{0, {30, 0.2}, {}}, {30, {30, 1.7}, {}}});
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("row 1"), std::string::npos) << r.message;
  r = SimulateSeries(model, SimulatorOptions(), {{0, {30, 0.2}, {}}, {0, {30, 0.2}, {}}});
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("increasing"), std::string::npos);
  EXPECT_FALSE(SimulateSeries(model, SimulatorOptions(), {}).ok);
}

// The shared loop: the callback sees samples 0..n-1 in order, sample 0 gets the given start
// outputs, and sample k the outputs of an independent Advance over the interval it returned for
// sample k-1 (evaluated with that interval's input).
TEST(EspSampled, CallsBackInOrderWithTheIntervalsItWasGiven) {
  const Model model;
  const Inputs u0{40.0, 0.3};
  const SteadyState ss = SolveSteadyState(model, u0);
  ASSERT_TRUE(ss.IsSolutionUsable());
  Simulator sim(model);
  State x = ss.x;
  std::vector<int> seen;
  std::vector<Outputs> ys;
  const auto input_of = [](int k) { return Inputs{40.0 + 2.0 * (k % 3), 0.3 - 0.02 * (k % 2)}; };
  const SampledRunSummary r = SimulateSampled(&sim, &x, ss.y, 6, [&](int k, const Outputs& y) {
    seen.push_back(k);
    ys.push_back(y);
    return SampleInterval{input_of(k), Disturbances(), 10.0 + k};
  });
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(seen, (std::vector<int>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(ys[0].H_m, ss.y.H_m);
  EXPECT_GT(r.integrator_steps, 0);
  EXPECT_GT(r.rhs_evaluations, 0);
  Simulator check(model);
  State xc = ss.x;
  for (int k = 1; k < 6; ++k) {
    ASSERT_TRUE(check.Advance(input_of(k - 1), Disturbances(), 10.0 + (k - 1), &xc));
    EXPECT_EQ(ys[k].q_m_m3s, xc[2]) << k;
    EXPECT_EQ(ys[k].H_m, model.Head(input_of(k - 1).f_Hz, xc[2])) << k;
  }
  EXPECT_TRUE(x == xc);
}

TEST(EspSampled, StopsAtTheFirstFailedIntervalAndNamesIt) {
  const Model model;
  const SteadyState ss = SolveSteadyState(model, Inputs{40.0, 0.3});
  ASSERT_TRUE(ss.IsSolutionUsable());
  SimulatorOptions o;
  o.max_steps = 1;  // too few internal steps for a long interval after a large input move
  Simulator sim(model, o);
  State x = ss.x;
  int calls = 0;
  const SampledRunSummary r = SimulateSampled(&sim, &x, ss.y, 4, [&](int, const Outputs&) {
    ++calls;
    return SampleInterval{Inputs{55.0, 0.6}, Disturbances(), 3000.0};
  });
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.failed_sample, 1);
  EXPECT_FALSE(r.failed_step.IsSolutionUsable());
  EXPECT_EQ(calls, 1);
  EXPECT_TRUE(x == ss.x);  // the state at the start of the failed interval
}

// A failure in the middle of a run (the interval returned at sample 2 cannot be integrated: a
// zero duration, which Advance refuses) is reported as sample 3 in both modes; by default the
// run stops before calling back for sample 3, with continue_after_failure it calls back for every
// sample, sample 3 getting the kept state evaluated with the failed interval's input, and the
// intervals after it are integrated from that state.
TEST(EspSampled, AMidRunFailureStopsOrIsSteppedOverAsAsked) {
  const Model model;
  const Inputs u0{40.0, 0.3}, u1{44.0, 0.35};
  const SteadyState ss = SolveSteadyState(model, u0);
  ASSERT_TRUE(ss.IsSolutionUsable());
  const auto interval = [&](int k) {
    return SampleInterval{k == 2 ? u1 : u0, Disturbances(), k == 2 ? 0.0 : 20.0};
  };
  for (bool go_on : {false, true}) {
    Simulator sim(model);
    State x = ss.x;
    std::vector<int> seen;
    std::vector<Outputs> ys;
    SampledRunOptions o;
    o.continue_after_failure = go_on;
    const SampledRunSummary r = SimulateSampled(
        &sim, &x, ss.y, 6,
        [&](int k, const Outputs& y) {
          seen.push_back(k);
          ys.push_back(y);
          return interval(k);
        },
        o);
    EXPECT_FALSE(r.ok);
    EXPECT_EQ(r.failed_sample, 3);
    EXPECT_EQ(r.failed_intervals, 1);
    EXPECT_EQ(r.failed_step.status, StepStatus::kInvalidInput);
    EXPECT_EQ(r.samples, go_on ? 6 : 3);
    EXPECT_EQ(seen, go_on ? (std::vector<int>{0, 1, 2, 3, 4, 5}) : (std::vector<int>{0, 1, 2}));
    // the independent check: samples 1, 2 and (continuing) 4, 5 are Advances of 20 s at u0
    Simulator check(model);
    State xc = ss.x;
    for (int k = 1; k < static_cast<int>(seen.size()); ++k) {
      if (k != 3) {
        ASSERT_TRUE(check.Advance(u0, Disturbances(), 20.0, &xc));
      }
      EXPECT_EQ(ys[k].q_m_m3s, xc[2]) << k;
      EXPECT_EQ(ys[k].H_m, model.Head(k == 3 ? u1.f_Hz : u0.f_Hz, xc[2])) << k;
    }
    EXPECT_TRUE(x == xc);
  }
}

}  // namespace
}  // namespace srmpc::esp
