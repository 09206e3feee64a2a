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
#include <vector>

#include "srmpc/sr_engine/expression.h"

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
inline void UnaryLoop(Op op, T* a, int m) {
  using std::abs, std::cos, std::cosh, std::exp, std::log, std::sin, std::sinh, std::sqrt,
      std::tan, std::tanh;
  switch (op) {
    case Op::kNeg: for (int i = 0; i < m; ++i) a[i] = -a[i]; break;
    case Op::kSin: for (int i = 0; i < m; ++i) a[i] = sin(a[i]); break;
    case Op::kCos: for (int i = 0; i < m; ++i) a[i] = cos(a[i]); break;
    case Op::kTan: for (int i = 0; i < m; ++i) a[i] = tan(a[i]); break;
    case Op::kSinh: for (int i = 0; i < m; ++i) a[i] = sinh(a[i]); break;
    case Op::kCosh: for (int i = 0; i < m; ++i) a[i] = cosh(a[i]); break;
    case Op::kTanh: for (int i = 0; i < m; ++i) a[i] = tanh(a[i]); break;
    case Op::kExp: for (int i = 0; i < m; ++i) a[i] = exp(a[i]); break;
    case Op::kLog: for (int i = 0; i < m; ++i) a[i] = log(a[i]); break;
    case Op::kSqrt: for (int i = 0; i < m; ++i) a[i] = sqrt(a[i]); break;
    case Op::kAbs: for (int i = 0; i < m; ++i) a[i] = abs(a[i]); break;
    case Op::kInv: for (int i = 0; i < m; ++i) a[i] = T(1.0) / a[i]; break;
    case Op::kSquare: for (int i = 0; i < m; ++i) a[i] = a[i] * a[i]; break;
    case Op::kCube: for (int i = 0; i < m; ++i) a[i] = a[i] * a[i] * a[i]; break;
    case Op::kQuart:
      for (int i = 0; i < m; ++i) {
        T s = a[i] * a[i];
        a[i] = s * s;
      }
      break;
    case Op::kSign: for (int i = 0; i < m; ++i) a[i] = ops::SignOf(a[i]); break;
    default: break;
  }
}

template <typename T>
inline void BinaryLoop(Op op, T* a, const T* b, int m) {
  using std::pow;
  switch (op) {
    case Op::kAdd: for (int i = 0; i < m; ++i) a[i] = a[i] + b[i]; break;
    case Op::kSub: for (int i = 0; i < m; ++i) a[i] = a[i] - b[i]; break;
    case Op::kMul: for (int i = 0; i < m; ++i) a[i] = a[i] * b[i]; break;
    case Op::kDiv: for (int i = 0; i < m; ++i) a[i] = a[i] / b[i]; break;
    case Op::kPow: for (int i = 0; i < m; ++i) a[i] = pow(a[i], b[i]); break;
    default: break;
  }
}

}  // namespace internal

// Evaluates `e` on rows [0, x.rows) into out[0 .. x.rows). `constants` overrides e.constants
// (size e.constants.size()); pass nullptr to use e.constants (only for T = double).
// Returns false when a non-finite value appears (out is then partially written).
template <typename T>
bool EvaluateBatch(const Expression& e, const DataView& x, const T* constants, T* out,
                   BatchScratch<T>* scratch) {
  const int depth = StackDepth(e);
  const std::size_t need = static_cast<std::size_t>(depth) * kBlockRows;
  if (scratch->stack.size() < need) scratch->stack.resize(need);
  T* stack = scratch->stack.data();
  const int n = static_cast<int>(e.nodes.size());
  for (std::int64_t b = 0; b < x.rows; b += kBlockRows) {
    const int m = static_cast<int>(std::min<std::int64_t>(kBlockRows, x.rows - b));
    int sp = 0;
    for (int k = 0; k < n; ++k) {
      const Node& node = e.nodes[k];
      if (node.arity == 0) {
        T* dst = stack + static_cast<std::size_t>(sp) * kBlockRows;
        if (node.op == Op::kVariable) {
          const double* col = x.column(node.index) + b;
          for (int i = 0; i < m; ++i) dst[i] = T(col[i]);
        } else {
          const T c = constants ? constants[node.index] : T(e.constants[node.index]);
          std::fill(dst, dst + m, c);
        }
        ++sp;
        continue;
      }
      T* a;
      if (node.arity == 1) {
        a = stack + static_cast<std::size_t>(sp - 1) * kBlockRows;
        internal::UnaryLoop(node.op, a, m);
      } else {
        a = stack + static_cast<std::size_t>(sp - 2) * kBlockRows;
        internal::BinaryLoop(node.op, a, a + kBlockRows, m);
        --sp;
      }
      if (!internal::AllFinite(a, m)) return false;
    }
    if (n == 1 && !internal::AllFinite(stack, m)) return false;
    std::copy(stack, stack + m, out + b);
  }
  return true;
}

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
