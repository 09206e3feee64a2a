// Internal: the search context (read-only during a cycle) and the mutation operators.
#pragma once

#include <vector>

#include "srmpc/common/random.h"
#include "srmpc/sr_engine/expression.h"
#include "srmpc/sr_engine/options.h"
#include "srmpc/sr_engine/template.h"

namespace srmpc::sr::internal {

// Everything the variation operators need, derived once from the options.
struct Grammar {
  std::vector<Op> binary;
  std::vector<Op> unary;
  int num_features = 0;
  ComplexityWeights weights;
  int maxdepth = 0;  // 0 = none
  // Argument complexity limits (-1 = none): unary_limit[op], binary_limit[op][side].
  int unary_limit[kNumOps];
  int binary_limit[kNumOps][2];
  bool has_arg_limits = false;
  struct Nested {
    Op outer, inner;
    int max;
  };
  std::vector<Nested> nested;

  explicit Grammar(const SearchOptions& o, int num_features);
  // Checks complexity <= maxsize, depth and constraints.
  bool Valid(const Expression& e, int maxsize) const { return Valid(e, maxsize, nullptr); }
  // The same, and *complexity = Complexity(e, weights) (computed anyway) when not null.
  bool Valid(const Expression& e, int maxsize, int* complexity) const;

  Op RandomOp(Rng& rng) const;  // binary with probability nbin / (nbin + nuna)
  void RandomLeaf(Rng& rng, ExpressionBuilder* b) const;
  Expression RandomTree(Rng& rng, int n_ops) const;
  // Random tree with complexity close to `target` (PySR's randomize mutation).
  Expression RandomTreeOfSize(Rng& rng, int target) const;
};

// e with the subtree rooted at node i replaced by whatever `emit(builder)` appends (the one
// splice every structural edit goes through: mutations, front pruning).
template <typename F>
Expression Rebuild(const Expression& e, int i, F&& emit) {
  ExpressionBuilder b;
  b.Reserve(e.size() + 4, e.constants.size() + 2);
  const int begin = e.SubtreeBegin(i);
  for (int k = 0; k < begin; ++k) b.CopyNode(e, k);
  emit(b);
  for (int k = i + 1; k < e.size(); ++k) b.CopyNode(e, k);
  return b.Build();
}

// A templated member's parts are valid when every sub-expression satisfies its grammar
// (grammars[k], over the sub-expression's formal arguments) and the sum of their complexities is
// <= maxsize; *complexity = that sum (when not null and the subs passed their checks).
bool ValidTemplate(const std::vector<Grammar>& grammars, const TemplateParts& p, int maxsize,
                   int* complexity = nullptr);

enum class MutationKind {
  kAddNode,
  kInsertNode,
  kDeleteNode,
  kDoNothing,
  kMutateConstant,
  kMutateOperator,
  kMutateFeature,
  kSwapOperands,
  kRotateTree,
  kRandomize,
  kSimplify,
  kOptimize,
  kCount
};

// Samples a mutation kind after zeroing the weights of the ones that cannot apply (PySR's
// condition_mutation_weights).
MutationKind SampleMutation(const MutationWeights& w, const Expression& e, int complexity,
                            int maxsize, const Grammar& g, Rng& rng);

// Applies one structural mutation (everything except kOptimize/kSimplify/kDoNothing, which
// the caller handles). Returns false when it does not apply.
bool Mutate(MutationKind kind, const Expression& e, const Grammar& g, const SearchOptions& o,
            double temperature, int maxsize, Rng& rng, Expression* out);

// Subtree crossover: swaps a random subtree of a with one of b.
void Crossover(const Expression& a, const Expression& b, Rng& rng, Expression* out_a,
               Expression* out_b);

}  // namespace srmpc::sr::internal
