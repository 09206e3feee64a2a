#include "srmpc/sr_engine/operators.h"

#include <array>
#include <utility>

namespace srmpc::sr {

namespace {

constexpr std::array<OpInfo, kNumOps> kInfo = {{
    {"const", "const", 0}, {"var", "var", 0},     {"add", "+", 2},     {"sub", "-", 2},
    {"mul", "*", 2},       {"div", "/", 2},       {"pow", "^", 2},     {"neg", "neg", 1},
    {"sin", "sin", 1},     {"cos", "cos", 1},     {"tan", "tan", 1},   {"sinh", "sinh", 1},
    {"cosh", "cosh", 1},   {"tanh", "tanh", 1},   {"exp", "exp", 1},   {"log", "log", 1},
    {"sqrt", "sqrt", 1},   {"abs", "abs", 1},     {"inv", "inv", 1},   {"square", "square", 1},
    {"cube", "cube", 1},   {"quart", "quart", 1}, {"sign", "sign", 1},
}};

}  // namespace

const OpInfo& Info(Op op) { return kInfo[static_cast<int>(op)]; }

std::optional<Op> ParseOperator(std::string_view name) {
  static const std::pair<const char*, Op> kAliases[] = {
      {"+", Op::kAdd},          {"plus", Op::kAdd},    {"-", Op::kSub},     {"minus", Op::kSub},
      {"*", Op::kMul},          {"mult", Op::kMul},    {"times", Op::kMul}, {"/", Op::kDiv},
      {"^", Op::kPow},          {"negate", Op::kNeg},  {"p1", Op::kSquare}, {"p2", Op::kCube},
      {"p3", Op::kQuart},       {"pow2", Op::kSquare}, {"pow3", Op::kCube}, {"pow4", Op::kQuart},
      {"reciprocal", Op::kInv},
  };
  for (int i = static_cast<int>(Op::kAdd); i < kNumOps; ++i) {
    if (name == kInfo[i].name) return static_cast<Op>(i);
  }
  for (const auto& [alias, op] : kAliases) {
    if (name == alias) return op;
  }
  return std::nullopt;
}

std::vector<Op> AllOperators() {
  std::vector<Op> out;
  for (int i = static_cast<int>(Op::kAdd); i < kNumOps; ++i) out.push_back(static_cast<Op>(i));
  return out;
}

}  // namespace srmpc::sr
