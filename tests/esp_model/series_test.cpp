// The sampled-series convention of docs/plant.md section 5: row k holds the output at t_k produced
// by the input of row k-1.
#include "srmpc/esp_model/series.h"

#include <gtest/gtest.h>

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
    ASSERT_TRUE(sim.Advance(&x, in[k - 1].u, in[k - 1].d, 30.0));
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

}  // namespace
}  // namespace srmpc::esp
