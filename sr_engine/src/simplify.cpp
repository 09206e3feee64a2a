#include "srmpc/sr_engine/simplify.h"

#include <cmath>
#include <vector>

#include "srmpc/sr_engine/operator_semantics.h"

namespace srmpc::sr {

namespace {

struct TNode {
  Op op;
  int index = -1;      // feature for kVariable
  double value = 0.0;  // kConstant
  int kid[2] = {-1, -1};
};

class Simplifier {
 public:
  explicit Simplifier(const Expression& e) {
    std::vector<int> stack;
    for (const Node& n : e.nodes) {
      TNode t{n.op};
      if (n.op == Op::kConstant) t.value = e.constants[n.index];
      if (n.op == Op::kVariable) t.index = n.index;
      for (int k = n.arity - 1; k >= 0; --k) {
        t.kid[k] = stack.back();
        stack.pop_back();
      }
      nodes_.push_back(t);
      stack.push_back(static_cast<int>(nodes_.size()) - 1);
    }
    root_ = stack.back();
  }

  Expression Run() {
    const int r = Simp(root_);
    ExpressionBuilder b;
    Emit(r, &b);
    return b.Build();
  }

 private:
  bool IsConst(int i) const { return nodes_[i].op == Op::kConstant; }
  bool IsConstValue(int i, double v) const { return IsConst(i) && nodes_[i].value == v; }
  int NewConst(double v) {
    TNode t{Op::kConstant};
    t.value = v;
    nodes_.push_back(t);
    return static_cast<int>(nodes_.size()) - 1;
  }
  int NewOp(Op op, int a, int b) {
    TNode t{op};
    t.kid[0] = a;
    t.kid[1] = b;
    nodes_.push_back(t);
    return static_cast<int>(nodes_.size()) - 1;
  }
  bool Same(int a, int b) const {
    const TNode &x = nodes_[a], &y = nodes_[b];
    if (x.op != y.op) return false;
    if (x.op == Op::kConstant) return x.value == y.value;
    if (x.op == Op::kVariable) return x.index == y.index;
    bool in_order = true;
    for (int k = 0; k < Arity(x.op); ++k) {
      if (!Same(x.kid[k], y.kid[k])) {
        in_order = false;
        break;
      }
    }
    if (in_order) return true;
    // + and * commute: x*y - y*x is 0 too.
    return (x.op == Op::kAdd || x.op == Op::kMul) && Same(x.kid[0], y.kid[1]) &&
           Same(x.kid[1], y.kid[0]);
  }

  // Simplifies the subtree at i bottom-up (children first) and returns the index of the
  // simplified subtree (i itself when no rule applies).
  int Simp(int i) {
    const int arity = Arity(nodes_[i].op);
    if (arity == 0) return i;
    const int a = Simp(nodes_[i].kid[0]);
    const int b = arity == 2 ? Simp(nodes_[i].kid[1]) : -1;
    nodes_[i].kid[0] = a;
    nodes_[i].kid[1] = b;
    const Op op = nodes_[i].op;
    if (IsConst(a) && (arity == 1 || IsConst(b))) return FoldConstants(i, a, b);
    if (arity == 1) return SimpUnary(i, a);
    if (op == Op::kAdd || op == Op::kSub || op == Op::kMul || op == Op::kDiv) {
      const int folded = FoldChain(i);
      if (folded != i) return folded;
    }
    return SimpBinary(i, a, b);
  }

  // Constant folding of an operator whose operands (a, and b when binary) are constants; a
  // non-finite value is kept as the expression, not folded into a number.
  int FoldConstants(int i, int a, int b) {
    const Op op = nodes_[i].op;
    const double v = Arity(op) == 1 ? ApplyUnary(op, nodes_[a].value)
                                    : ApplyBinary(op, nodes_[a].value, nodes_[b].value);
    if (std::isfinite(v)) return NewConst(v);
    return i;
  }

  int SimpUnary(int i, int a) const {
    const Op op = nodes_[i].op;
    if (op == Op::kNeg && nodes_[a].op == Op::kNeg) return nodes_[a].kid[0];
    // log(exp(x)) = x wherever the left side is finite (no such identity for exp(log(x)),
    // which is undefined for x <= 0).
    if (op == Op::kLog && nodes_[a].op == Op::kExp) return nodes_[a].kid[0];
    return i;
  }

  // The identities of a binary operator with simplified operands a and b.
  int SimpBinary(int i, int a, int b) {
    switch (nodes_[i].op) {
      case Op::kAdd:
        if (IsConstValue(a, 0)) return b;
        if (IsConstValue(b, 0)) return a;
        return CombineAssociative(i, Op::kAdd);
      case Op::kSub:
        if (IsConstValue(b, 0)) return a;
        if (Same(a, b)) return NewConst(0.0);
        return ShiftConstantOfSum(i, a, b);
      case Op::kMul:
        if (IsConstValue(a, 1)) return b;
        if (IsConstValue(b, 1)) return a;
        if (IsConstValue(a, 0) || IsConstValue(b, 0)) return NewConst(0.0);
        return CombineAssociative(i, Op::kMul);
      case Op::kDiv:
        if (IsConstValue(b, 1)) return a;
        if (Same(a, b)) return NewConst(1.0);
        return ScaleConstantOfProduct(i, a, b);
      case Op::kPow:
        if (IsConstValue(b, 1)) return a;
        return i;
      default:
        return i;
    }
  }

