// Evaluation of compiled expressions.
//
// * EvaluateBatch<T>: columnar, over blocks of kBlockRows rows, one stack of row buffers per
//   block. T = double for fitness; T = ceres::Jet<double, N> gives derivatives with respect to
//   the constants (the constant fitter). Returns false as soon as any node produces a
//   non-finite value (PySR's rule: such an expression has infinite loss).
// * EvaluateRow<T>: one row, no allocation for expressions up to kMaxRowStack stack slots;
//   with T = ceres::Jet seeded on the inputs it gives the gradient with respect to every
//   feature (the controller's linearisation, see ValueAndGradient).
//
// Thread affinity: the functions are re-entrant; a BatchScratch must not be shared between
// threads (each search thread owns one).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <span>
#include <type_traits>
#include <vector>

#include "srmpc/sr_engine/expression.h"
#include "srmpc/sr_engine/fast_math.h"
#include "srmpc/sr_engine/operator_semantics.h"

namespace srmpc::sr {

inline constexpr int kBlockRows = 256;
inline constexpr int kMaxRowStack = 64;

// Feature-major (columnar) data: feature f of row i is data[f * stride + i].
struct DataView {
  const double* data = nullptr;
  std::int64_t rows = 0;
  int features = 0;
  std::int64_t stride = 0;

