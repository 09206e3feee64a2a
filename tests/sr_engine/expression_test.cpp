#include "srmpc/sr_engine/expression.h"

#include <gtest/gtest.h>

#include "srmpc/sr_engine/interpreter.h"

namespace srmpc::sr {
namespace {

// 2.5 * (x0 * x1)
Expression Product() {
  ExpressionBuilder b;
  b.Constant(2.5);
  b.Variable(0);
  b.Variable(1);
  b.Operator(Op::kMul);
  b.Operator(Op::kMul);
  return b.Build();
}

TEST(SrExpression, BuilderComputesLengthsAndChildren) {
  const Expression e = Product();
  ASSERT_EQ(e.size(), 5);
  EXPECT_EQ(e.nodes[4].length, 5);
  EXPECT_EQ(e.nodes[3].length, 3);
  EXPECT_EQ(e.Child(4, 1), 3);
  EXPECT_EQ(e.Child(4, 0), 0);
  EXPECT_EQ(e.Child(3, 0), 1);
  EXPECT_EQ(e.Child(3, 1), 2);
  std::string err;
  EXPECT_TRUE(IsWellFormed(e, 2, &err)) << err;
  EXPECT_EQ(Depth(e), 3);
  EXPECT_EQ(StackDepth(e), 3);
  EXPECT_EQ(NumConstants(e), 1);
}

TEST(SrExpression, ComplexityUsesWeights) {
  const Expression e = Product();
  ComplexityWeights w;
  EXPECT_EQ(Complexity(e, w), 5);
  w.op[static_cast<int>(Op::kMul)] = 2.0;
  w.constant = 0.5;
  EXPECT_EQ(Complexity(e, w), 7);  // 0.5 + 1 + 1 + 2 + 2 = 6.5 -> 7
}

TEST(SrExpression, IsWellFormedRejectsBrokenArrays) {
  Expression e = Product();
  std::string err;
  EXPECT_FALSE(IsWellFormed(e, 1, &err));  // feature 1 out of range
  EXPECT_NE(err.find("feature index"), std::string::npos);
  Expression bad = e;
  bad.nodes[4].length = 4;
  EXPECT_FALSE(IsWellFormed(bad, 2, &err));
  bad = e;
  bad.nodes.pop_back();  // two roots
  EXPECT_FALSE(IsWellFormed(bad, 2, &err));
  bad = e;
  bad.nodes[0].index = 3;
  EXPECT_FALSE(IsWellFormed(bad, 2, &err));
}

TEST(SrExpression, ReplaceSubtreeKeepsConstantsInLeafOrder) {
  const Expression e = Product();
  // Replace x0 * x1 by (x1 + 7).
  const Expression rep = MakeBinary(Op::kAdd, MakeVariable(1), MakeConstant(7.0));
  const Expression r = ReplaceSubtree(e, 3, rep, rep.size() - 1);
  std::string err;
  ASSERT_TRUE(IsWellFormed(r, 2, &err)) << err;
  ASSERT_EQ(r.constants.size(), 2u);
  EXPECT_EQ(r.constants[0], 2.5);
  EXPECT_EQ(r.constants[1], 7.0);
  const double x[2] = {3.0, 4.0};
  EXPECT_DOUBLE_EQ(EvaluateRow(r, x), 2.5 * (4.0 + 7.0));
  const Expression sub = Subtree(r, 3);
  EXPECT_DOUBLE_EQ(EvaluateRow(sub, x), 11.0);
}

TEST(SrExpression, InfixAndLatex) {
  const Expression e = Product();
  // The right operand keeps its parentheses: the printed form must parse back to this very tree.
  EXPECT_EQ(ToInfix(e), "2.5 * (x0 * x1)");
  EXPECT_EQ(ToInfix(e, {"a", "b"}), "2.5 * (a * b)");
  const Expression d = MakeBinary(Op::kSub, MakeVariable(0),
                                  MakeBinary(Op::kSub, MakeVariable(1), MakeConstant(-1.0)));
  EXPECT_EQ(ToInfix(d), "x0 - (x1 - (-1))");
  const Expression s = MakeUnary(Op::kSin, MakeBinary(Op::kDiv, MakeVariable(0), MakeVariable(1)));
  EXPECT_EQ(ToInfix(s), "sin(x0 / x1)");
  EXPECT_EQ(ToLatex(s), "\\sin\\left(\\frac{x_{0}}{x_{1}}\\right)");
  EXPECT_EQ(ToLatex(MakeUnary(Op::kSquare, MakeVariable(0)), {"H_t1"}), "H_{t1}^{2}");
}

TEST(SrExpression, FormatNumberRoundTrips) {
  for (double v : {0.1, 1.0 / 3.0, 2.5, -1e-300, 6.02214076e23, 123456789.125}) {
    EXPECT_EQ(std::stod(FormatNumber(v)), v);
  }
  EXPECT_EQ(FormatNumber(2.5), "2.5");
}

}  // namespace
}  // namespace srmpc::sr
