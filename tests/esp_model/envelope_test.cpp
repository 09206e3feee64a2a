// The envelope's constants and corners (docs/plant.md section 7, docs/scenarios.md) and the
// equivalence of the admissible region with 30 <= f <= 60, 0.5 <= q0 <= 4 at steady state.
#include "srmpc/esp_model/envelope.h"

#include <cmath>

#include <gtest/gtest.h>

#include "srmpc/common/error.h"
#include "srmpc/esp_model/steady_state.h"

namespace srmpc::esp {
namespace {

TEST(EspEnvelope, StandardConstantsAndCorners) {
  const Model model;
  const Envelope env(model);
  EXPECT_NEAR(env.k_dt(), 699.1949, 1e-4);
  EXPECT_NEAR(env.k_ut(), 5.175537, 1e-6);
  EXPECT_NEAR(env.H_at_q0_min(), 174.7987, 1e-4);
  EXPECT_NEAR(env.H_at_q0_max(), 82.80859, 1e-5);
  const auto c = env.Corners();
  ASSERT_EQ(c.size(), 4u);
  const double expected[4][2] = {{0.25, 43.6997}, {0.5, 174.7987}, {4.0, 82.8086}, {2.0, 20.7021}};
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(c[i].qc_m3h, expected[i][0], 1e-12) << c[i].name;
    EXPECT_NEAR(c[i].H_m, expected[i][1], 1e-4) << c[i].name;
    // every corner sits on the boundary of the region
    EXPECT_NEAR(env.RegionMargin(c[i].qc_m3h, c[i].H_m), 0.0, 1e-9) << c[i].name;
  }
  // The iso-frequency curves at 30 and 60 Hz end on the thrust parabolas.
  EXPECT_NEAR(env.IsoFrequencyHead(30, 2.0), env.UpthrustHead(2.0), 1e-9);
  EXPECT_NEAR(env.IsoFrequencyHead(60, 0.5), env.DownthrustHead(0.5), 1e-9);
  EXPECT_NEAR(env.IsoFrequencyHead(30, 0.25), 0.25 * env.IsoFrequencyHead(60, 0.5), 1e-12);
}

TEST(EspEnvelope, TightConstants) {
  const Model model;
  const Envelope env(model, EnvelopeSpec::Tight());
  EXPECT_NEAR(env.k_dt(), 73.88552, 1e-5);
  EXPECT_NEAR(env.k_ut(), 7.209065, 1e-6);
  EXPECT_EQ(env.BandUpper(2.0), 115.0);  // the cap binds: 73.9 * 4 > 115
  EXPECT_NEAR(env.BandUpper(1.0), 73.88552, 1e-5);
  for (const auto& c : env.Corners()) {
    EXPECT_NEAR(env.RegionMargin(c.qc_m3h, c.H_m), 0.0, 1e-8) << c.name;
  }
}

TEST(EspEnvelope, RegionEqualsFrequencyAndFlowLimitsAtSteadyState) {
  // docs/plant.md section 7: for a steady state, inside the region <=> 30 <= f <= 60 and
  // 0.5 <= 60 q / f <= 4 m3/h (because H60(q)/q^2 decreases in q).
  const Model model;
  const Envelope env(model);
  int inside = 0, outside = 0;
  for (double f = 26; f <= 64; f += 1.7) {
    for (double zc = 0.08; zc <= 0.9; zc += 0.037) {
      const SteadyState ss = SolveSteadyState(model, {f, zc});
      if (!ss.IsSolutionUsable()) continue;
      const double q = ss.y.qc_m3h, q0 = 60 * q / f;
      const bool by_inputs = f >= 30 && f <= 60 && q0 >= 0.5 && q0 <= 4.0;
      const double margin = env.RegionMargin(q, ss.y.H_m);
      if (std::abs(margin) < 1e-6) continue;  // on the boundary: either answer is right
      EXPECT_EQ(margin > 0, by_inputs) << f << " Hz, Zc " << zc << ", q0 " << q0;
      (by_inputs ? inside : outside)++;
    }
  }
  EXPECT_GT(inside, 50);
  EXPECT_GT(outside, 20);
}

TEST(EspEnvelope, BandMarginSign) {
  const Model model;
  const Envelope env(model);
  EXPECT_GT(env.BandMargin(2.0, 60.0), 0);
  EXPECT_NEAR(env.BandMargin(2.0, 60.0), std::min(60.0 - 4 * env.k_ut(), 4 * env.k_dt() - 60.0),
              1e-12);
  EXPECT_LT(env.BandMargin(4.0, 80.0), 0);  // below upthrust
  EXPECT_NEAR(env.BandMargin(4.0, 80.0), 80.0 - 16 * env.k_ut(), 1e-12);
}

TEST(EspEnvelope, InvalidSpecIsRejected) {
  const Model model;
  EnvelopeSpec s;
  s.q0_min_m3h = 5;
  EXPECT_THROW(Envelope(model, s), srmpc::Error);
  s = EnvelopeSpec();
  s.H_max_m = -1;
  std::string error;
  EXPECT_FALSE(s.IsValid(&error));
  EXPECT_NE(error.find("H_max"), std::string::npos);
}

}  // namespace
}  // namespace srmpc::esp
