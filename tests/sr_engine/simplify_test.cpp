#include "srmpc/sr_engine/simplify.h"

#include <cmath>

#include <gtest/gtest.h>

#include "srmpc/sr_engine/interpreter.h"

namespace srmpc::sr {
namespace {

Expression V(int f) { return MakeVariable(f); }
Expression C(double c) { return MakeConstant(c); }
Expression B(Op op, const Expression& a, const Expression& b) { return MakeBinary(op, a, b); }
Expression U(Op op, const Expression& a) { return MakeUnary(op, a); }

// Simplification must not change values (checked on a grid) and must not grow the tree.
void ExpectEquivalent(const Expression& a, const Expression& b) {
  for (double x0 = -2.0; x0 <= 2.0; x0 += 0.37) {
    for (double x1 = -1.5; x1 <= 1.5; x1 += 0.41) {
      const double x[2] = {x0, x1};
      EXPECT_NEAR(EvaluateRow(a, x), EvaluateRow(b, x), 1e-12 * (1 + std::abs(EvaluateRow(a, x))));
    }
  }
}

TEST(SrSimplify, FoldsConstantSubtrees) {
  const Expression e =
      B(Op::kMul, B(Op::kAdd, C(2.0), U(Op::kCos, C(0.0))), V(0));  // (2 + cos 0) * x0
  const Expression s = Simplify(e);
  EXPECT_EQ(s.size(), 3);
  ASSERT_EQ(s.constants.size(), 1u);
  EXPECT_EQ(s.constants[0], 3.0);
  ExpectEquivalent(e, s);
}

TEST(SrSimplify, RemovesIdentities) {
  const Expression cases[] = {B(Op::kAdd, V(0), C(0.0)),      B(Op::kMul, C(1.0), V(0)),
                              B(Op::kDiv, V(0), C(1.0)),      B(Op::kSub, V(0), C(0.0)),
                              U(Op::kNeg, U(Op::kNeg, V(0))), B(Op::kPow, V(0), C(1.0))};
  for (const Expression& e : cases) {
    const Expression s = Simplify(e);
    EXPECT_EQ(s, V(0)) << ToInfix(e) << " -> " << ToInfix(s);
  }
  EXPECT_EQ(Simplify(B(Op::kSub, U(Op::kSin, V(1)), U(Op::kSin, V(1)))), C(0.0));
  EXPECT_EQ(Simplify(B(Op::kDiv, V(1), V(1))), C(1.0));
}

TEST(SrSimplify, CombinesConstantChains) {
  const Expression e = B(Op::kAdd, C(1.5), B(Op::kAdd, V(0), C(2.0)));  // 1.5 + (x0 + 2)
  const Expression s = Simplify(e);
  EXPECT_EQ(s.size(), 3);
  ExpectEquivalent(e, s);
  const Expression m = B(Op::kMul, B(Op::kMul, C(2.0), V(1)), C(3.0));  // (2 x1) 3
  EXPECT_EQ(Simplify(m).size(), 3);
  ExpectEquivalent(m, Simplify(m));
  const Expression d = B(Op::kSub, B(Op::kAdd, V(0), C(5.0)), C(2.0));  // (x0 + 5) - 2
  EXPECT_EQ(Simplify(d).size(), 3);
  ExpectEquivalent(d, Simplify(d));
  const Expression q = B(Op::kDiv, B(Op::kMul, C(6.0), V(0)), C(4.0));  // 6 x0 / 4
  EXPECT_EQ(Simplify(q).size(), 3);
  ExpectEquivalent(q, Simplify(q));
}

TEST(SrSimplify, KeepsNonFiniteFolds) {
  const Expression e = B(Op::kAdd, V(0), U(Op::kLog, C(-1.0)));  // x0 + log(-1): stays invalid
  const Expression s = Simplify(e);
  EXPECT_EQ(s, e);
  const double x[1] = {1.0};
  EXPECT_TRUE(std::isnan(EvaluateRow(s, x)));
}

}  // namespace
}  // namespace srmpc::sr

namespace srmpc::sr {
namespace {

// Commutative operands compare equal (x0*x1 - x1*x0 = 0, (x0+x1)/(x1+x0) = 1), and
// log(exp(a)) = a; exp(log(a)) stays (undefined for a <= 0).
TEST(SrSimplify, CommutedOperandsAndLogOfExp) {
  const Expression x0 = MakeVariable(0), x1 = MakeVariable(1);
  const Expression zero =
      Simplify(MakeBinary(Op::kSub, MakeBinary(Op::kMul, x0, x1), MakeBinary(Op::kMul, x1, x0)));
  ASSERT_EQ(zero.size(), 1);
  EXPECT_EQ(zero.nodes[0].op, Op::kConstant);
  EXPECT_EQ(zero.constants[0], 0.0);
  const Expression one =
      Simplify(MakeBinary(Op::kDiv, MakeBinary(Op::kAdd, x0, x1), MakeBinary(Op::kAdd, x1, x0)));
  ASSERT_EQ(one.size(), 1);
  EXPECT_EQ(one.constants[0], 1.0);
  // Not commutative: x0 - x1 - (x1 - x0) must stay.
  const Expression keep =
      Simplify(MakeBinary(Op::kSub, MakeBinary(Op::kSub, x0, x1), MakeBinary(Op::kSub, x1, x0)));
  EXPECT_GT(keep.size(), 1);
  const Expression le = MakeUnary(Op::kLog, MakeUnary(Op::kExp, MakeBinary(Op::kMul, x0, x1)));
  const Expression s = Simplify(le);
  EXPECT_EQ(s.size(), 3);
  for (double a : {-1.7, 0.3, 2.2}) {
    for (double b : {-0.4, 1.1}) {
      const double x[2] = {a, b};
      EXPECT_NEAR(EvaluateRow(s, x), EvaluateRow(le, x), 1e-14);
    }
  }
  const Expression el = MakeUnary(Op::kExp, MakeUnary(Op::kLog, x0));
  EXPECT_EQ(Simplify(el).size(), 3);
}

}  // namespace
}  // namespace srmpc::sr
