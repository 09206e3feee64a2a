#include "mutation.h"

#include <algorithm>
#include <cmath>

namespace srmpc::sr::internal {

namespace {

int RandomNodeWhere(const Expression& e, Rng& rng, bool (*pred)(const Expression&, int)) {
  int count = 0;
  for (int i = 0; i < e.size(); ++i) count += pred(e, i);
  if (count == 0) return -1;
  int pick = rng.Int(count);
  for (int i = 0; i < e.size(); ++i) {
    if (pred(e, i) && pick-- == 0) return i;
  }
  return -1;
}

bool IsLeaf(const Expression& e, int i) { return e.nodes[i].arity == 0; }
bool IsOperator(const Expression& e, int i) { return e.nodes[i].arity > 0; }
bool IsBinary(const Expression& e, int i) { return e.nodes[i].arity == 2; }
bool IsConstantNode(const Expression& e, int i) { return e.nodes[i].op == Op::kConstant; }
bool IsVariableNode(const Expression& e, int i) { return e.nodes[i].op == Op::kVariable; }
bool IsRotatable(const Expression& e, int i) {
  const Node& n = e.nodes[i];
  for (int k = 0; k < n.arity; ++k) {
    if (e.nodes[e.Child(i, k)].arity > 0) return true;
  }
  return false;
}

}  // namespace

Grammar::Grammar(const SearchOptions& o, int nf)
    : binary(o.BinaryOps()),
      unary(o.UnaryOps()),
      num_features(nf),
      weights(o.Weights()),
      maxdepth(o.maxdepth) {
  for (int i = 0; i < kNumOps; ++i) {
    unary_limit[i] = -1;
    binary_limit[i][0] = binary_limit[i][1] = -1;
  }
  for (const auto& [name, lim] : o.constraints) {
    const Op op = *ParseOperator(name);
    if (Arity(op) == 1) {
      unary_limit[static_cast<int>(op)] = lim[0];
    } else {
      binary_limit[static_cast<int>(op)][0] = lim[0];
      binary_limit[static_cast<int>(op)][1] = lim[1];
    }
    has_arg_limits = true;
  }
  for (const auto& [outer, inner] : o.nested_constraints) {
    for (const auto& [in, max] : inner)
      nested.push_back({*ParseOperator(outer), *ParseOperator(in), max});
  }
}

namespace {

// The constraints on the complexity of each operator's arguments (PySR `constraints`).
bool ArgumentsWithinLimits(const Grammar& g, const Expression& e) {
  for (int i = 0; i < e.size(); ++i) {
    const Node& n = e.nodes[i];
    const int op = static_cast<int>(n.op);
    if (n.arity == 1 && g.unary_limit[op] >= 0 &&
        Complexity(e, i - 1, g.weights) > g.unary_limit[op]) {
      return false;
    }
    if (n.arity != 2) continue;
    for (int k = 0; k < 2; ++k) {
      if (g.binary_limit[op][k] >= 0 &&
          Complexity(e, e.Child(i, k), g.weights) > g.binary_limit[op][k]) {
        return false;
      }
    }
  }
  return true;
}

// One nesting rule (PySR `nested_constraints`): below each `outer` node, at most `max` `inner`
// nodes on any path. count (e.size() entries, scratch) gets, per node, the most `inner` nodes
// on a path from it down to a leaf.
bool NestingWithinLimit(const Grammar::Nested& rule, const Expression& e, std::vector<int>* count) {
  for (int i = 0; i < e.size(); ++i) {
    const Node& n = e.nodes[i];
    int best = 0;
    for (int k = 0; k < n.arity; ++k) best = std::max(best, (*count)[e.Child(i, k)]);
    (*count)[i] = best + (n.op == rule.inner);
    if (n.op != rule.outer) continue;
    for (int k = 0; k < n.arity; ++k) {
      if ((*count)[e.Child(i, k)] > rule.max) return false;
    }
  }
  return true;
}

}  // namespace

bool Grammar::Valid(const Expression& e, int maxsize, int* complexity) const {
  const int cx = Complexity(e, weights);
  if (complexity) *complexity = cx;
  if (cx > maxsize) return false;
  if (maxdepth > 0 && Depth(e) > maxdepth) return false;
  if (has_arg_limits && !ArgumentsWithinLimits(*this, e)) return false;
  if (!nested.empty()) {
    std::vector<int> count(e.size());
    for (const Nested& rule : nested) {
      if (!NestingWithinLimit(rule, e, &count)) return false;
    }
  }
  return true;
}

Op Grammar::RandomOp(Rng& rng) const {
  const int nb = static_cast<int>(binary.size()), nu = static_cast<int>(unary.size());
  const int k = rng.Int(nb + nu);
  return k < nb ? binary[k] : unary[k - nb];
}

void Grammar::RandomLeaf(Rng& rng, ExpressionBuilder* b) const {
  if (rng.Uniform() < 0.5) {
    b->Constant(rng.Normal());
  } else {
    b->Variable(rng.Int(num_features));
  }
}

Expression Grammar::RandomTree(Rng& rng, int n_ops) const {
  ExpressionBuilder b;
  RandomLeaf(rng, &b);
  Expression e = b.Build();
  for (int k = 0; k < n_ops; ++k) {
    const int leaf = RandomNodeWhere(e, rng, IsLeaf);
    const Op op = RandomOp(rng);
    e = Rebuild(e, leaf, [&](ExpressionBuilder& out) {
      for (int a = 0; a < Arity(op); ++a) RandomLeaf(rng, &out);
      out.Operator(op);
    });
  }
  return e;
}

Expression Grammar::RandomTreeOfSize(Rng& rng, int target) const {
  ExpressionBuilder b;
  RandomLeaf(rng, &b);
  Expression e = b.Build();
  for (int guard = 0; guard < 4 * target && Complexity(e, weights) < target; ++guard) {
    const int leaf = RandomNodeWhere(e, rng, IsLeaf);
    const Op op = RandomOp(rng);
    Expression next = Rebuild(e, leaf, [&](ExpressionBuilder& out) {
      for (int a = 0; a < Arity(op); ++a) RandomLeaf(rng, &out);
      out.Operator(op);
    });
    if (Complexity(next, weights) > target) break;
    e = std::move(next);
  }
  return e;
}

MutationKind SampleMutation(const MutationWeights& mw, const Expression& e, int complexity,
                            int maxsize, const Grammar& g, Rng& rng) {
  double w[static_cast<int>(MutationKind::kCount)] = {
      mw.add_node,        mw.insert_node,     mw.delete_node,    mw.do_nothing,
      mw.mutate_constant, mw.mutate_operator, mw.mutate_feature, mw.swap_operands,
      mw.rotate_tree,     mw.randomize,       mw.simplify,       mw.optimize};
  auto zero = [&](MutationKind k) { w[static_cast<int>(k)] = 0; };
  const bool leaf = e.size() == 1;
  if (leaf) {
    zero(MutationKind::kMutateOperator);
    zero(MutationKind::kSwapOperands);
    zero(MutationKind::kDeleteNode);
    zero(MutationKind::kSimplify);
    zero(MutationKind::kRotateTree);
  }
  bool has_const = false, has_var = false, has_bin = false, rotatable = false;
  for (int i = 0; i < e.size(); ++i) {
    has_const |= e.nodes[i].op == Op::kConstant;
    has_var |= e.nodes[i].op == Op::kVariable;
    has_bin |= e.nodes[i].arity == 2;
    rotatable |= !leaf && IsRotatable(e, i);
  }
  if (!has_const) zero(MutationKind::kMutateConstant), zero(MutationKind::kOptimize);
  if (!has_var || g.num_features <= 1) zero(MutationKind::kMutateFeature);
  if (!has_bin) zero(MutationKind::kSwapOperands);
  if (!rotatable) zero(MutationKind::kRotateTree);
  if (complexity >= maxsize) zero(MutationKind::kAddNode), zero(MutationKind::kInsertNode);
  double total = 0;
  for (double v : w) total += v;
  if (!(total > 0)) return MutationKind::kDoNothing;
  double u = rng.Uniform() * total;
  for (int k = 0; k < static_cast<int>(MutationKind::kCount); ++k) {
    if (u < w[k]) return static_cast<MutationKind>(k);
    u -= w[k];
  }
  return MutationKind::kDoNothing;
}

namespace {

// Scales one constant by max_change^U (up or down with even odds), negating it sometimes.
bool MutateConstant(const Expression& e, const SearchOptions& o, double temperature, Rng& rng,
                    Expression* out) {
  const int i = RandomNodeWhere(e, rng, IsConstantNode);
  if (i < 0) return false;
  *out = e;
  double& v = out->constants[out->nodes[i].index];
  const double max_change = o.perturbation_factor * temperature + 1.0 + 0.1;
  const double factor = std::pow(max_change, rng.Uniform());
  if (rng.Uniform() < 0.5)
    v *= factor;
  else
    v /= factor;
  if (rng.Uniform() < o.probability_negate_constant) v = -v;
  return true;
}

// Replaces one operator by a random one of the same arity.
bool MutateOperator(const Expression& e, const Grammar& g, Rng& rng, Expression* out) {
  const int i = RandomNodeWhere(e, rng, IsOperator);
  if (i < 0) return false;
  const auto& pool = e.nodes[i].arity == 1 ? g.unary : g.binary;
  if (pool.empty()) return false;
  *out = e;
  out->nodes[i].op = pool[rng.Int(static_cast<int>(pool.size()))];
  return true;
}

// Points one variable at a different feature.
bool MutateFeature(const Expression& e, const Grammar& g, Rng& rng, Expression* out) {
  const int i = RandomNodeWhere(e, rng, IsVariableNode);
  if (i < 0 || g.num_features <= 1) return false;
  *out = e;
  int f = rng.Int(g.num_features - 1);
  if (f >= e.nodes[i].index) ++f;  // a different feature
  out->nodes[i].index = f;
  return true;
}

// Grows the tree by one operator: at a random leaf (append) or above the root (prepend).
bool AddNode(const Expression& e, const Grammar& g, Rng& rng, Expression* out) {
  const Op op = g.RandomOp(rng);
  if (rng.Uniform() < 0.5) {
    // Append: a random leaf becomes op(random leaves).
    const int leaf = RandomNodeWhere(e, rng, IsLeaf);
    *out = Rebuild(e, leaf, [&](ExpressionBuilder& b) {
      for (int a = 0; a < Arity(op); ++a) g.RandomLeaf(rng, &b);
      b.Operator(op);
    });
  } else {
    // Prepend: the whole tree becomes an argument of a new root.
    const bool left = rng.Uniform() < 0.5;
    ExpressionBuilder b;
    if (Arity(op) == 2 && !left) g.RandomLeaf(rng, &b);
    b.CopySubtree(e, e.size() - 1);
    if (Arity(op) == 2 && left) g.RandomLeaf(rng, &b);
    b.Operator(op);
    *out = b.Build();
  }
  return true;
}

// Inserts a random operator above a random node.
bool InsertNode(const Expression& e, const Grammar& g, Rng& rng, Expression* out) {
  const int i = rng.Int(e.size());
  const Op op = g.RandomOp(rng);
  const bool left = rng.Uniform() < 0.5;
  *out = Rebuild(e, i, [&](ExpressionBuilder& b) {
    if (Arity(op) == 2 && !left) g.RandomLeaf(rng, &b);
    b.CopySubtree(e, i);
    if (Arity(op) == 2 && left) g.RandomLeaf(rng, &b);
    b.Operator(op);
  });
  return true;
}

// Replaces a random node by one of its children (a leaf by a random leaf).
bool DeleteNode(const Expression& e, const Grammar& g, Rng& rng, Expression* out) {
  const int i = rng.Int(e.size());
  const Node& n = e.nodes[i];
  if (n.arity == 0) {
    *out = Rebuild(e, i, [&](ExpressionBuilder& b) { g.RandomLeaf(rng, &b); });
  } else {
    const int keep = e.Child(i, n.arity == 1 ? 0 : rng.Int(2));
    *out = Rebuild(e, i, [&](ExpressionBuilder& b) { b.CopySubtree(e, keep); });
  }
  return true;
}

// Swaps the operands of a random binary node.
bool SwapOperands(const Expression& e, Rng& rng, Expression* out) {
  const int i = RandomNodeWhere(e, rng, IsBinary);
  if (i < 0) return false;
  const int l = e.Child(i, 0), r = e.Child(i, 1);
  *out = Rebuild(e, i, [&](ExpressionBuilder& b) {
    b.CopySubtree(e, r);
    b.CopySubtree(e, l);
    b.Operator(e.nodes[i].op);
  });
  return true;
}

// Rotation at root R with operator child P at slot k: P's child at slot j takes P's place
// under R, and R (so modified) takes that child's place under P, so P becomes the root.
bool RotateTree(const Expression& e, Rng& rng, Expression* out) {
  const int r = RandomNodeWhere(e, rng, IsRotatable);
  if (r < 0) return false;
  const Node& rn = e.nodes[r];
  std::vector<int> slots;
  for (int k = 0; k < rn.arity; ++k) {
    if (e.nodes[e.Child(r, k)].arity > 0) slots.push_back(k);
  }
  const int k = slots[rng.Int(static_cast<int>(slots.size()))];
  const int p = e.Child(r, k);
  const Node& pn = e.nodes[p];
  const int j = rng.Int(pn.arity);
  const int g_child = e.Child(p, j);
  *out = Rebuild(e, r, [&](ExpressionBuilder& b) {
    for (int pj = 0; pj < pn.arity; ++pj) {
      if (pj != j) {
        b.CopySubtree(e, e.Child(p, pj));
        continue;
      }
      for (int rk = 0; rk < rn.arity; ++rk) {
        b.CopySubtree(e, rk == k ? g_child : e.Child(r, rk));
      }
      b.Operator(rn.op);
    }
    b.Operator(pn.op);
  });
  return true;
}

}  // namespace

bool Mutate(MutationKind kind, const Expression& e, const Grammar& g, const SearchOptions& o,
            double temperature, int maxsize, Rng& rng, Expression* out) {
  switch (kind) {
    case MutationKind::kMutateConstant:
      return MutateConstant(e, o, temperature, rng, out);
    case MutationKind::kMutateOperator:
      return MutateOperator(e, g, rng, out);
    case MutationKind::kMutateFeature:
      return MutateFeature(e, g, rng, out);
    case MutationKind::kAddNode:
      return AddNode(e, g, rng, out);
    case MutationKind::kInsertNode:
      return InsertNode(e, g, rng, out);
    case MutationKind::kDeleteNode:
      return DeleteNode(e, g, rng, out);
    case MutationKind::kSwapOperands:
      return SwapOperands(e, rng, out);
    case MutationKind::kRotateTree:
      return RotateTree(e, rng, out);
    case MutationKind::kRandomize:
      *out = g.RandomTreeOfSize(rng, 1 + rng.Int(std::max(1, maxsize)));
      return true;
    default:
      return false;
  }
}

bool ValidTemplate(const std::vector<Grammar>& grammars, const TemplateParts& p, int maxsize,
                   int* complexity) {
  int total = 0;
  for (std::size_t k = 0; k < p.subs.size(); ++k) {
    int cx = 0;
    if (!grammars[k].Valid(p.subs[k], maxsize, &cx)) return false;
    total += cx;
  }
  if (complexity) *complexity = total;
  return total <= maxsize;
}

void Crossover(const Expression& a, const Expression& b, Rng& rng, Expression* out_a,
               Expression* out_b) {
  const int i = rng.Int(a.size());
  const int j = rng.Int(b.size());
  *out_a = ReplaceSubtree(a, i, b, j);
  *out_b = ReplaceSubtree(b, j, a, i);
}

}  // namespace srmpc::sr::internal