  // sum - c2 for sum = a: (x + c1) - c2 -> x + (c1 - c2); (x - c1) - c2 -> x - (c1 + c2).
  int ShiftConstantOfSum(int i, int sum, int c2_node) {
    if (!IsConst(c2_node) || (nodes_[sum].op != Op::kAdd && nodes_[sum].op != Op::kSub)) return i;
    // Copied, not referenced: NewConst grows nodes_ and would invalidate a reference.
    const TNode inner = nodes_[sum];
    const int ci =
        IsConst(inner.kid[1]) ? 1 : (inner.op == Op::kAdd && IsConst(inner.kid[0]) ? 0 : -1);
    if (ci < 0) return i;
    const double c1 = nodes_[inner.kid[ci]].value, c2 = nodes_[c2_node].value;
    const int x = inner.kid[1 - ci];
    const int cv = NewConst(inner.op == Op::kAdd ? c1 - c2 : c1 + c2);
    return NewOp(inner.op, x, cv);
  }

  // product / c2: (c1 * x) / c2 -> (c1 / c2) * x when c1 / c2 is finite.
  int ScaleConstantOfProduct(int i, int product, int c2_node) {
    if (!IsConst(c2_node) || nodes_[product].op != Op::kMul) return i;
    const TNode inner = nodes_[product];
    const int ci = IsConst(inner.kid[0]) ? 0 : (IsConst(inner.kid[1]) ? 1 : -1);
    if (ci < 0) return i;
    const double v = nodes_[inner.kid[ci]].value / nodes_[c2_node].value;
    if (!std::isfinite(v)) return i;
    const int x = inner.kid[1 - ci];
    const int cv = NewConst(v);
    return NewOp(Op::kMul, cv, x);
  }

  // Flattens a chain of + and - (or * and /) into signed terms; when it holds two or more
  // constants they are combined into one: (c1 - (c2 - x)) + x*x -> x + x*x + (c1 - c2).
  void Collect(int i, bool additive, bool positive,
               std::vector<std::pair<bool, int>>* terms) const {
    const Op op = nodes_[i].op;
    const Op same = additive ? Op::kAdd : Op::kMul, inverse = additive ? Op::kSub : Op::kDiv;
    if (op == same || op == inverse) {
      Collect(nodes_[i].kid[0], additive, positive, terms);
      Collect(nodes_[i].kid[1], additive, op == same ? positive : !positive, terms);
      return;
    }
    terms->push_back({positive, i});
  }

  int FoldChain(int i) {
    const bool additive = nodes_[i].op == Op::kAdd || nodes_[i].op == Op::kSub;
    std::vector<std::pair<bool, int>> terms;
    Collect(i, additive, true, &terms);
    int nconst = 0;
    double c = additive ? 0.0 : 1.0;
    std::vector<std::pair<bool, int>> rest;
    for (const auto& [pos, t] : terms) {
      if (IsConst(t)) {
        ++nconst;
        const double v = nodes_[t].value;
        c = additive ? (pos ? c + v : c - v) : (pos ? c * v : c / v);
      } else {
        rest.push_back({pos, t});
      }
    }
    if (nconst < 2 || !std::isfinite(c)) return i;
    const Op same = additive ? Op::kAdd : Op::kMul, inverse = additive ? Op::kSub : Op::kDiv;
    const double identity = additive ? 0.0 : 1.0;
    int acc = -1;
    for (const auto& [pos, t] : rest) {
      if (pos && acc < 0) acc = t;
    }
    bool first_used = false;
    if (acc < 0) {
      acc = NewConst(c);  // no positive term: c - t1 - t2 (or c / t1 / t2)
      c = identity;
    }
    for (const auto& [pos, t] : rest) {
      if (t == acc && !first_used) {
        first_used = true;
        continue;
      }
      acc = NewOp(pos ? same : inverse, acc, t);
    }
    if (c != identity) {
      const int cv = NewConst(c);
      acc = NewOp(same, acc, cv);
    }
    return acc;
  }

  // op(c1, op(c2, x)) or any child order -> op(c1 op c2, x), for + and *.
  int CombineAssociative(int i, Op op) {
    const int a = nodes_[i].kid[0], b = nodes_[i].kid[1];
    int c = -1, other = -1;
    if (IsConst(a))
      c = a, other = b;
    else if (IsConst(b))
      c = b, other = a;
    if (c < 0 || nodes_[other].op != op) return i;
    const TNode& in = nodes_[other];
    const int ci = IsConst(in.kid[0]) ? 0 : (IsConst(in.kid[1]) ? 1 : -1);
    if (ci < 0) return i;
    const double v = ApplyBinary(op, nodes_[c].value, nodes_[in.kid[ci]].value);
    if (!std::isfinite(v)) return i;
    const int x = in.kid[1 - ci];
    const int cv = NewConst(v);
    return NewOp(op, x, cv);
  }

  void Emit(int i, ExpressionBuilder* b) const {
    const TNode& t = nodes_[i];
    if (t.op == Op::kConstant) return b->Constant(t.value);
    if (t.op == Op::kVariable) return b->Variable(t.index);
    for (int k = 0; k < Arity(t.op); ++k) Emit(t.kid[k], b);
    b->Operator(t.op);
  }

  std::vector<TNode> nodes_;
  int root_ = 0;
};

}  // namespace

Expression Simplify(const Expression& e) {
  if (e.nodes.size() <= 1) return e;
  return Simplifier(e).Run();
}

}  // namespace srmpc::sr
