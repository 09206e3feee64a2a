#include "srmpc/sr_engine/constant_fitter.h"

#include <cmath>

#include <gtest/gtest.h>

#include "srmpc/common/error.h"
#include "srmpc/sr_engine/dataset.h"

namespace srmpc::sr {
namespace {

Expression V(int f) { return MakeVariable(f); }
Expression C(double c) { return MakeConstant(c); }
Expression B(Op op, const Expression& a, const Expression& b) { return MakeBinary(op, a, b); }
Expression U(Op op, const Expression& a) { return MakeUnary(op, a); }

// y = a * exp(b * x0) + c * sin(x1 + d) with a, b, c, d = 1.7, -0.45, 2.3, 0.6.
struct Problem {
  Dataset data;
  Expression structure;
  double truth[4] = {1.7, -0.45, 2.3, 0.6};

  explicit Problem(int rows) {
    std::vector<double> x0(rows), x1(rows), y(rows);
    for (int i = 0; i < rows; ++i) {
      x0[i] = -2.0 + 4.0 * i / (rows - 1);
      x1[i] = std::cos(3.1 * i);
      y[i] = truth[0] * std::exp(truth[1] * x0[i]) + truth[2] * std::sin(x1[i] + truth[3]);
    }
    data = MakeDataset({x0, x1}, y);
    structure = B(Op::kAdd, B(Op::kMul, C(1.0), U(Op::kExp, B(Op::kMul, C(0.1), V(0)))),
                  B(Op::kMul, C(1.0), U(Op::kSin, B(Op::kAdd, V(1), C(0.0)))));
  }
};

TEST(SrConstantFitter, TinySolverRecoversConstantsTo1e8) {
  Problem p(200);
  Expression e = p.structure;
  ConstantFitOptions o;
  o.max_iterations = 100;
  o.restarts = 0;
  const FitSummary s = FitConstants(p.data.view(), p.data.y.data(), o, nullptr, &e);
  EXPECT_EQ(s.status, FitStatus::kImproved) << s.message;
  ASSERT_EQ(e.constants.size(), 4u);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(e.constants[k], p.truth[k], 1e-8) << "constant " << k;
  EXPECT_LT(s.final_loss, 1e-20);
  EXPECT_GT(s.initial_loss, 0.1);
}

TEST(SrConstantFitter, CeresProblemRefitRecoversConstantsTo1e8) {
  Problem p(300);  // two interpreter blocks plus a partial one
  Expression e = p.structure;
  ConstantRefitOptions o;
  o.max_iterations = 200;
  const FitSummary s = RefitConstants(p.data.view(), p.data.y.data(), o, &e);
  EXPECT_EQ(s.status, FitStatus::kImproved) << s.message;
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(e.constants[k], p.truth[k], 1e-8) << "constant " << k;
}

TEST(SrConstantFitter, ManyConstantsUseSeveralJetPasses) {
  // y = sum_k c_k x0^k, k = 0..9, a linear least-squares problem with 10 constants.
  const int rows = 120;
  std::vector<double> x(rows), y(rows);
  const double c[10] = {0.5, -1.0, 0.25, 2.0, -0.75, 0.1, 0.3, -0.2, 0.05, 0.01};
  for (int i = 0; i < rows; ++i) {
    x[i] = -1.0 + 2.0 * i / (rows - 1);
    double p = 1, v = 0;
    for (int k = 0; k < 10; ++k, p *= x[i]) v += c[k] * p;
    y[i] = v;
  }
  const Dataset d = MakeDataset({x}, y);
  Expression e = C(0.0);
  Expression pw = C(1.0);
  for (int k = 1; k < 10; ++k) {
    Expression mon = V(0);
    for (int j = 1; j < k; ++j) mon = B(Op::kMul, mon, V(0));
    e = B(Op::kAdd, e, B(Op::kMul, C(0.0), mon));
  }
  ConstantFitOptions o;
  o.max_iterations = 50;
  o.restarts = 0;
  FitConstants(d.view(), d.y.data(), o, nullptr, &e);
  for (int k = 0; k < 10; ++k) EXPECT_NEAR(e.constants[k], c[k], 1e-7) << k;
}

TEST(SrConstantFitter, NoConstantsAndInvalidStart) {
  Problem p(50);
  Expression none = B(Op::kAdd, V(0), V(1));
  ConstantFitOptions o;
  EXPECT_EQ(FitConstants(p.data.view(), p.data.y.data(), o, nullptr, &none).status,
            FitStatus::kNoConstants);
  // log(c * x0) with c = 1 is NaN for x0 < 0; every start stays invalid.
  Expression bad = U(Op::kLog, B(Op::kMul, C(1.0), V(0)));
  Rng rng(1);
  const FitSummary s = FitConstants(p.data.view(), p.data.y.data(), o, &rng, &bad);
  EXPECT_EQ(s.status, FitStatus::kFailed);
  EXPECT_EQ(bad.constants[0], 1.0);  // unchanged
  std::string err;
  ConstantFitOptions wrong;
  wrong.max_iterations = 0;
  EXPECT_FALSE(wrong.IsValid(&err));
}

TEST(SrConstantFitter, NumFittedLeavesTheLaterConstantsAlone) {
  // Only the first constant (a) is free; b, c, d stay where they are, for both fitters.
  Problem p(200);
  for (bool refit : {false, true}) {
    Expression e = p.structure;
    const std::vector<double> before = e.constants;
    FitSummary s;
    if (refit) {
      ConstantRefitOptions o;
      o.num_fitted = 1;
      s = RefitConstants(p.data.view(), p.data.y.data(), o, &e);
    } else {
      ConstantFitOptions o;
      o.restarts = 0;
      o.num_fitted = 1;
      s = FitConstants(p.data.view(), p.data.y.data(), o, nullptr, &e);
    }
    EXPECT_EQ(s.status, FitStatus::kImproved) << (refit ? "refit: " : "fit: ") << s.message;
    EXPECT_NE(e.constants[0], before[0]);
    for (std::size_t k = 1; k < before.size(); ++k) EXPECT_EQ(e.constants[k], before[k]) << k;
  }
}

TEST(SrConstantFitter, InvalidOptionsThrowAndLeaveTheExpression) {
  Problem p(20);
  Expression e = p.structure;
  const std::vector<double> before = e.constants;
  ConstantRefitOptions refit;
  refit.max_iterations = 0;
  std::string err;
  EXPECT_FALSE(refit.IsValid(&err));
  EXPECT_NE(err.find("constant_refit.max_iterations"), std::string::npos) << err;
  EXPECT_THROW(RefitConstants(p.data.view(), p.data.y.data(), refit, &e), srmpc::Error);
  refit = ConstantRefitOptions();
  refit.max_seconds = -1;
  EXPECT_THROW(RefitConstants(p.data.view(), p.data.y.data(), refit, &e), srmpc::Error);
  ConstantFitOptions fit;
  fit.num_fitted = -2;
  EXPECT_FALSE(fit.IsValid(&err));
  EXPECT_NE(err.find("constant_fit.num_fitted"), std::string::npos) << err;
  EXPECT_THROW(FitConstants(p.data.view(), p.data.y.data(), fit, nullptr, &e), srmpc::Error);
  EXPECT_EQ(e.constants, before);
}

}  // namespace
}  // namespace srmpc::sr
