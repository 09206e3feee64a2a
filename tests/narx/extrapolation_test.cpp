// The extrapolation criterion for zone models (narx/extrapolation.h): the multi-step prediction
// error on a data set with another scaler than the model's, against an independent row-by-row
// free run through NarxModel::Evaluate, and the member rule on synthetic fronts whose answer is
// known by construction.
#include "srmpc/narx/extrapolation.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "runtime_test_util.h"
#include "srmpc/common/error.h"
#include "srmpc/narx/validation.h"

namespace srmpc::narx {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A raw (unscaled) chronological data set of y(k) = 0.8 y(k-1) + 0.5 u(k) + 3 with a
// deterministic, irregular input; the data set's scaler (for the reported MSE) is H: (10, 4).
LoadedDataset MakeData(int rows) {
  LoadedDataset d;
  d.dir = "synthetic";
  d.meta = {{"split", {{"method", "chrono"}, {"rows_in_time_order", true}}}};
  d.scaled = false;
  d.scaler = Scaler::FromJson(
      {{"method", "zscore"},
       {"variables",
        {{"H", {{"offset", 10.0}, {"scale", 4.0}}}, {"f", {{"offset", 45.0}, {"scale", 9.0}}}}}},
      "test");
  CsvTable t;
  t.source = "synthetic/validation.csv";
  t.columns = {"H_t0", "H_t1", "f_t0"};
  double y = 20;
  for (int k = 0; k < rows; ++k) {
    const double u = 40 + 10 * std::sin(0.7 * k) + 3 * std::cos(2.3 * k);
    const double next = 0.8 * y + 0.5 * u + 3;
    t.rows.push_back({next, y, u});
    t.line_numbers.push_back(k + 2);
    y = next;
  }
  d.validation = t;
  d.test = t;
  return d;
}

// The model 0.7 y(k-1) + 0.6 u(k) + 2 (physical), written on ITS OWN scaled variables
// (H: offset 30, scale 2; f: offset 50, scale 5), which differ from the data set's scaler.
NarxModel MakeModel() {
  nlohmann::json meta =
      test::DatasetJson("H", {"H"}, {"f"}, {{"H", {30.0, 2.0}}, {"f", {50.0, 5.0}}});
  meta["features"] = {"H_t1", "f_t0"};
  // y_s = (y - 30) / 2 with y = 0.7 (2 H_t1s + 30) + 0.6 (5 f_t0s + 50) + 2:
  // y_s = 0.7 H_t1s + 1.5 f_t0s + (21 + 30 + 2 - 30) / 2.
  return NarxModel::FromInfix("0.7 * H_t1 + 1.5 * f_t0 + 11.5", meta, /*scaled=*/true, "typed");
}

// Independent computation: row-by-row free runs through the physical runtime.
double HorizonMseByHand(const NarxModel& m, const CsvTable& t, int horizon, double ds_scale) {
  double sum = 0;
  long count = 0;
  const int n = static_cast<int>(t.rows.size());
  for (int r = 0; r + horizon <= n; ++r) {
    double yprev = t.rows[r][1];
    for (int s = 0; s < horizon; ++s) {
      const double x[2] = {yprev, t.rows[r + s][2]};
      const double p = m.Evaluate(x);
      const double e = (p - t.rows[r + s][0]) / ds_scale;
      sum += e * e;
      ++count;
      yprev = p;
    }
  }
  return sum / static_cast<double>(count);
}

TEST(NarxExtrapolation, HorizonErrorEqualsAnIndependentFreeRunAcrossScalers) {
  const LoadedDataset d = MakeData(200);
  const NarxModel m = MakeModel();
  // The scaled infix is the physical law stated in the comment.
  const double x[2] = {25, 42};
  ASSERT_NEAR(m.Evaluate(x), 0.7 * 25 + 0.6 * 42 + 2, 1e-12);
  for (int k : {1, 2, 8, 20}) {
    HorizonErrorOptions o;
    o.horizon = k;
    const HorizonErrorSummary s = HorizonPredictionError(m, d, o);
    ASSERT_EQ(s.status, HorizonErrorStatus::kSuccess) << s.message;
    EXPECT_EQ(s.starts, 200 - k + 1);
    const double expect = HorizonMseByHand(m, d.validation, k, 4.0);
    EXPECT_NEAR(s.mse, expect, 1e-10 * expect) << "k = " << k;
    EXPECT_NEAR(s.rmse, 4.0 * std::sqrt(expect), 1e-9 * s.rmse);
    EXPECT_NEAR(s.nrmse, 100 * s.rmse / s.range, 1e-12);
  }
  // k = 1 is the one-step error the validation protocol reports on the same split.
  ValidationOptions vo;
  vo.split = "validation";
  HorizonErrorOptions one;
  one.horizon = 1;
  EXPECT_NEAR(HorizonPredictionError(m, d, one).mse, ValidateModel(m, d, vo).one_step_mse, 1e-12);
  // The error of a model that is wrong in its gain grows with the horizon (the lag feeds it back).
  HorizonErrorOptions k2, k8;
  k2.horizon = 2;
  k8.horizon = 8;
  EXPECT_GT(HorizonPredictionError(m, d, k8).mse, HorizonPredictionError(m, d, k2).mse);
}

TEST(NarxExtrapolation, HorizonErrorRejectsBadInput) {
  const NarxModel m = MakeModel();
  LoadedDataset d = MakeData(5);
  HorizonErrorOptions o;
  o.horizon = 6;
  EXPECT_THROW(HorizonPredictionError(m, d, o), Error);  // fewer rows than the horizon
  o.horizon = 0;
  EXPECT_THROW(HorizonPredictionError(m, d, o), Error);
  o.horizon = 2;
  d.meta["split"]["method"] = "random";
  try {
    HorizonPredictionError(m, d, o);
    FAIL() << "a random split was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("split.method"), std::string::npos) << e.what();
  }
}

TEST(NarxExtrapolation, HorizonErrorOfANonFiniteModel) {
  nlohmann::json meta =
      test::DatasetJson("H", {"H"}, {"f"}, {{"H", {0.0, 1.0}}, {"f", {0.0, 1.0}}});
  meta["features"] = {"H_t1", "f_t0"};
  const NarxModel m =
      NarxModel::FromInfix("exp(H_t1)", meta, false, "typed");  // exp(20) -> exp(exp(20))
  HorizonErrorOptions o;
  o.horizon = 3;
  const HorizonErrorSummary s = HorizonPredictionError(m, MakeData(50), o);
  EXPECT_EQ(s.status, HorizonErrorStatus::kNonFinite);
  EXPECT_EQ(s.mse, kInf);
}

ZoneMemberFigures Member(int c, double loss, double free_run, double envelope) {
  ZoneMemberFigures m;
  m.complexity = c;
  m.in_zone_loss = loss;
  m.in_zone_free_run_nrmse = free_run;
  m.envelope_error = envelope;
  return m;
}

// The case the rule exists for: the most accurate member in its zone explodes outside it.
TEST(NarxExtrapolation, RulePrefersTheMemberThatExtrapolates) {
  const std::vector<ZoneMemberFigures> front = {
      Member(5, 1e-3, 3.0, 1e-4),     // extrapolates best, but 1000x the lowest in-zone loss
      Member(12, 2e-6, 0.5, 5e-3),    // eligible (2x the lowest)
      Member(19, 2.5e-6, 0.4, 2e-3),  // eligible (2.5x), the lowest envelope error: the answer
      Member(28, 1e-6, 0.2, 1e7),     // the lowest in-zone loss, useless outside the zone
  };
  EXPECT_EQ(SelectExtrapolatingMember(front), 2);
  // A narrower window leaves 19 out: then 12, the better of the two left.
  ExtrapolationRule narrow;
  narrow.loss_window = 2.2;
  EXPECT_EQ(SelectExtrapolatingMember(front, narrow), 1);
  // With a window of 1 only the most accurate member is eligible, however it extrapolates.
  ExtrapolationRule one;
  one.loss_window = 1;
  EXPECT_EQ(SelectExtrapolatingMember(front, one), 3);
}

TEST(NarxExtrapolation, RuleTiesFreeRunAndNonFiniteFigures) {
  // Envelope errors within 5 % count as equal: the simpler member wins the tie.
  std::vector<ZoneMemberFigures> front = {Member(20, 1e-6, 0.3, 1.04e-3),
                                          Member(26, 1e-6, 0.3, 1.00e-3)};
  EXPECT_EQ(SelectExtrapolatingMember(front), 0);
  ExtrapolationRule exact;
  exact.envelope_tie_tolerance = 0;
  EXPECT_EQ(SelectExtrapolatingMember(front, exact), 1);
  // A member whose in-zone free run is above the bar is not eligible.
  front = {Member(10, 1e-6, 6.0, 1e-5), Member(14, 1.5e-6, 1.0, 1e-3)};
  EXPECT_EQ(SelectExtrapolatingMember(front), 1);
  // Non-finite figures: ineligible; none left: -1.
  front = {Member(10, 1e-6, 1.0, kInf), Member(14, kInf, 1.0, 1e-3)};
  EXPECT_EQ(SelectExtrapolatingMember(front), -1);
  EXPECT_EQ(SelectExtrapolatingMember({}), -1);
  ExtrapolationRule bad;
  bad.loss_window = 0.5;
  EXPECT_THROW(SelectExtrapolatingMember(front, bad), Error);
}

}  // namespace
// A model reads the inputs when its expression has an input regressor; "H_t1" alone does not
// (ensemble selection refuses such a member: its rows constrain no move).
TEST(NarxModelInputs, DependsOnInputsOnlyWithAnInputRegressor) {
  nlohmann::json meta =
      test::DatasetJson("H", {"H"}, {"f"}, {{"H", {30.0, 2.0}}, {"f", {50.0, 5.0}}});
  meta["features"] = {"H_t1", "f_t0"};
  EXPECT_TRUE(MakeModel().DependsOnInputs());
  EXPECT_FALSE(NarxModel::FromInfix("0.9 * H_t1 + 0.1", meta, true, "typed").DependsOnInputs());
  EXPECT_TRUE(NarxModel::FromInfix("H_t1 + 0.0001 * f_t0", meta, true, "typed").DependsOnInputs());
}

}  // namespace srmpc::narx
