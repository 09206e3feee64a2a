#include "srmpc/narx/scaler.h"

#include <cmath>
#include <numeric>

#include <gtest/gtest.h>

#include "srmpc/common/error.h"

namespace srmpc::narx {
namespace {

// A table built from a non-trivial series: H_k = 50 + 10 sin(0.1 k) + 0.01 k^1.5, f_k = 30 + (k %
// 17).
NarxTable MakeTable(int n) {
  TimeSeries ts;
  SeriesVariable h{"H", "H_m", "m", {}}, f{"f", "f_Hz", "Hz", {}};
  for (int k = 0; k < n; ++k) {
    h.values.push_back(50 + 10 * std::sin(0.1 * k) + 0.01 * std::pow(k, 1.5));
    f.values.push_back(30 + (k % 17));
  }
  ts.outputs = {h};
  ts.inputs = {f};
  return BuildNarxTable(ts, 0, NarxOptions());
}

std::vector<int> Range(int a, int b) {
  std::vector<int> v(b - a);
  std::iota(v.begin(), v.end(), a);
  return v;
}

TEST(NarxScaler, ZScoreUsesTheTrainingMeanAndPopulationStd) {
  const NarxTable t = MakeTable(400);
  const auto train = Range(0, 200);
  const Scaler s = Scaler::Fit(ScalingMethod::kZScore, t, train);
  // Independent statistics of H_t0 over the training rows.
  double mean = 0;
  for (const int r : train) mean += t.values(r, 0);
  mean /= train.size();
  double var = 0;
  for (const int r : train) var += std::pow(t.values(r, 0) - mean, 2);
  const double sd = std::sqrt(var / train.size());
  EXPECT_NEAR(s.Get("H").offset, mean, 1e-12 * std::abs(mean));
  EXPECT_NEAR(s.Get("H").scale, sd, 1e-12 * sd);
  // Scaled training targets have mean 0 and variance 1.
  double m = 0, v = 0;
  for (const int r : train) m += s.Scale("H", t.values(r, 0));
  m /= train.size();
  for (const int r : train) v += std::pow(s.Scale("H", t.values(r, 0)) - m, 2);
  EXPECT_NEAR(m, 0, 1e-12);
  EXPECT_NEAR(v / train.size(), 1, 1e-12);
  EXPECT_EQ(s.Get("H").count, 200);
}

TEST(NarxScaler, MinMaxMapsTheTrainingRangeOntoTheUnitInterval) {
  const NarxTable t = MakeTable(300);
  const auto train = Range(0, 150);
  const Scaler s = Scaler::Fit(ScalingMethod::kMinMax, t, train);
  double lo = 1e300, hi = -1e300;
  for (const int r : train) {
    const double z = s.Scale("f", t.values(r, t.ColumnIndex("f_t0")));
    lo = std::min(lo, z);
    hi = std::max(hi, z);
  }
  EXPECT_DOUBLE_EQ(lo, 0.0);
  EXPECT_DOUBLE_EQ(hi, 1.0);
  EXPECT_EQ(s.Get("f").offset, 30.0);
  EXPECT_EQ(s.Get("f").scale, 16.0);
}

TEST(NarxScaler, RoundTripRecoversRawValues) {
  const NarxTable t = MakeTable(100);
  for (const auto method : {ScalingMethod::kZScore, ScalingMethod::kMinMax}) {
    const Scaler s = Scaler::Fit(method, t, Range(0, 50));
    for (int r = 0; r < t.values.rows(); ++r) {
      for (size_t j = 0; j < t.columns.size(); ++j) {
        const double x = t.values(r, j);
        const auto& var = t.columns[j].variable;
        EXPECT_NEAR(s.Unscale(var, s.Scale(var, x)), x, 1e-12 * std::abs(x));
      }
    }
    const Scaler back = Scaler::FromJson(s.ToJson(), "test");
    EXPECT_EQ(back.method(), method);
    for (const auto& v : s.variables()) {
      EXPECT_EQ(back.Get(v.variable).offset, v.offset);
      EXPECT_EQ(back.Get(v.variable).scale, v.scale);
    }
  }
}

TEST(NarxScaler, NoLeakageChangingNonTrainingRowsLeavesTheScalerUnchanged) {
  NarxTable t = MakeTable(400);
  const auto train = Range(0, 200);
  const Scaler before = Scaler::Fit(ScalingMethod::kZScore, t, train);
  ASSERT_GT(t.values.rows(), 300);
  for (int r = 200; r < t.values.rows(); ++r) t.values.row(r) *= 1000.0;
  const Scaler after = Scaler::Fit(ScalingMethod::kZScore, t, train);
  EXPECT_EQ(before.ToJson(), after.ToJson());
  // ... while changing one training row does change it.
  t.values(3, 0) += 1.0;
  EXPECT_NE(Scaler::Fit(ScalingMethod::kZScore, t, train).ToJson(), before.ToJson());
}

TEST(NarxScaler, VariablesShareOneScaleAcrossTheirLags) {
  const NarxTable t = MakeTable(50);
  const Scaler s = Scaler::Fit(ScalingMethod::kZScore, t, Range(0, 25));
  EXPECT_EQ(s.variables().size(), 2u);  // H and f, not one per column
}

TEST(NarxScaler, ConstantVariablesAndEmptyTrainingAreHandled) {
  TimeSeries ts;
  ts.outputs = {{"H", "H_m", "m", std::vector<double>(20, 3.0)}};
  ts.inputs = {{"f", "f_Hz", "Hz", std::vector<double>(20, 40.0)}};
  for (int k = 0; k < 20; ++k) ts.outputs[0].values[k] += k;
  const NarxTable t = BuildNarxTable(ts, 0, NarxOptions());
  const Scaler s = Scaler::Fit(ScalingMethod::kZScore, t, Range(0, 10));
  EXPECT_TRUE(s.Get("f").constant);
  EXPECT_EQ(s.Get("f").scale, 1.0);
  EXPECT_EQ(s.Scale("f", 40.0), 0.0);
  EXPECT_FALSE(s.Get("H").constant);
  EXPECT_THROW(Scaler::Fit(ScalingMethod::kZScore, t, {}), Error);
  EXPECT_THROW(ParseScalingMethod("robust"), Error);
  EXPECT_THROW(s.Get("qc"), Error);
  nlohmann::json bad = s.ToJson();
  bad["variables"]["H"]["scale"] = 0.0;
  EXPECT_THROW(Scaler::FromJson(bad, "x.json"), Error);
}

}  // namespace
}  // namespace srmpc::narx
