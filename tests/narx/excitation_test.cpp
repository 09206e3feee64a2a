#include "srmpc/narx/excitation.h"

#include <cmath>

#include <gtest/gtest.h>

#include "srmpc/common/error.h"
#include "srmpc/esp_model/zones.h"

namespace srmpc::narx {
namespace {

TEST(NarxExcitation, LevelsInsideTheBoxAndHoldsInRange) {
  ExcitationOptions o;
  o.box = esp::ZoneBox(2);
  o.num_samples = 20000;
  const Excitation e = GenerateExcitation(o, 5);
  ASSERT_FALSE(e.segments.empty());
  for (const auto& s : e.segments) {
    EXPECT_GE(s.u.f_Hz, o.box.f_min_Hz);
    EXPECT_LE(s.u.f_Hz, o.box.f_max_Hz);
    EXPECT_GE(s.u.zc, o.box.zc_min);
    EXPECT_LE(s.u.zc, o.box.zc_max);
    EXPECT_GE(s.drawn_length, 1);
    EXPECT_LE(s.drawn_length, 150);
  }
  ASSERT_EQ(static_cast<int>(e.inputs.size()), o.num_samples);
  for (const auto& u : e.inputs) EXPECT_TRUE(o.box.Contains(u));
}

TEST(NarxExcitation, SegmentsTileTheSignal) {
  ExcitationOptions o;
  o.num_samples = 5003;
  const Excitation e = GenerateExcitation(o, 9);
  int next = 0;
  for (size_t i = 0; i < e.segments.size(); ++i) {
    const auto& s = e.segments[i];
    EXPECT_EQ(s.start, next);
    // Only the last segment may be cut short.
    if (i + 1 < e.segments.size()) {
      EXPECT_EQ(s.length, s.drawn_length);
    }
    EXPECT_LE(s.length, s.drawn_length);
    EXPECT_GE(s.length, 1);
    for (int k = s.start; k < s.start + s.length; ++k) {
      EXPECT_EQ(e.inputs[k].f_Hz, s.u.f_Hz);
      EXPECT_EQ(e.inputs[k].zc, s.u.zc);
    }
    next += s.length;
  }
  EXPECT_EQ(next, o.num_samples);
  EXPECT_GE(e.lhs_points, static_cast<int>(e.segments.size()));
}

TEST(NarxExcitation, HoldsAreStratifiedOverTheirRange) {
  // LHS holds are uniform over the integers 1..150: their mean is 75.5 up to a stratum.
  ExcitationOptions o;
  o.num_samples = 40000;
  const Excitation e = GenerateExcitation(o, 3);
  double sum = 0;
  int shortest = 1000, longest = 0;
  for (const auto& s : e.segments) {
    sum += s.drawn_length;
    shortest = std::min(shortest, s.drawn_length);
    longest = std::max(longest, s.drawn_length);
  }
  EXPECT_NEAR(sum / e.segments.size(), 75.5, 2.0);
  EXPECT_LE(shortest, 3);   // short transients are present ...
  EXPECT_GE(longest, 148);  // ... and so are long steady holds
}

TEST(NarxExcitation, FixedHoldGivesEqualSegments) {
  ExcitationOptions o;
  o.num_samples = 100;
  o.hold_min_samples = o.hold_max_samples = 7;
  const Excitation e = GenerateExcitation(o, 1);
  EXPECT_EQ(e.segments.size(), 15u);  // ceil(100 / 7)
  EXPECT_EQ(e.segments.back().length, 100 - 14 * 7);
}

TEST(NarxExcitation, SeedChangesTheLevels) {
  ExcitationOptions o;
  o.num_samples = 1000;
  const Excitation a = GenerateExcitation(o, 1), b = GenerateExcitation(o, 1),
                   c = GenerateExcitation(o, 2);
  ASSERT_EQ(a.segments.size(), b.segments.size());
  for (size_t i = 0; i < a.segments.size(); ++i)
    EXPECT_EQ(a.segments[i].u.f_Hz, b.segments[i].u.f_Hz);
  EXPECT_NE(a.segments[0].u.f_Hz, c.segments[0].u.f_Hz);
}

TEST(NarxExcitation, InvalidOptionsAreRejectedWithTheField) {
  std::string error;
  ExcitationOptions o;
  EXPECT_TRUE(o.IsValid(&error)) << error;
  o.hold_min_samples = 0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("hold"), std::string::npos);
  EXPECT_THROW(GenerateExcitation(o, 1), Error);
  o = ExcitationOptions();
  o.box.zc_max = 1.5;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("zc_max"), std::string::npos);
  o = ExcitationOptions();
  o.box.f_min_Hz = 70;
  EXPECT_FALSE(o.IsValid(&error));
  o = ExcitationOptions();
  o.num_samples = 0;
  EXPECT_FALSE(o.IsValid(&error));
}

}  // namespace
}  // namespace srmpc::narx
