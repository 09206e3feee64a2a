#include "srmpc/narx/split.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <gtest/gtest.h>

#include "srmpc/common/error.h"
#include "srmpc/common/random.h"

namespace srmpc::narx {
namespace {

// A table whose inputs f, zc are pseudo-random in [30, 60] x [0.1, 0.6].
NarxTable MakeTable(int n) {
  TimeSeries ts;
  SeriesVariable h{"H", "H_m", "m", {}}, f{"f", "f_Hz", "Hz", {}}, z{"zc", "zc", "", {}};
  Rng rng(99);
  for (int k = 0; k < n; ++k) {
    h.values.push_back(k);
    f.values.push_back(30 + 30 * rng.Uniform());
    z.values.push_back(0.1 + 0.5 * rng.Uniform());
  }
  ts.outputs = {h};
  ts.inputs = {f, z};
  return BuildNarxTable(ts, 0, NarxOptions());
}

void ExpectPartition(const Split& s, int n) {
  std::vector<int> all = s.train;
  all.insert(all.end(), s.validation.begin(), s.validation.end());
  all.insert(all.end(), s.test.begin(), s.test.end());
  std::sort(all.begin(), all.end());
  ASSERT_EQ(static_cast<int>(all.size()), n);
  for (int i = 0; i < n; ++i) ASSERT_EQ(all[i], i);
}

TEST(NarxSplit, ChronologicalSizesAndOrder) {
  const NarxTable t = MakeTable(1002);  // 1000 rows
  const Split s = MakeSplit(t, {}, SplitOptions());
  EXPECT_EQ(s.train.size(), 500u);
  EXPECT_EQ(s.validation.size(), 250u);
  EXPECT_EQ(s.test.size(), 250u);
  ExpectPartition(s, 1000);
  // Chronology: every training row precedes every validation row, which precede the test rows.
  EXPECT_EQ(s.train.front(), 0);
  EXPECT_EQ(s.train.back() + 1, s.validation.front());
  EXPECT_EQ(s.validation.back() + 1, s.test.front());
  EXPECT_EQ(s.test.back(), 999);
  EXPECT_TRUE(std::is_sorted(s.train.begin(), s.train.end()));
}

TEST(NarxSplit, ChronologicalRoundingGivesTheRemainderToTest) {
  const NarxTable t = MakeTable(39 + 2);  // 39 rows
  const Split s = MakeSplit(t, {}, SplitOptions());
  EXPECT_EQ(s.train.size(), 19u);      // floor(19.5)
  EXPECT_EQ(s.validation.size(), 9u);  // floor(9.75)
  EXPECT_EQ(s.test.size(), 11u);
}

TEST(NarxSplit, StratifiedKeepsTheProportionsInEveryStratum) {
  const NarxTable t = MakeTable(4002);
  const SplitOptions o = SplitOptions::Defaults(SplitMethod::kStratified);
  EXPECT_EQ(o.train, 0.8);
  EXPECT_EQ(o.validation, 0.2);
  EXPECT_EQ(o.test, 0.0);
  const Split s = MakeSplit(t, {"f_t0", "zc_t0"}, o);
  ExpectPartition(s, 4000);
  EXPECT_EQ(s.num_strata, 16);
  // Independent stratum of each row: 4 equal bins of f_t0 and zc_t0 over their ranges.
  const int jf = t.ColumnIndex("f_t0"), jz = t.ColumnIndex("zc_t0");
  const double flo = t.values.col(jf).minCoeff(), fhi = t.values.col(jf).maxCoeff();
  const double zlo = t.values.col(jz).minCoeff(), zhi = t.values.col(jz).maxCoeff();
  const auto bin = [](double v, double lo, double hi) {
    return std::min(3, static_cast<int>(4 * (v - lo) / (hi - lo)));
  };
  std::map<int, int> size, in_train;
  for (int r = 0; r < 4000; ++r) {
    const int stratum = bin(t.values(r, jf), flo, fhi) + 4 * bin(t.values(r, jz), zlo, zhi);
    EXPECT_EQ(s.stratum[r], stratum);
    ++size[stratum];
  }
  for (const int r : s.train) ++in_train[s.stratum[r]];
  for (const auto& [stratum, m] : size) {
    EXPECT_LE(std::abs(in_train[stratum] - 0.8 * m), 0.5 + 1e-9) << "stratum " << stratum;
  }
  EXPECT_TRUE(s.test.empty());
  EXPECT_TRUE(std::is_sorted(s.validation.begin(), s.validation.end()));
}

TEST(NarxSplit, StratifiedShuffleIsSeeded) {
  const NarxTable t = MakeTable(1002);
  SplitOptions o = SplitOptions::Defaults(SplitMethod::kStratified);
  const Split a = MakeSplit(t, {"f_t0", "zc_t0"}, o);
  const Split b = MakeSplit(t, {"f_t0", "zc_t0"}, o);
  o.seed = 2;
  const Split c = MakeSplit(t, {"f_t0", "zc_t0"}, o);
  EXPECT_EQ(a.train, b.train);
  EXPECT_NE(a.train, c.train);
}

TEST(NarxSplit, InvalidOptionsAndColumnsAreRejected) {
  const NarxTable t = MakeTable(100);
  SplitOptions o;
  o.train = 0.5;
  o.validation = 0.5;
  o.test = 0.5;
  EXPECT_FALSE(o.IsValid(nullptr));
  EXPECT_THROW(MakeSplit(t, {}, o), Error);
  o = SplitOptions::Defaults(SplitMethod::kStratified);
  EXPECT_THROW(MakeSplit(t, {"nope_t0"}, o), Error);
  o.bins = 0;
  EXPECT_FALSE(o.IsValid(nullptr));
  EXPECT_THROW(ParseSplitMethod("random"), Error);
  EXPECT_EQ(ParseSplitMethod("chrono"), SplitMethod::kChronological);
}

}  // namespace
}  // namespace srmpc::narx
