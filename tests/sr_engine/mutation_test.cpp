// The variation operators must always produce well-formed expressions with consistent
// lengths and constants, whatever tree they start from.
#include "mutation.h"

#include <gtest/gtest.h>

#include "srmpc/sr_engine/interpreter.h"

namespace srmpc::sr::internal {
namespace {

SearchOptions Opts() {
  SearchOptions o;
  o.unary_operators = {"sin", "exp", "square"};
  return o;
}

TEST(SrMutation, EveryMutationKeepsTreesWellFormed) {
  const SearchOptions o = Opts();
  const Grammar g(o, 3);
  Rng rng(7);
  for (int trial = 0; trial < 300; ++trial) {
    const Expression e = g.RandomTree(rng, 1 + rng.Int(8));
    std::string err;
    ASSERT_TRUE(IsWellFormed(e, 3, &err)) << err;
    for (int k = 0; k < static_cast<int>(MutationKind::kCount); ++k) {
      Expression out;
      if (!Mutate(static_cast<MutationKind>(k), e, g, o, 1.0, 30, rng, &out)) continue;
      ASSERT_TRUE(IsWellFormed(out, 3, &err))
          << "kind " << k << ": " << err << " from " << ToInfix(e);
    }
    Expression a, b;
    const Expression other = g.RandomTree(rng, 3);
    Crossover(e, other, rng, &a, &b);
    ASSERT_TRUE(IsWellFormed(a, 3, &err)) << err;
    ASSERT_TRUE(IsWellFormed(b, 3, &err)) << err;
    EXPECT_EQ(a.size() + b.size(), e.size() + other.size());  // subtrees are exchanged
  }
}

TEST(SrMutation, RotationAndSwapPreserveTheNodeMultiset) {
  const SearchOptions o = Opts();
  const Grammar g(o, 2);
  Rng rng(3);
  // (x0 + x1) * sin(x0): swap gives sin(x0) * (x0 + x1), same value.
  const Expression e = MakeBinary(Op::kMul, MakeBinary(Op::kAdd, MakeVariable(0), MakeVariable(1)),
                                  MakeUnary(Op::kSin, MakeVariable(0)));
  Expression s;
  ASSERT_TRUE(Mutate(MutationKind::kSwapOperands, e, g, o, 1.0, 30, rng, &s));
  const double x[2] = {0.4, 1.9};
  EXPECT_NEAR(EvaluateRow(s, x), EvaluateRow(e, x), 1e-15);
  Expression r;
  ASSERT_TRUE(Mutate(MutationKind::kRotateTree, e, g, o, 1.0, 30, rng, &r));
  EXPECT_EQ(r.size(), e.size());
  auto count = [](const Expression& t, Op op) {
    int c = 0;
    for (const Node& n : t.nodes) c += n.op == op;
    return c;
  };
  for (Op op : {Op::kMul, Op::kAdd, Op::kSin, Op::kVariable}) EXPECT_EQ(count(r, op), count(e, op));
  EXPECT_NE(r, e);
}

TEST(SrMutation, ConstraintsAreEnforced) {
  SearchOptions o = Opts();
  o.maxdepth = 3;
  o.constraints = {{"sin", {1}}};
  o.nested_constraints = {{"exp", {{"exp", 0}}}};
  std::string err;
  ASSERT_TRUE(o.IsValid(&err)) << err;
  const Grammar g(o, 2);
  const Expression sin_leaf = MakeUnary(Op::kSin, MakeVariable(0));
  const Expression sin_big =
      MakeUnary(Op::kSin, MakeBinary(Op::kAdd, MakeVariable(0), MakeVariable(1)));
  EXPECT_TRUE(g.Valid(sin_leaf, 30));
  EXPECT_FALSE(g.Valid(sin_big, 30));  // argument complexity 3 > 1
  EXPECT_FALSE(g.Valid(MakeUnary(Op::kExp, MakeUnary(Op::kExp, MakeVariable(0))), 30));
  EXPECT_TRUE(g.Valid(MakeUnary(Op::kExp, MakeUnary(Op::kSquare, MakeVariable(0))), 30));
  const Expression deep =
      MakeUnary(Op::kSquare, MakeUnary(Op::kSquare, MakeUnary(Op::kSquare, MakeVariable(0))));
  EXPECT_FALSE(g.Valid(deep, 30));                                                   // depth 4 > 3
  EXPECT_FALSE(g.Valid(MakeBinary(Op::kAdd, MakeVariable(0), MakeVariable(1)), 2));  // maxsize
}

}  // namespace
}  // namespace srmpc::sr::internal
