#include "srmpc/sr_engine/interpreter.h"

#include <cmath>
#include <cstring>
#include <iterator>

#include <gtest/gtest.h>

#include "srmpc/common/random.h"
#include "srmpc/sr_engine/dataset.h"

namespace srmpc::sr {
namespace {

Expression V(int f) { return MakeVariable(f); }
Expression C(double c) { return MakeConstant(c); }
Expression U(Op op, const Expression& a) { return MakeUnary(op, a); }
Expression B(Op op, const Expression& a, const Expression& b) { return MakeBinary(op, a, b); }

// exp(sin(x0) * 0.5) + x1^2 / (1.5 + cos(x2)) - tanh(x0 * x2) + sqrt(abs(x1))
Expression Mixed() {
  return B(Op::kAdd,
           B(Op::kSub,
             B(Op::kAdd, U(Op::kExp, B(Op::kMul, U(Op::kSin, V(0)), C(0.5))),
               B(Op::kDiv, U(Op::kSquare, V(1)), B(Op::kAdd, C(1.5), U(Op::kCos, V(2))))),
             U(Op::kTanh, B(Op::kMul, V(0), V(2)))),
           U(Op::kSqrt, U(Op::kAbs, V(1))));
}

double MixedDirect(double x0, double x1, double x2) {
  return std::exp(std::sin(x0) * 0.5) + x1 * x1 / (1.5 + std::cos(x2)) - std::tanh(x0 * x2) +
         std::sqrt(std::abs(x1));
}

Dataset RandomData(int rows, int features, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<std::vector<double>> cols(features, std::vector<double>(rows));
  for (auto& c : cols) {
    for (double& v : c) v = 4 * rng.Uniform() - 2;
  }
  return MakeDataset(cols, std::vector<double>(rows, 0.0));
}

TEST(SrInterpreter, BatchMatchesDirectEvaluationAcrossBlocks) {
  // 700 rows = two full blocks and a partial one.
  const Dataset d = RandomData(700, 3, 1);
  const Expression e = Mixed();
  std::vector<double> out;
  ASSERT_TRUE(Evaluate(e, d.view(), &out));
  for (int i = 0; i < d.rows; ++i) {
    const auto r = d.Row(i);
    EXPECT_NEAR(out[i], MixedDirect(r[0], r[1], r[2]), 1e-13 * (1 + std::abs(out[i])));
    EXPECT_NEAR(EvaluateRow(e, r.data()), out[i],
                1e-14 * (1 + std::abs(out[i])));  // batch uses fast sin/cos
  }
}

TEST(SrInterpreter, EveryOperatorMatchesLibm) {
  const double a = 0.7, b = 1.3;
  const double x[2] = {a, b};
  struct Case {
    Op op;
    double expect;
  };
  const Case unary[] = {{Op::kNeg, -a},
                        {Op::kSin, std::sin(a)},
                        {Op::kCos, std::cos(a)},
                        {Op::kTan, std::tan(a)},
                        {Op::kSinh, std::sinh(a)},
                        {Op::kCosh, std::cosh(a)},
                        {Op::kTanh, std::tanh(a)},
                        {Op::kExp, std::exp(a)},
                        {Op::kLog, std::log(a)},
                        {Op::kSqrt, std::sqrt(a)},
                        {Op::kAbs, a},
                        {Op::kInv, 1 / a},
                        {Op::kSquare, a * a},
                        {Op::kCube, a * a * a},
                        {Op::kQuart, a * a * a * a},
                        {Op::kSign, 1.0}};
  for (const auto& c : unary) {
    EXPECT_NEAR(EvaluateRow(U(c.op, V(0)), x), c.expect, 1e-15) << Name(c.op);
  }
  const Case binary[] = {{Op::kAdd, a + b},
                         {Op::kSub, a - b},
                         {Op::kMul, a * b},
                         {Op::kDiv, a / b},
                         {Op::kPow, std::pow(a, b)}};
  for (const auto& c : binary) {
    EXPECT_NEAR(EvaluateRow(B(c.op, V(0), V(1)), x), c.expect, 1e-15) << Name(c.op);
  }
  const double neg[1] = {-2.0};
  EXPECT_EQ(EvaluateRow(U(Op::kSign, V(0)), neg), -1.0);
}

TEST(SrInterpreter, NonFiniteValuesFailTheBatchAndGiveInfiniteLoss) {
  const Dataset d = RandomData(300, 1, 2);  // values in [-2, 2]: log of negatives is NaN
  std::vector<double> out;
  EXPECT_FALSE(Evaluate(U(Op::kLog, V(0)), d.view(), &out));
  // Not protected: 1/(x-x) is Inf even though a later exp(-inf) would hide it.
  const Expression hidden = U(Op::kExp, U(Op::kNeg, U(Op::kInv, B(Op::kSub, V(0), V(0)))));
  EXPECT_FALSE(Evaluate(hidden, d.view(), &out));
  BatchScratch<double> s;
  EXPECT_TRUE(std::isinf(MeanSquaredError(hidden, d.view(), d.y.data(), &s, &out)));
  EXPECT_TRUE(Evaluate(U(Op::kLog, U(Op::kSquare, V(0))), d.view(), &out));
  // A constant-only expression with a non-finite value fails too.
  EXPECT_FALSE(Evaluate(C(std::numeric_limits<double>::infinity()), d.view(), &out));
}

TEST(SrInterpreter, JetGradientMatchesFiniteDifferences) {
  const Expression e = Mixed();
  const double x[3] = {0.3, -1.1, 0.8};
  double grad[3];
  const double v = ValueAndGradient(e, x, 3, grad);
  EXPECT_NEAR(v, MixedDirect(x[0], x[1], x[2]), 1e-14);
  for (int f = 0; f < 3; ++f) {
    const double h = 1e-6;
    double xp[3] = {x[0], x[1], x[2]}, xm[3] = {x[0], x[1], x[2]};
    xp[f] += h;
    xm[f] -= h;
    const double fd =
        (MixedDirect(xp[0], xp[1], xp[2]) - MixedDirect(xm[0], xm[1], xm[2])) / (2 * h);
    EXPECT_NEAR(grad[f], fd, 1e-7) << "feature " << f;
  }
}

TEST(SrInterpreter, GradientWithManyFeaturesUsesSeveralChunks) {
  // f = sum_k (k+1) * x_k^2 over 19 features: df/dx_k = 2 (k+1) x_k.
  Expression e = B(Op::kMul, C(1.0), U(Op::kSquare, V(0)));
  for (int k = 1; k < 19; ++k) e = B(Op::kAdd, e, B(Op::kMul, C(k + 1.0), U(Op::kSquare, V(k))));
  std::vector<double> x(19), g(19);
  for (int k = 0; k < 19; ++k) x[k] = 0.1 * k - 0.5;
  ValueAndGradient(e, x.data(), 19, g.data());
  for (int k = 0; k < 19; ++k) EXPECT_NEAR(g[k], 2 * (k + 1) * x[k], 1e-12);
}

TEST(SrInterpreter, BatchedJetsGiveConstantDerivatives) {
  // d/dc [c0 * sin(c1 * x0)] = [sin(c1 x0), c0 x0 cos(c1 x0)].
  const Expression e = B(Op::kMul, C(1.7), U(Op::kSin, B(Op::kMul, C(0.9), V(0))));
  const Dataset d = RandomData(300, 1, 3);
  using J = ceres::Jet<double, 2>;
  J c[2] = {J(1.7, 0), J(0.9, 1)};
  std::vector<J> out(d.rows);
  BatchScratch<J> s;
  ASSERT_TRUE(EvaluateBatch<J>(e, d.view(), c, out.data(), &s));
  for (int i = 0; i < d.rows; ++i) {
    const double x0 = d.x[i];
    EXPECT_NEAR(out[i].v[0], std::sin(0.9 * x0), 1e-14);
    EXPECT_NEAR(out[i].v[1], 1.7 * x0 * std::cos(0.9 * x0), 1e-14);
  }
}

}  // namespace
}  // namespace srmpc::sr

