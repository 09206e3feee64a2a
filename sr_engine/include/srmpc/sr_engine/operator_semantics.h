// Scalar semantics of the operators of operators.h. The same templates serve `double` and
// `ceres::Jet`, so that the interpreter (interpreter.h) gives derivatives by forward-mode
// automatic differentiation; this is the one header of the engine's expression layer that
// includes Ceres.
#pragma once

#include <cmath>

#include <ceres/jet.h>

#include "srmpc/sr_engine/operators.h"

namespace srmpc::sr {

namespace ops {

inline double SignOf(double x) { return x > 0 ? 1.0 : (x < 0 ? -1.0 : (x == 0 ? 0.0 : x)); }
template <typename T, int N>
ceres::Jet<T, N> SignOf(const ceres::Jet<T, N>& x) {
  return ceres::Jet<T, N>(SignOf(x.a));  // derivative 0 almost everywhere
}

inline bool IsFiniteValue(double x) { return std::isfinite(x); }
template <typename T, int N>
bool IsFiniteValue(const ceres::Jet<T, N>& x) {
  return std::isfinite(x.a);
}

}  // namespace ops

// Scalar semantics of the unary operators.
template <typename T>
inline T ApplyUnary(Op op, const T& a) {
  using std::abs, std::cos, std::cosh, std::exp, std::log, std::sin, std::sinh, std::sqrt, std::tan,
      std::tanh;
  switch (op) {
    case Op::kNeg:
      return -a;
    case Op::kSin:
      return sin(a);
    case Op::kCos:
      return cos(a);
    case Op::kTan:
      return tan(a);
    case Op::kSinh:
      return sinh(a);
    case Op::kCosh:
      return cosh(a);
    case Op::kTanh:
      return tanh(a);
    case Op::kExp:
      return exp(a);
    case Op::kLog:
      return log(a);
    case Op::kSqrt:
      return sqrt(a);
    case Op::kAbs:
      return abs(a);
    case Op::kInv:
      return T(1.0) / a;
    case Op::kSquare:
      return a * a;
    case Op::kCube:
      return a * a * a;
    case Op::kQuart: {
      T s = a * a;
      return s * s;
    }
    case Op::kSign:
      return ops::SignOf(a);
    default:
      return a;
  }
}

// Scalar semantics of the binary operators.
template <typename T>
inline T ApplyBinary(Op op, const T& a, const T& b) {
  using std::pow;
  switch (op) {
    case Op::kAdd:
      return a + b;
    case Op::kSub:
      return a - b;
    case Op::kMul:
      return a * b;
    case Op::kDiv:
      return a / b;
    case Op::kPow:
      return pow(a, b);
    default:
      return a;
  }
}

}  // namespace srmpc::sr
