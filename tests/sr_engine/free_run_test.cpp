// Multi-step (free-run) loss, option loss_horizon: FreeRunMse against an independent row-by-row
// free run, and a search whose front losses are the free-run MSEs of its members.
#include "srmpc/sr_engine/free_run.h"

#include <cmath>

#include <gtest/gtest.h>

#include "srmpc/common/error.h"
#include "srmpc/sr_engine/dataset.h"
#include "srmpc/sr_engine/pareto.h"
#include "srmpc/sr_engine/parser.h"
#include "srmpc/sr_engine/search.h"

namespace srmpc::sr {
namespace {

// A NARX table of y(t) = 0.7 y(t-1) - 0.2 y(t-2) + sin(u(t)) + 0.3 u(t-1) with features
// y_t1, u_t0, y_t2, u_t1 (lags out of order on purpose), target y_t0; consecutive rows.
Dataset Narx(int rows, double noise_seed) {
  std::vector<double> u(rows + 2), y(rows + 2, 0.0);
  for (int t = 0; t < rows + 2; ++t)
    u[t] = std::sin(0.05 * t * noise_seed) + 0.5 * std::cos(0.31 * t);
  for (int t = 2; t < rows + 2; ++t) {
    y[t] = 0.7 * y[t - 1] - 0.2 * y[t - 2] + std::sin(u[t]) + 0.3 * u[t - 1] +
           0.01 * std::sin(7.1 * t);
  }
  std::vector<std::vector<double>> cols(4);
  std::vector<double> target;
  for (int t = 2; t < rows + 2; ++t) {
    cols[0].push_back(y[t - 1]);
    cols[1].push_back(u[t]);
    cols[2].push_back(y[t - 2]);
    cols[3].push_back(u[t - 1]);
    target.push_back(y[t]);
  }
  Dataset d = MakeDataset(cols, target, {"y_t1", "u_t0", "y_t2", "u_t1"});
  d.target_name = "y_t0";
  return d;
}

// The free run written out row by row with EvaluateRow, independent of FreeRunMse.
double NaiveFreeRun(const Expression& e, const Dataset& d, int k,
                    const std::vector<std::int64_t>& starts) {
  double sum = 0;
  long long count = 0;
  for (std::int64_t r : starts) {
    double p1 = 0, p2 = 0;  // own predictions of y(t-1), y(t-2)
    for (int s = 0; s < k; ++s) {
      std::vector<double> row = d.Row(r + s);
      if (s >= 1) row[0] = p1;  // y_t1
      if (s >= 2) row[2] = p2;  // y_t2
      const double pred = EvaluateRow(e, row.data());
      sum += (pred - d.y[r + s]) * (pred - d.y[r + s]);
      ++count;
      p2 = p1;
      p1 = pred;
    }
  }
  return sum / static_cast<double>(count);
}

TEST(SrFreeRun, FeedbackFeaturesFollowTheNarxNames) {
  EXPECT_EQ(NarxFeedbackFeatures({"y_t1", "u_t0", "y_t2", "u_t1"}, "y_t0"),
            (std::vector<int>{0, 2}));
  EXPECT_EQ(NarxFeedbackFeatures({"H_t1", "f_t0"}, "H_t0"), (std::vector<int>{0}));
  EXPECT_TRUE(NarxFeedbackFeatures({"x0", "x1"}, "y").empty());
  EXPECT_TRUE(NarxFeedbackFeatures({"H_t2"}, "H_t0").empty());
}

TEST(SrFreeRun, EqualsAnIndependentFreeRun) {
  const Dataset d = Narx(300, 1.0);
  const std::vector<int> lags = NarxFeedbackFeatures(d.feature_names, d.target_name);
  const std::vector<std::string> names = d.feature_names;
  FreeRunScratch s;
  for (const char* text : {"0.7 * y_t1 - 0.2 * y_t2 + sin(u_t0) + 0.3 * u_t1",
                           "0.9 * y_t1 + u_t0 * 0.5", "y_t1 * y_t2 - cos(u_t1) + 0.1"}) {
    const Expression e = ParseInfix(text, names);
    BatchScratch<double> bs;
    std::vector<double> buf;
    const double one_step = MeanSquaredError(e, d.view(), d.y.data(), &bs, &buf);
    EXPECT_NEAR(FreeRunMse(e, d.view(), d.y.data(), lags, 1, nullptr, 0, &s), one_step,
                1e-13 * one_step)
        << text;  // the same sum in another order
    for (int k : {1, 2, 3, 5}) {
      std::vector<std::int64_t> all;
      for (std::int64_t r = 0; r + k <= d.rows; ++r) all.push_back(r);
      const double want = NaiveFreeRun(e, d, k, all);
      EXPECT_NEAR(FreeRunMse(e, d.view(), d.y.data(), lags, k, nullptr, 0, &s), want, 1e-12 * want)
          << text << " k " << k;
      const std::vector<std::int64_t> some = {0, 7, 7, 100, d.rows - k};
      const double want_some = NaiveFreeRun(e, d, k, some);
      EXPECT_NEAR(FreeRunMse(e, d.view(), d.y.data(), lags, k, some.data(), 5, &s), want_some,
                  1e-12 * want_some);
    }
  }
  // Non-finite predictions give +infinity.
  const Expression bad = ParseInfix("1 / (y_t1 - y_t1)", names);
  EXPECT_TRUE(std::isinf(FreeRunMse(bad, d.view(), d.y.data(), lags, 3, nullptr, 0, &s)));
}

TEST(SrFreeRun, SearchWithLossHorizonReportsFreeRunLosses) {
  const Dataset d = Narx(400, 1.0);
  SearchOptions o;
  o.niterations = 3;
  o.populations = 4;
  o.population_size = 20;
  o.ncycles_per_iteration = 30;
  o.unary_operators = {"sin"};
  o.loss_horizon = 4;
  o.seed = 3;
  RunControl c;
  c.threads = 1;
  const SearchResult r = RunSearch(d, o, c);
  ASSERT_FALSE(r.front.empty());
  std::vector<std::int64_t> all;
  for (std::int64_t k = 0; k + 4 <= d.rows; ++k) all.push_back(k);
  for (const Member& m : r.front) {
    const double want = NaiveFreeRun(m.expr, d, 4, all);
    EXPECT_NEAR(m.loss, want, 1e-10 * want + 1e-300) << ToInfix(m.expr, d.feature_names);
  }
  DatasetBundle b;
  b.train = d;
  b.validation = Narx(200, 1.7);
  const ParetoFront f = MakeFront(r, o, b);
  EXPECT_EQ(f.search["loss"], "free_run_mse");
  EXPECT_EQ(f.search["loss_horizon"], 4);
  std::vector<std::int64_t> vall;
  for (std::int64_t k = 0; k + 4 <= b.validation->rows; ++k) vall.push_back(k);
  for (const FrontMember& m : f.members) {
    const double want = NaiveFreeRun(m.expr, *b.validation, 4, vall);
    EXPECT_NEAR(m.validation_loss, want, 1e-10 * want + 1e-300);
  }
  // A target without lags cannot use a horizon.
  Dataset plain = d;
  plain.target_name = "y";
  EXPECT_THROW(RunSearch(plain, o, c), srmpc::Error);
}

}  // namespace
}  // namespace srmpc::sr