namespace srmpc::sr {
namespace {

// The interpreter uses the fast kernels: its values agree with the libm-based single-row path.
TEST(SrInterpreter, BatchTranscendentalsAgreeWithRowPath) {
  ExpressionBuilder b;
  // log(exp(sin(x0)) + cos(x0) * x0 * x0) over x0 in [-30, 30]: every fast kernel, and log of
  // negative values on part of the range (those rows make the batch non-finite, so the test
  // compares only finite ones row by row).
  b.Variable(0);
  b.Operator(Op::kSin);
  b.Operator(Op::kExp);
  b.Variable(0);
  b.Operator(Op::kCos);
  b.Variable(0);
  b.Operator(Op::kMul);
  b.Variable(0);
  b.Operator(Op::kMul);
  b.Operator(Op::kAdd);
  b.Operator(Op::kLog);
  const Expression e = b.Build();
  std::vector<double> col;
  for (int i = 0; i < 1000; ++i) col.push_back(-30.0 + 60.0 * i / 999.0);
  int finite_rows = 0;
  for (double x0 : col) {
    const DataView one{&x0, 1, 1, 1};
    std::vector<double> out;
    const double row = EvaluateRow(e, &x0);
    const bool ok = Evaluate(e, one, &out);
    ASSERT_EQ(ok, std::isfinite(row)) << x0;
    if (!ok) continue;
    ++finite_rows;
    EXPECT_NEAR(out[0], row, 1e-14 * std::max(1.0, std::abs(row))) << x0;
  }
  EXPECT_GT(finite_rows, 300);
  EXPECT_LT(finite_rows, 1000);
}

}  // namespace
}  // namespace srmpc::sr

