#include "srmpc/narx/lhs.h"

#include <cmath>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "srmpc/common/error.h"

namespace srmpc::narx {
namespace {

// The stratum i with i/n <= v < (i+1)/n, computed with the same divisions as the bounds.
int StratumOf(double v, int n) {
  int s = static_cast<int>(std::floor(v * n));
  if (s > 0 && v < static_cast<double>(s) / n) --s;
  if (v >= static_cast<double>(s + 1) / n) ++s;
  return s;
}

TEST(NarxLhs, ExactlyOnePointPerStratumOnEveryDimension) {
  for (const int n : {1, 2, 7, 50, 1000}) {
    const Eigen::MatrixXd x = LatinHypercube(n, 3, 42);
    ASSERT_EQ(x.rows(), n);
    ASSERT_EQ(x.cols(), 3);
    for (int j = 0; j < 3; ++j) {
      std::vector<int> count(n, 0);
      for (int i = 0; i < n; ++i) {
        ASSERT_GE(x(i, j), 0.0);
        ASSERT_LT(x(i, j), 1.0);
        const int s = StratumOf(x(i, j), n);
        ASSERT_GE(s, 0);
        ASSERT_LT(s, n);
        ++count[s];
      }
      for (int s = 0; s < n; ++s)
        EXPECT_EQ(count[s], 1) << "n " << n << " dim " << j << " stratum " << s;
    }
  }
}

TEST(NarxLhs, ColumnMeanIsWithinHalfAStratumOfOneHalf) {
  // One point in each of n strata: the mean lies in [sum i/n, sum (i+1)/n] / n = 0.5 -+ 0.5/n.
  const int n = 200;
  const Eigen::MatrixXd x = LatinHypercube(n, 4, 7);
  for (int j = 0; j < 4; ++j) EXPECT_NEAR(x.col(j).mean(), 0.5, 0.5 / n + 1e-15);
}

TEST(NarxLhs, CenteredPointsAreStratumMidpoints) {
  const int n = 16;
  const Eigen::MatrixXd x = LatinHypercube(n, 2, 3, LhsJitter::kCentered);
  for (int j = 0; j < 2; ++j) {
    std::set<double> values;
    for (int i = 0; i < n; ++i) values.insert(x(i, j));
    std::set<double> expected;
    for (int i = 0; i < n; ++i) expected.insert((i + 0.5) / n);
    EXPECT_EQ(values, expected);
  }
}

TEST(NarxLhs, SeedDeterminesTheDesignAndColumnsAreIndependent) {
  const Eigen::MatrixXd a = LatinHypercube(100, 3, 11), b = LatinHypercube(100, 3, 11);
  const Eigen::MatrixXd c = LatinHypercube(100, 3, 12);
  EXPECT_EQ(a, b);
  EXPECT_GT((a - c).cwiseAbs().maxCoeff(), 0.1);
  // Different columns use different permutations.
  std::vector<int> s0, s1;
  for (int i = 0; i < 100; ++i) {
    s0.push_back(StratumOf(a(i, 0), 100));
    s1.push_back(StratumOf(a(i, 1), 100));
  }
  EXPECT_NE(s0, s1);
}

TEST(NarxLhs, RejectsEmptyDesigns) {
  EXPECT_THROW(LatinHypercube(0, 2, 1), Error);
  EXPECT_THROW(LatinHypercube(5, 0, 1), Error);
}

}  // namespace
}  // namespace srmpc::narx
