// Algebraic simplification and constant folding of expressions (PySR's simplify step):
// constant subtrees are folded, identities (x+0, x*1, x/1, x-x, x/x, neg(neg x), pow(x,1))
// removed, and chains of + or * with constants combined ((x + 1) + 2 -> x + 3).
// Folding never hides a non-finite value: a subtree that folds to NaN/Inf is kept as it is.
#pragma once

#include "srmpc/sr_engine/expression.h"

namespace srmpc::sr {

// The operators the result may use are the ones already present, plus constants.
Expression Simplify(const Expression& e);

}  // namespace srmpc::sr
