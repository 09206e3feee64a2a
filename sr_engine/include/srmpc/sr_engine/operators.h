// The operator set of the symbolic-regression engine and its scalar semantics.
//
// Operators are not "protected": log(-1), 1/0 or sqrt(-1) give NaN or Inf exactly as IEEE
// arithmetic says, and the fitness code turns any non-finite prediction into an infinite loss
// (as PySR does). The same templates serve `double` and `ceres::Jet`, so that the interpreter
// gives derivatives by forward-mode automatic differentiation.
#pragma once

#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <ceres/jet.h>

namespace srmpc::sr {

enum class Op : std::uint8_t {
  kConstant = 0,  // leaf: constants[index]
  kVariable,      // leaf: feature `index`
  // binary
  kAdd,
  kSub,
  kMul,
  kDiv,
  kPow,
  // unary
  kNeg,
  kSin,
  kCos,
  kTan,
  kSinh,
  kCosh,
  kTanh,
  kExp,
  kLog,
  kSqrt,
  kAbs,
  kInv,
  kSquare,
  kCube,
  kQuart,
  kSign,
};
inline constexpr int kNumOps = static_cast<int>(Op::kSign) + 1;

struct OpInfo {
  const char* name;   // canonical name used in options and JSON ("add", "sin", ...)
  const char* infix;  // "+", "-", "*", "/", "^" for binary operators, else the function name
  int arity;          // 0, 1 or 2
};

const OpInfo& Info(Op op);
inline int Arity(Op op) { return Info(op).arity; }
inline const char* Name(Op op) { return Info(op).name; }

// Parses an operator name: canonical names ("add", "mul", "square", ...) and the usual
// aliases ("+", "-", "*", "/", "^", "plus", "sub", "mult", "times", "neg", "inv", ...).
// Returns nullopt for an unknown name or for the leaf kinds.
std::optional<Op> ParseOperator(std::string_view name);

// Every operator that can be given in `binary_operators` / `unary_operators`.
std::vector<Op> AllOperators();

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
  using std::abs, std::cos, std::cosh, std::exp, std::log, std::sin, std::sinh, std::sqrt,
      std::tan, std::tanh;
  switch (op) {
    case Op::kNeg: return -a;
    case Op::kSin: return sin(a);
    case Op::kCos: return cos(a);
    case Op::kTan: return tan(a);
    case Op::kSinh: return sinh(a);
    case Op::kCosh: return cosh(a);
    case Op::kTanh: return tanh(a);
    case Op::kExp: return exp(a);
    case Op::kLog: return log(a);
    case Op::kSqrt: return sqrt(a);
    case Op::kAbs: return abs(a);
    case Op::kInv: return T(1.0) / a;
    case Op::kSquare: return a * a;
    case Op::kCube: return a * a * a;
    case Op::kQuart: { T s = a * a; return s * s; }
    case Op::kSign: return ops::SignOf(a);
    default: return a;
  }
}

// Scalar semantics of the binary operators.
template <typename T>
inline T ApplyBinary(Op op, const T& a, const T& b) {
  using std::pow;
  switch (op) {
    case Op::kAdd: return a + b;
    case Op::kSub: return a - b;
    case Op::kMul: return a * b;
    case Op::kDiv: return a / b;
    case Op::kPow: return pow(a, b);
    default: return a;
  }
}

}  // namespace srmpc::sr
