// The operator set of the symbolic-regression engine and its scalar semantics.
//
// Operators are not "protected": log(-1), 1/0 or sqrt(-1) give NaN or Inf exactly as IEEE
// arithmetic says, and the fitness code turns any non-finite prediction into an infinite loss
// (as PySR does). Their scalar semantics, for `double` and `ceres::Jet`, are in
// operator_semantics.h (kept apart so that users of Expression do not include Ceres).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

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

}  // namespace srmpc::sr
