#include "srmpc/narx/narx_builder.h"

#include <gtest/gtest.h>

#include "srmpc/common/error.h"

namespace srmpc::narx {
namespace {

// y_k = 100 + k, q_k = 500 + k, f_k = 1000 + k, z_k = 2000 + k: every value names its sample.
TimeSeries Synthetic(int n, InputTiming timing) {
  TimeSeries ts;
  ts.input_timing = timing;
  const auto var = [&](const std::string& name, double base) {
    SeriesVariable v;
    v.name = name;
    v.source_column = name;
    for (int k = 0; k < n; ++k) v.values.push_back(base + k);
    return v;
  };
  ts.outputs = {var("H", 100), var("qc", 500)};
  ts.inputs = {var("f", 1000), var("zc", 2000)};
  return ts;
}

double At(const NarxTable& t, int row, const std::string& col) {
  const int j = t.ColumnIndex(col);
  EXPECT_GE(j, 0) << col;
  return t.values(row, j);
}

TEST(NarxBuilder, LagsAlignWithFromSampleTiming) {
  // Row k's input acts from t_k on, so the input in force over the interval ending at t is
  // row t-1's: f_t0 = f(t-1), f_t1 = f(t-2).
  NarxOptions o;
  o.ny = 2;
  o.nu = 1;
  const NarxTable t = BuildNarxTable(Synthetic(20, InputTiming::kFromSample), 0, o);
  EXPECT_EQ(t.first_target, 2);
  ASSERT_EQ(t.values.rows(), 18);
  std::vector<std::string> names;
  for (const auto& c : t.columns) names.push_back(c.name);
  EXPECT_EQ(names,
            (std::vector<std::string>{"H_t0", "H_t1", "H_t2", "f_t0", "f_t1", "zc_t0", "zc_t1"}));
  EXPECT_TRUE(t.columns[0].is_target);
  for (int r = 0; r < 18; ++r) {
    const int k = 2 + r;
    EXPECT_EQ(t.sample_index[r], k);
    EXPECT_EQ(At(t, r, "H_t0"), 100 + k);
    EXPECT_EQ(At(t, r, "H_t1"), 100 + k - 1);
    EXPECT_EQ(At(t, r, "H_t2"), 100 + k - 2);
    EXPECT_EQ(At(t, r, "f_t0"), 1000 + k - 1);
    EXPECT_EQ(At(t, r, "f_t1"), 1000 + k - 2);
    EXPECT_EQ(At(t, r, "zc_t0"), 2000 + k - 1);
    EXPECT_EQ(At(t, r, "zc_t1"), 2000 + k - 2);
  }
}

TEST(NarxBuilder, LagsAlignWithUntilSampleTiming) {
  // Row k's input produced row k's output: f_t0 = f(t).
  NarxOptions o;
  o.nu = 2;
  const NarxTable t = BuildNarxTable(Synthetic(10, InputTiming::kUntilSample), 1, o);
  EXPECT_EQ(t.target, "qc");
  EXPECT_EQ(t.first_target, 2);
  ASSERT_EQ(t.values.rows(), 8);
  for (int r = 0; r < 8; ++r) {
    const int k = 2 + r;
    EXPECT_EQ(At(t, r, "qc_t0"), 500 + k);
    EXPECT_EQ(At(t, r, "qc_t1"), 500 + k - 1);
    EXPECT_EQ(At(t, r, "f_t0"), 1000 + k);
    EXPECT_EQ(At(t, r, "f_t2"), 1000 + k - 2);
  }
  EXPECT_EQ(t.ColumnIndex("H_t1"), -1);  // no cross lags by default
}

TEST(NarxBuilder, CrossOutputLagsAddTheOtherOutputsPastOnly) {
  NarxOptions o;
  o.cross_output_lags = true;
  const NarxTable t = BuildNarxTable(Synthetic(10, InputTiming::kFromSample), 0, o);
  EXPECT_EQ(t.ColumnIndex("qc_t0"), -1);  // never the other output's current value
  ASSERT_GE(t.ColumnIndex("qc_t1"), 0);
  for (int r = 0; r < t.values.rows(); ++r)
    EXPECT_EQ(At(t, r, "qc_t1"), 500 + t.sample_index[r] - 1);
}

TEST(NarxBuilder, NoInputLagsKeepsTheCurrentInput) {
  NarxOptions o;
  o.nu = 0;
  const NarxTable t = BuildNarxTable(Synthetic(5, InputTiming::kFromSample), 0, o);
  EXPECT_EQ(t.columns.size(), 4u);  // H_t0 H_t1 f_t0 zc_t0
  EXPECT_EQ(t.first_target, 1);
  EXPECT_EQ(At(t, 0, "f_t0"), 1000);
}

TEST(NarxBuilder, FirstTargetIndexFormula) {
  NarxOptions o;
  o.ny = 3;
  o.nu = 1;
  EXPECT_EQ(FirstTargetIndex(o, InputTiming::kFromSample), 3);
  o.nu = 4;
  EXPECT_EQ(FirstTargetIndex(o, InputTiming::kFromSample), 5);
  EXPECT_EQ(FirstTargetIndex(o, InputTiming::kUntilSample), 4);
}

TEST(NarxBuilder, LagsLongerThanTheSeriesAreAClearError) {
  NarxOptions o;
  o.ny = 5;
  try {
    BuildNarxTable(Synthetic(5, InputTiming::kFromSample), 0, o);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("longer than the series"), std::string::npos) << e.what();
  }
  EXPECT_THROW(BuildNarxTable(Synthetic(6, InputTiming::kFromSample), 0, o, 3), Error);
  EXPECT_NO_THROW(BuildNarxTable(Synthetic(8, InputTiming::kFromSample), 0, o, 3));
}

TEST(NarxBuilder, BadSeriesAndOptionsAreRejected) {
  TimeSeries ts = Synthetic(10, InputTiming::kFromSample);
  ts.inputs[1].values.pop_back();
  EXPECT_THROW(BuildNarxTable(ts, 0, NarxOptions()), Error);
  ts = Synthetic(10, InputTiming::kFromSample);
  ts.inputs[1].name = "H";
  EXPECT_THROW(BuildNarxTable(ts, 0, NarxOptions()), Error);
  NarxOptions o;
  o.ny = 0;
  EXPECT_FALSE(o.IsValid(nullptr));
  EXPECT_THROW(BuildNarxTable(Synthetic(10, InputTiming::kFromSample), 0, o), Error);
  EXPECT_THROW(BuildNarxTable(Synthetic(10, InputTiming::kFromSample), 2, NarxOptions()), Error);
}

}  // namespace
}  // namespace srmpc::narx
