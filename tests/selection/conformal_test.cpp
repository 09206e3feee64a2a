// Split conformal quantiles on hand cases: the rank ceil((n + 1)(1 - risk)), exact products
// that floating point would round up, too few scores for the risk, NaN as the worst case; and
// the coverage of the rule on exchangeable draws (an independent frequency check).
#include "srmpc/selection/conformal.h"

#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "srmpc/common/error.h"

namespace srmpc::selection {
namespace {

TEST(SelectionConformal, RankOnHandCases) {
  EXPECT_EQ(ConformalRank(19, 0.05), 19);  // (20)(0.95) = 19 exactly
  EXPECT_EQ(ConformalRank(99, 0.1), 90);   // (100)(0.9) = 90 exactly
  EXPECT_EQ(ConformalRank(100, 0.1), 91);  // 90.9 -> 91
  EXPECT_EQ(ConformalRank(10, 0.05), 11);  // 10.45 -> 11 > n: no finite quantile
  EXPECT_EQ(ConformalRank(1, 0.9), 1);     // 0.2 -> 1
  EXPECT_EQ(ConformalRank(49, 0.02), 49);  // (50)(0.98) = 49 exactly
  EXPECT_THROW(ConformalRank(10, 0.0), Error);
  EXPECT_THROW(ConformalRank(10, 1.0), Error);
  EXPECT_THROW(ConformalRank(0, 0.1), Error);
}

TEST(SelectionConformal, QuantileIsTheRankedScore) {
  std::vector<double> s;
  for (int i = 1; i <= 19; ++i) s.push_back(20 - i);  // 19, 18, ..., 1 (any order)
  EXPECT_DOUBLE_EQ(ConformalQuantile(s, 0.05), 19.0);
  EXPECT_DOUBLE_EQ(ConformalQuantile(s, 0.5), 10.0);    // (20)(0.5) = 10
  EXPECT_DOUBLE_EQ(ConformalQuantile(s, 0.3), 14.0);    // 14 exactly
  EXPECT_TRUE(std::isinf(ConformalQuantile(s, 0.04)));  // rank 20 > 19
  EXPECT_TRUE(std::isinf(ConformalQuantile({}, 0.5)));
  // A NaN score (an episode that did not finish) is the largest.
  s[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(std::isinf(ConformalQuantile(s, 0.05)));
  EXPECT_DOUBLE_EQ(ConformalQuantile(s, 0.1), 18.0);  // rank 18 of {1..18, inf}
}

// On i.i.d. draws the fresh score exceeds the quantile in at most `risk` of the repetitions
// (in expectation: between risk - 1/(n+1) and risk); checked over 20000 repetitions.
TEST(SelectionConformal, CoverageOnExchangeableDraws) {
  std::mt19937_64 rng(3);
  std::exponential_distribution<double> draw(1.0);
  for (const auto& [n, risk] : {std::pair{19, 0.05}, {49, 0.1}, {99, 0.2}}) {
    int exceed = 0;
    const int reps = 20000;
    for (int r = 0; r < reps; ++r) {
      std::vector<double> s(n);
      for (double& v : s) v = draw(rng);
      exceed += draw(rng) > ConformalQuantile(s, risk);
    }
    const double rate = static_cast<double>(exceed) / reps;
    EXPECT_LE(rate, risk + 0.01) << n << " " << risk;
    EXPECT_GE(rate, risk - 1.0 / (n + 1) - 0.01) << n << " " << risk;
  }
}

}  // namespace
}  // namespace srmpc::selection