namespace srmpc::sr {
namespace {

// A random tree of depth <= `depth` over the operators that do not use the vectorised kernels
// (those agree with libm to rounding only, BatchTranscendentalsAgreeWithRowPath).
Expression RandomExactExpression(Rng* rng, int depth, int features) {
  static const Op kUnary[] = {Op::kNeg, Op::kTan, Op::kSinh,   Op::kCosh, Op::kTanh,  Op::kSqrt,
                              Op::kAbs, Op::kInv, Op::kSquare, Op::kCube, Op::kQuart, Op::kSign};
  static const Op kBinary[] = {Op::kAdd, Op::kSub, Op::kMul, Op::kDiv, Op::kPow};
  const double u = rng->Uniform();
  if (depth == 0 || u < 0.2) {
    return rng->Uniform() < 0.6 ? V(rng->Int(features)) : C(4 * rng->Uniform() - 2);
  }
  if (u < 0.5) {
    return U(kUnary[rng->Int(static_cast<int>(std::size(kUnary)))],
             RandomExactExpression(rng, depth - 1, features));
  }
  const Op op = kBinary[rng->Int(static_cast<int>(std::size(kBinary)))];
  Expression a = RandomExactExpression(rng, depth - 1, features);
  return B(op, a, RandomExactExpression(rng, depth - 1, features));
}

// The batched interpreter (blocks, leaves consumed by the next operator, the finiteness checks)
// and the one-row interpreter are two implementations of the same IEEE operations: where the
// batch succeeds, every row is bit for bit the row path's value; where the row path gives a
// non-finite value, the batch fails.
TEST(SrInterpreter, BatchIsBitIdenticalToRowPathOnRandomExpressions) {
  const Dataset d = RandomData(600, 3, 7);  // two full blocks and a partial one
  Rng rng(11);
  int compared = 0, failed = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const Expression e = RandomExactExpression(&rng, 5, 3);
    std::vector<double> out;
    const bool ok = Evaluate(e, d.view(), &out);
    bool all_rows_finite = true;
    for (int i = 0; i < d.rows; ++i) {
      const double row = EvaluateRow(e, d.Row(i).data());
      all_rows_finite &= std::isfinite(row);
      if (ok) {
        ASSERT_EQ(std::memcmp(&row, &out[i], sizeof row), 0)
            << ToInfix(e) << " row " << i << ": " << row << " vs " << out[i];
      }
    }
    if (!all_rows_finite) {
      EXPECT_FALSE(ok) << ToInfix(e);
    }
    ok ? ++compared : ++failed;
  }
  // Both outcomes are exercised.
  EXPECT_GT(compared, 100);
  EXPECT_GT(failed, 10);
}

}  // namespace
}  // namespace srmpc::sr