  const double* column(int f) const { return data + f * stride; }
};

template <typename T>
struct BatchScratch {
  std::vector<T> stack;
};

namespace internal {

// True when every value is finite (checks the exponent bits; vectorises).
inline bool AllFinite(const double* v, int m) {
  std::uint64_t bad = 0;
  for (int i = 0; i < m; ++i) {
    std::uint64_t bits;
    std::memcpy(&bits, v + i, sizeof bits);
    bad |= static_cast<std::uint64_t>((bits & 0x7ff0000000000000ULL) == 0x7ff0000000000000ULL);
  }
  return bad == 0;
}
template <typename T>
bool AllFinite(const T* v, int m) {
  for (int i = 0; i < m; ++i) {
    if (!ops::IsFiniteValue(v[i])) return false;
  }
  return true;
}

template <typename T>
struct IsJet : std::false_type {};
template <int N>
struct IsJet<ceres::Jet<double, N>> : std::true_type {};

// sin, cos, exp, log of Jets (the constant fitter) through the vectorised kernels: the scalar
// parts are gathered, evaluated in one call per function, and the chain rule applied.
template <int N>
inline void JetTranscendentalLoop(Op op, ceres::Jet<double, N>* a, int m) {
  double val[kBlockRows], der[kBlockRows];
  for (int i0 = 0; i0 < m; i0 += kBlockRows) {
    const int n = std::min(kBlockRows, m - i0);
    ceres::Jet<double, N>* v = a + i0;
    for (int i = 0; i < n; ++i) val[i] = der[i] = v[i].a;
    switch (op) {
      case Op::kSin:
        fast::SinCosInPlace(val, n, false);
        fast::SinCosInPlace(der, n, true);
        break;
      case Op::kCos:
        fast::SinCosInPlace(val, n, true);
        fast::SinCosInPlace(der, n, false);
        for (int i = 0; i < n; ++i) der[i] = -der[i];
        break;
      case Op::kExp:
        fast::ExpInPlace(val, n);
        for (int i = 0; i < n; ++i) der[i] = val[i];
        break;
      default:  // kLog
        fast::LogInPlace(val, n);
        for (int i = 0; i < n; ++i) der[i] = 1.0 / der[i];
        break;
    }
    for (int i = 0; i < n; ++i) {
      v[i].a = val[i];
      v[i].v *= der[i];
    }
  }
}

// The trigonometric and hyperbolic operators, element by element (std:: or Jet overloads).
template <typename T>
inline void TrigonometricLoop(Op op, T* a, int m) {
  using std::cos, std::cosh, std::sin, std::sinh, std::tan, std::tanh;
  switch (op) {
    case Op::kSin:
      for (int i = 0; i < m; ++i) a[i] = sin(a[i]);
      break;
    case Op::kCos:
      for (int i = 0; i < m; ++i) a[i] = cos(a[i]);
      break;
    case Op::kTan:
      for (int i = 0; i < m; ++i) a[i] = tan(a[i]);
      break;
    case Op::kSinh:
      for (int i = 0; i < m; ++i) a[i] = sinh(a[i]);
      break;
    case Op::kCosh:
      for (int i = 0; i < m; ++i) a[i] = cosh(a[i]);
      break;
    case Op::kTanh:
      for (int i = 0; i < m; ++i) a[i] = tanh(a[i]);
      break;
    default:
      break;
  }
}

// The algebraic unary operators (powers, roots, sign) and exp/log, element by element.
template <typename T>
inline void AlgebraicLoop(Op op, T* a, int m) {
  using std::abs, std::exp, std::log, std::sqrt;
  switch (op) {
    case Op::kNeg:
      for (int i = 0; i < m; ++i) a[i] = -a[i];
      break;
    case Op::kExp:
      for (int i = 0; i < m; ++i) a[i] = exp(a[i]);
      break;
    case Op::kLog:
      for (int i = 0; i < m; ++i) a[i] = log(a[i]);
      break;
    case Op::kSqrt:
      for (int i = 0; i < m; ++i) a[i] = sqrt(a[i]);
      break;
    case Op::kAbs:
      for (int i = 0; i < m; ++i) a[i] = abs(a[i]);
      break;
    case Op::kInv:
      for (int i = 0; i < m; ++i) a[i] = T(1.0) / a[i];
      break;
    case Op::kSquare:
      for (int i = 0; i < m; ++i) a[i] = a[i] * a[i];
      break;
    case Op::kCube:
      for (int i = 0; i < m; ++i) a[i] = a[i] * a[i] * a[i];
      break;
    case Op::kQuart:
      for (int i = 0; i < m; ++i) {
        T s = a[i] * a[i];
        a[i] = s * s;
      }
      break;
    case Op::kSign:
      for (int i = 0; i < m; ++i) a[i] = ops::SignOf(a[i]);
      break;
    default:
      break;
  }
}

inline bool IsTrigonometric(Op op) {
  return op == Op::kSin || op == Op::kCos || op == Op::kTan || op == Op::kSinh || op == Op::kCosh ||
         op == Op::kTanh;
}

// a[i] = op(a[i]). sin, cos, exp and log of doubles and Jets go through the vectorised kernels
// (fast_math.h); the others element by element.
template <typename T>
inline void UnaryLoop(Op op, T* a, int m) {
  if constexpr (std::is_same_v<T, double>) {
    if (op == Op::kSin || op == Op::kCos) return fast::SinCosInPlace(a, m, op == Op::kCos);
    if (op == Op::kExp) return fast::ExpInPlace(a, m);
    if (op == Op::kLog) return fast::LogInPlace(a, m);
  } else if constexpr (IsJet<T>::value) {
    if (op == Op::kSin || op == Op::kCos || op == Op::kExp || op == Op::kLog)
      return JetTranscendentalLoop(op, a, m);
  }
  if (IsTrigonometric(op)) return TrigonometricLoop(op, a, m);
  AlgebraicLoop(op, a, m);
}

template <typename T>
inline void BinaryLoop(Op op, T* a, const T* b, int m) {
  using std::pow;
  switch (op) {
    case Op::kAdd:
      for (int i = 0; i < m; ++i) a[i] = a[i] + b[i];
      break;
    case Op::kSub:
      for (int i = 0; i < m; ++i) a[i] = a[i] - b[i];
      break;
    case Op::kMul:
      for (int i = 0; i < m; ++i) a[i] = a[i] * b[i];
      break;
    case Op::kDiv:
      for (int i = 0; i < m; ++i) a[i] = a[i] / b[i];
      break;
    case Op::kPow:
      for (int i = 0; i < m; ++i) a[i] = pow(a[i], b[i]);
      break;
    default:
      break;
  }
}

// a[i] = a[i] op col[i] (col: a feature column, always finite).
template <typename T>
inline void BinaryColumnLoop(Op op, T* a, const double* col, int m) {
  using std::pow;
  switch (op) {
    case Op::kAdd:
      for (int i = 0; i < m; ++i) a[i] = a[i] + col[i];
      break;
    case Op::kSub:
      for (int i = 0; i < m; ++i) a[i] = a[i] - col[i];
      break;
    case Op::kMul:
      for (int i = 0; i < m; ++i) a[i] = a[i] * col[i];
      break;
    case Op::kDiv:
      for (int i = 0; i < m; ++i) a[i] = a[i] / col[i];
      break;
    case Op::kPow:
      for (int i = 0; i < m; ++i) a[i] = pow(a[i], T(col[i]));
      break;
    default:
      break;
  }
}

// a[i] = a[i] op c (c finite).
template <typename T>
inline void BinaryScalarLoop(Op op, T* a, const T c, int m) {
  using std::pow;
  switch (op) {
    case Op::kAdd:
      for (int i = 0; i < m; ++i) a[i] = a[i] + c;
      break;
    case Op::kSub:
      for (int i = 0; i < m; ++i) a[i] = a[i] - c;
      break;
    case Op::kMul:
      for (int i = 0; i < m; ++i) a[i] = a[i] * c;
      break;
    case Op::kDiv:
      for (int i = 0; i < m; ++i) a[i] = a[i] / c;
      break;
    case Op::kPow:
      for (int i = 0; i < m; ++i) a[i] = pow(a[i], c);
      break;
    default:
      break;
  }
}

}  // namespace internal

// True for operators that can turn a non-finite argument into a finite result (1/inf = 0,
// exp(-inf) = 0, tanh(inf) = 1, sign(inf) = 1, pow(1, nan) = 1). Every other operator
// propagates NaN/Inf, so the interpreter checks only the arguments of these operators and the
// final values, and still never lets a non-finite intermediate value pass unnoticed.
inline bool MayHideNonFinite(Op op) {
  return op == Op::kDiv || op == Op::kInv || op == Op::kExp || op == Op::kTanh || op == Op::kSign ||
         op == Op::kPow;
}

namespace internal {

// Copies the constants (the override, or e's own) into cv; false when one is not finite.
template <typename T>
bool LoadConstants(const Expression& e, const T* constants, T* cv) {
  for (std::size_t k = 0; k < e.constants.size(); ++k) {
    cv[k] = constants ? constants[k] : T(e.constants[k]);
    if (!ops::IsFiniteValue(cv[k])) return false;
  }
  return true;
}

// The rows of one block on the evaluation stack: slot s holds kBlockRows values from
// slots + s * kBlockRows; `size` slots are in use; `rows` of each slot are valid.
template <typename T>
struct BlockStack {
  T* slots;
  int rows;
  int size = 0;

