// NarxModel::Evaluate / ValueAndGradient and NarxPredictor::Predict / PredictOneStep / Push must
// not touch the heap (the controller calls them at every SQP iteration). This binary replaces
// malloc with a counting one (same technique as tests/qp/no_alloc_test.cpp); under sanitizers,
// which own malloc, the tests skip.
#include <atomic>
#include <cstdlib>

#include <gtest/gtest.h>

#include "runtime_test_util.h"
#include "srmpc/narx/predictor.h"

#include "common/malloc_counter.h"

namespace srmpc::narx {
namespace {

using namespace srmpc::narx::test;

const ScaleMap kScales = {
    {"H", {30.0, 12.0}}, {"qc", {2.0, 0.7}}, {"f", {45.0, 8.66}}, {"zc", {0.34, 0.14}}};

NarxModel MakeModel(const std::vector<std::string>& features, const std::string& out,
                    const sr::Expression& e) {
  const auto front =
      MakeFront(features, out + "_t0", DatasetJson(out, {"H", "qc"}, {"f", "zc"}, kScales), {e});
  return NarxModel::FromFront(front, 0, out + ".json");
}

NarxPredictor MakePair() {
  const sr::Expression h =
      Add(Add(Mul(C(0.9), V(0)), Mul(C(0.05), Mul(V(1), V(2)))), Sin(Sub(V(2), V(3))));
  const sr::Expression q = Add(Add(Mul(C(0.7), V(0)), Mul(C(0.1), V(1))), Exp(Mul(C(0.5), V(4))));
  return NarxPredictor({MakeModel({"H_t1", "qc_t1", "f_t0", "f_t1", "zc_t0"}, "H", h),
                        MakeModel({"qc_t1", "H_t2", "f_t0", "zc_t0", "zc_t2"}, "qc", q)},
                       {"H", "qc"}, {"f", "zc"});
}

TEST(NarxRuntimeNoAlloc, CounterSeesAllocations) {
  SRMPC_REQUIRE_MALLOC_COUNTER();
  const long before = g_allocations.load();
  std::vector<double>* v = new std::vector<double>(100);
  const long after = g_allocations.load();
  delete v;
  EXPECT_GE(after - before, 2);
}

TEST(NarxRuntimeNoAlloc, ModelEvaluationDoesNotAllocate) {
  SRMPC_REQUIRE_MALLOC_COUNTER();
  // 11 regressors: two Jet passes.
  sr::Expression e = Sin(V(0));
  for (int i = 1; i < 11; ++i) e = Add(e, Mul(C(0.1 * i), Mul(V(i), V(i - 1))));
  const NarxModel m = MakeModel(
      {"H_t1", "H_t2", "H_t3", "qc_t1", "qc_t2", "f_t0", "f_t1", "f_t2", "zc_t0", "zc_t1", "zc_t2"},
      "H", e);
  const double x[11] = {40, 41, 42, 2, 2.1, 50, 49, 48, 0.3, 0.31, 0.32};
  double g[11];
  const long before = g_allocations.load();
  double sum = 0;
  for (int r = 0; r < 100; ++r) sum += m.Evaluate(x) + m.ValueAndGradient(x, g);
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(NarxRuntimeNoAlloc, PredictDoesNotAllocate) {
  SRMPC_REQUIRE_MALLOC_COUNTER();
  NarxPredictor p = MakePair();
  Eigen::VectorXd u(2), y(2), y1(2);
  u << 50, 0.3;
  y << 40, 2;
  p.ResetSteady(u, y);
  Eigen::MatrixXd U = Eigen::MatrixXd::Constant(8, 2, 0.0);
  U.col(0).setConstant(51);
  U.col(1).setConstant(0.31);
  Eigen::MatrixXd Y(8, 2), dYdU(16, 16);
  p.Reserve(8);
  const long before = g_allocations.load();
  bool ok = true;
  for (int r = 0; r < 50; ++r) {
    ok = p.Predict(U, &Y, &dYdU) && ok;
    ok = p.Predict(U, &Y, nullptr) && ok;
    ok = p.PredictOneStep(u, &y1) && ok;
    p.Push(u, y);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_TRUE(ok);
}

}  // namespace
}  // namespace srmpc::narx
