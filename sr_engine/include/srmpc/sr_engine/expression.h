// The one compiled expression form of srmpc: a postfix node array plus a constants vector.
//
// Node i's subtree is the contiguous slice [i - length + 1, i]; the root is the last node.
// Children of a binary node at i: the right child is at i - 1, the left child ends at
// i - 1 - length(right). Constants are stored in the order their leaves appear, so two equal
// expressions have equal arrays. The search, the constant fitter, the Pareto JSON and the
// controller runtime all use this form (the controller evaluates it with interpreter.h).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "srmpc/sr_engine/operators.h"

namespace srmpc::sr {

struct Node {
  Op op = Op::kConstant;
  std::uint8_t arity = 0;
  std::uint16_t length = 1;  // number of nodes in the subtree rooted here (itself included)
  std::int32_t index = -1;   // feature index (kVariable), constant index (kConstant), else -1

  bool operator==(const Node&) const = default;
};

struct Expression {
  std::vector<Node> nodes;        // postfix order; nodes.back() is the root
  std::vector<double> constants;  // constants[node.index] for kConstant nodes

  int size() const { return static_cast<int>(nodes.size()); }
  bool empty() const { return nodes.empty(); }
  // First node of the subtree rooted at i.
  int SubtreeBegin(int i) const { return i - nodes[i].length + 1; }
  // Index of child `k` (0 = left) of the node at i.
  int Child(int i, int k) const;

  bool operator==(const Expression&) const = default;
};

// Appends nodes in postfix order and keeps subtree lengths and constant indices consistent.
// Use it to build expressions and to splice subtrees (every mutation goes through it).
class ExpressionBuilder {
 public:
  void Constant(double value);
  void Variable(int feature);
  // An operator over the last Arity(op) completed subtrees.
  void Operator(Op op);
  // Copies node `i` of `src` alone (its children must already have been emitted).
  void CopyNode(const Expression& src, int i);
  // Copies the whole subtree rooted at node i of src.
  void CopySubtree(const Expression& src, int i);
  // Number of completed subtrees not yet consumed by an operator.
  int pending() const { return static_cast<int>(roots_.size()); }
  void Reserve(std::size_t nodes, std::size_t constants) {
    out_.nodes.reserve(nodes);
    out_.constants.reserve(constants);
    roots_.reserve(nodes);
  }
  // Finishes; requires exactly one pending subtree.
  Expression Build();

 private:
  Expression out_;
  std::vector<int> roots_;  // start indices of completed subtrees
};

// Returns a copy of `e` where the subtree rooted at node i is replaced by the subtree of
// `replacement` rooted at its node r.
Expression ReplaceSubtree(const Expression& e, int i, const Expression& replacement, int r);
// The subtree rooted at i as a standalone expression.
Expression Subtree(const Expression& e, int i);

// Structural checks: arities, lengths, indices in range, a single root. Fills *error.
bool IsWellFormed(const Expression& e, int num_features, std::string* error);

// Per-node weights that define complexity (PySR's complexity_of_operators / _constants /
// _variables). The complexity of an expression is the rounded sum of its node weights.
struct ComplexityWeights {
  double constant = 1.0;
  double variable = 1.0;
  double op[kNumOps] = {};  // weights of operators, default 1 (set in the constructor)
  ComplexityWeights() {
    for (double& w : op) w = 1.0;
  }
};

int Complexity(const Expression& e, const ComplexityWeights& w);
int Complexity(const Expression& e, int i, const ComplexityWeights& w);  // subtree at i
int Depth(const Expression& e);
int NumConstants(const Expression& e);
bool HasVariables(const Expression& e, int i);  // subtree at i
// Number of stack slots the postfix evaluation needs.
int StackDepth(const Expression& e);

// Human-readable forms. `names` gives feature names (x0, x1, ... when empty or short).
// Constants are printed in shortest round-trip form.
std::string ToInfix(const Expression& e, const std::vector<std::string>& names = {});
std::string ToLatex(const Expression& e, const std::vector<std::string>& names = {});
// Shortest decimal representation that parses back to exactly the same double.
std::string FormatNumber(double v);

// Expression helpers for tests and user code.
Expression MakeConstant(double v);
Expression MakeVariable(int feature);
Expression MakeUnary(Op op, const Expression& a);
Expression MakeBinary(Op op, const Expression& a, const Expression& b);

}  // namespace srmpc::sr