  T* Slot(int s) const { return slots + static_cast<std::size_t>(s) * kBlockRows; }
};

// The leaf e.nodes[*k] (a feature column of block `row0`, or a constant). A leaf followed by an
// operator is consumed by it directly (no copy to the stack): for a binary operator the leaf is
// its right operand, for a unary one its argument; *k then moves on to that operator. False on
// a non-finite value the check before pow finds.
template <typename T>
bool EvaluateLeaf(const Expression& e, const DataView& x, const T* cv, std::int64_t row0, int* k,
                  BlockStack<T>* stack) {
  const int n = static_cast<int>(e.nodes.size());
  const int m = stack->rows;
  const Node& node = e.nodes[*k];
  const bool is_var = node.op == Op::kVariable;
  const double* col = is_var ? x.column(node.index) + row0 : nullptr;
  const T c = is_var ? T(0.0) : cv[node.index];
  const Node* next = *k + 1 < n ? &e.nodes[*k + 1] : nullptr;
  if (next && next->arity == 2) {
    T* a = stack->Slot(stack->size - 1);
    if (next->op == Op::kPow && !AllFinite(a, m)) return false;
    if (is_var) {
      BinaryColumnLoop(next->op, a, col, m);
    } else {
      BinaryScalarLoop(next->op, a, c, m);
    }
    ++*k;
    return true;
  }
  T* dst = stack->Slot(stack->size);
  if (is_var) {
    for (int i = 0; i < m; ++i) dst[i] = T(col[i]);
  } else {
    std::fill(dst, dst + m, c);
  }
  ++stack->size;
  if (next && next->arity == 1) {
    UnaryLoop(next->op, dst, m);
    ++*k;
  }
  return true;
}

// An operator node on the top one or two slots; false when an argument of an operator that
// may hide a non-finite value (MayHideNonFinite) is not finite.
template <typename T>
bool EvaluateOperator(const Node& node, BlockStack<T>* stack) {
  const int m = stack->rows;
  if (node.arity == 1) {
    T* a = stack->Slot(stack->size - 1);
    if (MayHideNonFinite(node.op) && !AllFinite(a, m)) return false;
    UnaryLoop(node.op, a, m);
    return true;
  }
  T* a = stack->Slot(stack->size - 2);
  T* r = a + kBlockRows;
  if (MayHideNonFinite(node.op)) {
    if (!AllFinite(r, m)) return false;
    if (node.op == Op::kPow && !AllFinite(a, m)) return false;
  }
  BinaryLoop(node.op, a, r, m);
  --stack->size;
  return true;
}

// Evaluates `e` on rows [0, x.rows) into out[0 .. x.rows). `constants` overrides e.constants
// (size e.constants.size()); pass nullptr to use e.constants. The feature values must be
// finite (Dataset guarantees it). Returns false when a non-finite value appears anywhere in
// the evaluation (out is then partially written).
template <typename T>
bool EvaluateBatchGeneric(const Expression& e, const DataView& x, const T* constants, T* out,
                          BatchScratch<T>* scratch) {
  const int n = static_cast<int>(e.nodes.size());
  std::array<T, 16> cbuf;
  std::vector<T> cbig;
  T* cv = cbuf.data();
  if (e.constants.size() > cbuf.size()) {
    cbig.resize(e.constants.size());
    cv = cbig.data();
  }
  if (!LoadConstants(e, constants, cv)) return false;
  const std::size_t need = static_cast<std::size_t>(StackDepth(e)) * kBlockRows;
  if (scratch->stack.size() < need) scratch->stack.resize(need);
  for (std::int64_t row0 = 0; row0 < x.rows; row0 += kBlockRows) {
    BlockStack<T> stack{scratch->stack.data(),
                        static_cast<int>(std::min<std::int64_t>(kBlockRows, x.rows - row0))};
    for (int k = 0; k < n; ++k) {
      const bool ok = e.nodes[k].arity == 0 ? EvaluateLeaf(e, x, cv, row0, &k, &stack)
                                            : EvaluateOperator(e.nodes[k], &stack);
      if (!ok) return false;
    }
    if (!AllFinite(stack.slots, stack.rows)) return false;
    std::copy(stack.slots, stack.slots + stack.rows, out + row0);
  }
  return true;
}

}  // namespace internal

template <typename T>
bool EvaluateBatch(const Expression& e, const DataView& x, const T* constants, T* out,
                   BatchScratch<T>* scratch) {
  return internal::EvaluateBatchGeneric(e, x, constants, out, scratch);
}
// The fitness path: compiled out of line once per instruction-set level (interpreter.cpp),
// so that the element loops use AVX2/AVX-512 where the CPU has them.
template <>
bool EvaluateBatch<double>(const Expression& e, const DataView& x, const double* constants,
                           double* out, BatchScratch<double>* scratch);

// One row: x[f] is feature f, c[k] constant k. Non-finite values propagate (check the result).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"  // slots are written before being read
template <typename T>
T EvaluateRow(const Expression& e, const T* x, const T* c) {
  std::array<T, kMaxRowStack> small;
  std::vector<T> big;
  T* stack = small.data();
  if (static_cast<int>(e.nodes.size()) > kMaxRowStack && StackDepth(e) > kMaxRowStack) {
    big.resize(StackDepth(e));
    stack = big.data();
  }
  int sp = 0;
  for (const Node& node : e.nodes) {
    switch (node.arity) {
      case 0:
        stack[sp++] = node.op == Op::kVariable ? x[node.index] : c[node.index];
        break;
      case 1:
        stack[sp - 1] = ApplyUnary(node.op, stack[sp - 1]);
        break;
      default:
        stack[sp - 2] = ApplyBinary(node.op, stack[sp - 2], stack[sp - 1]);
        --sp;
        break;
    }
  }
  return stack[0];
}
#pragma GCC diagnostic pop

// Value at one row with double inputs and the expression's own constants.
double EvaluateRow(const Expression& e, const double* x);

// Value and gradient d f / d x[f] for every feature (grad has num_features entries), by
// forward-mode Jets in chunks of 8 features. Returns the value (non-finite values propagate).
double ValueAndGradient(const Expression& e, const double* x, int num_features, double* grad);

// Convenience: evaluates on all rows; returns false on a non-finite value.
bool Evaluate(const Expression& e, const DataView& x, std::vector<double>* out);

// Mean squared error against y (size x.rows); +infinity when any prediction is non-finite.
// `scratch_out` holds x.rows predictions.
double MeanSquaredError(const Expression& e, const DataView& x, const double* y,
                        BatchScratch<double>* scratch, std::vector<double>* scratch_out);

}  // namespace srmpc::sr
