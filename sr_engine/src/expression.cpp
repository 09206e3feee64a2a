#include "srmpc/sr_engine/expression.h"

#include "srmpc/common/format.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <stdexcept>

namespace srmpc::sr {

int Expression::Child(int i, int k) const {
  if (nodes[i].arity == 1) return i - 1;
  const int right = i - 1;
  if (k == 1) return right;
  return right - nodes[right].length;
}

// ---------------------------------------------------------------------------------------------
// Builder

void ExpressionBuilder::Constant(double value) {
  roots_.push_back(static_cast<int>(out_.nodes.size()));
  out_.nodes.push_back(Node{Op::kConstant, 0, 1, static_cast<std::int32_t>(out_.constants.size())});
  out_.constants.push_back(value);
}

void ExpressionBuilder::Variable(int feature) {
  roots_.push_back(static_cast<int>(out_.nodes.size()));
  out_.nodes.push_back(Node{Op::kVariable, 0, 1, feature});
}

void ExpressionBuilder::Operator(Op op) {
  const int arity = Arity(op);
  if (static_cast<int>(roots_.size()) < arity) {
    throw std::logic_error("ExpressionBuilder: operator without enough operands");
  }
  const int start = roots_[roots_.size() - arity];
  roots_.resize(roots_.size() - arity);
  const int length = static_cast<int>(out_.nodes.size()) - start + 1;
  roots_.push_back(start);
  out_.nodes.push_back(Node{op, static_cast<std::uint8_t>(arity),
                            static_cast<std::uint16_t>(std::min(length, 65535)), -1});
}

void ExpressionBuilder::CopyNode(const Expression& src, int i) {
  const Node& n = src.nodes[i];
  if (n.op == Op::kConstant) {
    Constant(src.constants[n.index]);
  } else if (n.op == Op::kVariable) {
    Variable(n.index);
  } else {
    Operator(n.op);
  }
}

void ExpressionBuilder::CopySubtree(const Expression& src, int i) {
  for (int k = src.SubtreeBegin(i); k <= i; ++k) CopyNode(src, k);
}

Expression ExpressionBuilder::Build() {
  if (roots_.size() != 1) throw std::logic_error("ExpressionBuilder: not a single tree");
  roots_.clear();
  return std::move(out_);
}

Expression ReplaceSubtree(const Expression& e, int i, const Expression& replacement, int r) {
  ExpressionBuilder b;
  b.Reserve(e.size() + replacement.size(), e.constants.size() + replacement.constants.size());
  const int begin = e.SubtreeBegin(i);
  for (int k = 0; k < begin; ++k) b.CopyNode(e, k);
  b.CopySubtree(replacement, r);
  for (int k = i + 1; k < e.size(); ++k) b.CopyNode(e, k);
  return b.Build();
}

Expression Subtree(const Expression& e, int i) {
  ExpressionBuilder b;
  b.CopySubtree(e, i);
  return b.Build();
}

// ---------------------------------------------------------------------------------------------
// Analysis

bool IsWellFormed(const Expression& e, int num_features, std::string* error) {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (e.nodes.empty()) return fail("empty expression");
  std::vector<int> lengths;
  for (int i = 0; i < e.size(); ++i) {
    const Node& n = e.nodes[i];
    if (static_cast<int>(n.op) >= kNumOps)
      return fail("node " + std::to_string(i) + ": bad opcode");
    if (n.arity != Arity(n.op)) {
      return fail("node " + std::to_string(i) + ": arity " + std::to_string(n.arity) +
                  " does not match operator '" + Name(n.op) + "'");
    }
    int length = 1;
    if (static_cast<int>(lengths.size()) < n.arity) {
      return fail("node " + std::to_string(i) + ": operator without enough operands");
    }
    for (int k = 0; k < n.arity; ++k) {
      length += lengths.back();
      lengths.pop_back();
    }
    if (n.length != length) {
      return fail("node " + std::to_string(i) + ": subtree length " + std::to_string(n.length) +
                  ", expected " + std::to_string(length));
    }
    if (n.op == Op::kVariable && (n.index < 0 || (num_features >= 0 && n.index >= num_features))) {
      return fail("node " + std::to_string(i) + ": feature index " + std::to_string(n.index) +
                  " out of range");
    }
    if (n.op == Op::kConstant && (n.index < 0 || n.index >= static_cast<int>(e.constants.size()))) {
      return fail("node " + std::to_string(i) + ": constant index " + std::to_string(n.index) +
                  " out of range");
    }
    if (n.arity > 0 && n.index != -1) {
      return fail("node " + std::to_string(i) + ": operator with an index");
    }
    lengths.push_back(length);
  }
  if (lengths.size() != 1)
    return fail("expression has " + std::to_string(lengths.size()) + " roots");
  return true;
}

int Complexity(const Expression& e, int i, const ComplexityWeights& w) {
  double c = 0;
  for (int k = e.SubtreeBegin(i); k <= i; ++k) {
    const Op op = e.nodes[k].op;
    c += op == Op::kConstant   ? w.constant
         : op == Op::kVariable ? w.variable
                               : w.op[static_cast<int>(op)];
  }
  return static_cast<int>(std::lround(c));
}

int Complexity(const Expression& e, const ComplexityWeights& w) {
  return e.empty() ? 0 : Complexity(e, e.size() - 1, w);
}

int Depth(const Expression& e) {
  std::vector<int> depth;
  int best = 0;
  for (const Node& n : e.nodes) {
    int d = 1;
    for (int k = 0; k < n.arity; ++k) {
      d = std::max(d, depth.back() + 1);
      depth.pop_back();
    }
    depth.push_back(d);
    best = std::max(best, d);
  }
  return depth.empty() ? 0 : depth.back();
}

int NumConstants(const Expression& e) {
  int c = 0;
  for (const Node& n : e.nodes) c += n.op == Op::kConstant;
  return c;
}

bool HasVariables(const Expression& e, int i) {
  for (int k = e.SubtreeBegin(i); k <= i; ++k) {
    if (e.nodes[k].op == Op::kVariable) return true;
  }
  return false;
}

int StackDepth(const Expression& e) {
  int sp = 0, best = 0;
  for (const Node& n : e.nodes) {
    sp += 1 - n.arity;
    best = std::max(best, sp);
  }
  return best;
}

// ---------------------------------------------------------------------------------------------
// Printing

// The one formatter (srmpc/common/format.h), under the name the expression API has always had.
std::string FormatNumber(double v) { return srmpc::FormatNumber(v); }

namespace {

std::string VarName(const std::vector<std::string>& names, int f) {
  if (f >= 0 && f < static_cast<int>(names.size())) return names[f];
  std::string s(1, 'x');
  s += std::to_string(f);
  return s;
}

int Precedence(Op op) {
  switch (op) {
    case Op::kAdd:
    case Op::kSub:
      return 1;
    case Op::kMul:
    case Op::kDiv:
      return 2;
    case Op::kPow:
      return 3;
    default:
      return 4;  // functions and leaves bind tightest
  }
}

// Infix string of subtree i and its precedence.
std::string Infix(const Expression& e, int i, const std::vector<std::string>& names) {
  const Node& n = e.nodes[i];
  if (n.op == Op::kConstant) return FormatNumber(e.constants[n.index]);
  if (n.op == Op::kVariable) return VarName(names, n.index);
  if (n.arity == 1) {
    const std::string a = Infix(e, i - 1, names);
    if (n.op == Op::kNeg) {
      const Op c = e.nodes[i - 1].op;
      const bool simple =
          Precedence(c) >= 4 && !(c == Op::kConstant && e.constants[e.nodes[i - 1].index] < 0);
      return simple ? "-" + a : "-(" + a + ")";
    }
    return std::string(Info(n.op).name) + "(" + a + ")";
  }
  const int li = e.Child(i, 0), ri = e.Child(i, 1);
  const int p = Precedence(n.op);
  auto wrap = [&](int c, bool right) {
    std::string s = Infix(e, c, names);
    const Node& cn = e.nodes[c];
    const int cp = Precedence(cn.op);
    // A right child of equal precedence is always parenthesized, even for + and *: floating-point
    // a + (b + c) differs from (a + b) + c, and ParseInfix must rebuild exactly this tree.
    bool paren = cp < p || (cp == p && (right || n.op == Op::kPow));
    if (cn.op == Op::kConstant && e.constants[cn.index] < 0) paren = true;
    if (cn.op == Op::kNeg) paren = true;
    return paren ? "(" + s + ")" : s;
  };
  return wrap(li, false) + " " + Info(n.op).infix + " " + wrap(ri, true);
}

std::string LatexVar(const std::vector<std::string>& names, int f) {
  const std::string name = VarName(names, f);
  // x0 -> x_{0}; H_t0 -> H_{t0}; anything else is set upright with escaped underscores.
  const auto us = name.find('_');
  if (us != std::string::npos && name.find('_', us + 1) == std::string::npos && us > 0) {
    return name.substr(0, us) + "_{" + name.substr(us + 1) + "}";
  }
  if (name.size() >= 2 && std::isalpha(static_cast<unsigned char>(name[0])) &&
      std::all_of(name.begin() + 1, name.end(),
                  [](char c) { return std::isdigit(static_cast<unsigned char>(c)); })) {
    return name.substr(0, 1) + "_{" + name.substr(1) + "}";
  }
  std::string out;
  for (char c : name) {
    if (c == '_')
      out += "\\_";
    else
      out += c;
  }
  return name.size() == 1 ? out : "\\mathrm{" + out + "}";
}

std::string LatexNumber(double v) {
  std::string s = FormatNumber(v);
  const auto epos = s.find('e');
  if (epos == std::string::npos) return s;
  std::string mant = s.substr(0, epos);
  int ex = std::stoi(s.substr(epos + 1));
  return mant + " \\cdot 10^{" + std::to_string(ex) + "}";
}

std::string Latex(const Expression& e, int i, const std::vector<std::string>& names) {
  const Node& n = e.nodes[i];
  if (n.op == Op::kConstant) return LatexNumber(e.constants[n.index]);
  if (n.op == Op::kVariable) return LatexVar(names, n.index);
  auto paren = [](const std::string& s) { return "\\left(" + s + "\\right)"; };
  if (n.arity == 1) {
    const std::string a = Latex(e, i - 1, names);
    const bool leaf = e.nodes[i - 1].arity == 0 && !(e.nodes[i - 1].op == Op::kConstant &&
                                                     e.constants[e.nodes[i - 1].index] < 0);
    switch (n.op) {
      case Op::kNeg:
        return "-" + (leaf ? a : paren(a));
      case Op::kSin:
        return "\\sin" + paren(a);
      case Op::kCos:
        return "\\cos" + paren(a);
      case Op::kTan:
        return "\\tan" + paren(a);
      case Op::kSinh:
        return "\\sinh" + paren(a);
      case Op::kCosh:
        return "\\cosh" + paren(a);
      case Op::kTanh:
        return "\\tanh" + paren(a);
      case Op::kExp:
        return "e^{" + a + "}";
      case Op::kLog:
        return "\\log" + paren(a);
      case Op::kSqrt:
        return "\\sqrt{" + a + "}";
      case Op::kAbs:
        return "\\left|" + a + "\\right|";
      case Op::kInv:
        return "\\frac{1}{" + a + "}";
      case Op::kSquare:
        return (leaf ? a : paren(a)) + "^{2}";
      case Op::kCube:
        return (leaf ? a : paren(a)) + "^{3}";
      case Op::kQuart:
        return (leaf ? a : paren(a)) + "^{4}";
      case Op::kSign:
        return "\\operatorname{sign}" + paren(a);
      default:
        return a;
    }
  }
  const int li = e.Child(i, 0), ri = e.Child(i, 1);
  const std::string a = Latex(e, li, names), b = Latex(e, ri, names);
  auto needs = [&](int c, int p) {
    const Node& cn = e.nodes[c];
    return Precedence(cn.op) < p || cn.op == Op::kNeg ||
           (cn.op == Op::kConstant && e.constants[cn.index] < 0);
  };
  switch (n.op) {
    case Op::kAdd:
      return a + " + " + (needs(ri, 1) && e.nodes[ri].op != Op::kAdd ? paren(b) : b);
    case Op::kSub:
      return a + " - " + (needs(ri, 2) ? paren(b) : b);
    case Op::kMul:
      return (needs(li, 2) ? paren(a) : a) + " \\cdot " + (needs(ri, 2) ? paren(b) : b);
    case Op::kDiv:
      return "\\frac{" + a + "}{" + b + "}";
    case Op::kPow:
      return "{" + (e.nodes[li].arity == 0 && !needs(li, 4) ? a : paren(a)) + "}^{" + b + "}";
    default:
      return a;
  }
}

}  // namespace

std::string ToInfix(const Expression& e, const std::vector<std::string>& names) {
  return e.empty() ? "" : Infix(e, e.size() - 1, names);
}

std::string ToLatex(const Expression& e, const std::vector<std::string>& names) {
  return e.empty() ? "" : Latex(e, e.size() - 1, names);
}

Expression MakeConstant(double v) {
  ExpressionBuilder b;
  b.Constant(v);
  return b.Build();
}

Expression MakeVariable(int feature) {
  ExpressionBuilder b;
  b.Variable(feature);
  return b.Build();
}

Expression MakeUnary(Op op, const Expression& a) {
  ExpressionBuilder b;
  b.CopySubtree(a, a.size() - 1);
  b.Operator(op);
  return b.Build();
}

Expression MakeBinary(Op op, const Expression& a, const Expression& c) {
  ExpressionBuilder b;
  b.CopySubtree(a, a.size() - 1);
  b.CopySubtree(c, c.size() - 1);
  b.Operator(op);
  return b.Build();
}

}  // namespace srmpc::sr
