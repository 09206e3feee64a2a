#include "srmpc/sr_engine/export.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <set>
#include <sstream>

#include "srmpc/common/error.h"
#include "srmpc/common/version.h"

namespace srmpc::sr {

namespace {

bool IsCIdentifier(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  for (char c : s) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  }
  return true;
}

// Words a generated function may not be named: the keywords of C (C99 to C23) and C++ (to
// C++20), the names <math.h> declares or defines (functions, with their f/l variants checked
// separately, and macros), and the identifiers the generated code itself uses (its parameters
// and locals), which the function's name would clash with or be shadowed by.
const std::set<std::string>& ReservedCNames() {
  static const std::set<std::string> names = {
      // C keywords
      "auto", "break", "case", "char", "const", "continue", "default", "do", "double", "else",
      "enum", "extern", "float", "for", "goto", "if", "inline", "int", "long", "register",
      "restrict", "return", "short", "signed", "sizeof", "static", "struct", "switch", "typedef",
      "union", "unsigned", "void", "volatile", "while", "alignas", "alignof", "bool", "false",
      "true", "nullptr", "static_assert", "thread_local", "typeof", "typeof_unqual", "constexpr",
      // C++ keywords and alternative tokens
      "and", "and_eq", "asm", "bitand", "bitor", "catch", "char8_t", "char16_t", "char32_t",
      "class", "compl", "concept", "consteval", "constinit", "const_cast", "co_await", "co_return",
      "co_yield", "decltype", "delete", "dynamic_cast", "explicit", "export", "friend", "mutable",
      "namespace", "new", "noexcept", "not", "not_eq", "operator", "or", "or_eq", "private",
      "protected", "public", "reinterpret_cast", "requires", "static_cast", "template", "this",
      "throw", "try", "typeid", "typename", "using", "virtual", "wchar_t", "xor", "xor_eq", "main",
      // <math.h> functions (double forms; the f and l forms are derived)
      "acos", "acosh", "asin", "asinh", "atan", "atan2", "atanh", "cbrt", "ceil", "copysign", "cos",
      "cosh", "erf", "erfc", "exp", "exp2", "expm1", "fabs", "fdim", "floor", "fma", "fmax", "fmin",
      "fmod", "frexp", "hypot", "ilogb", "ldexp", "lgamma", "llrint", "llround", "log", "log10",
      "log1p", "log2", "logb", "lrint", "lround", "modf", "nan", "nearbyint", "nextafter",
      "nexttoward", "pow", "remainder", "remquo", "rint", "round", "scalbln", "scalbn", "sin",
      "sinh", "sqrt", "tan", "tanh", "tgamma", "trunc", "j0", "j1", "jn", "y0", "y1", "yn", "gamma",
      "drem", "finite", "significand", "exp10", "pow10", "sincos",
      // <math.h> macros and types
      "fpclassify", "isfinite", "isinf", "isnan", "isnormal", "signbit", "isgreater",
      "isgreaterequal", "isless", "islessequal", "islessgreater", "isunordered", "float_t",
      "double_t", "NAN", "INFINITY", "HUGE_VAL", "HUGE_VALF", "HUGE_VALL", "FP_NAN", "FP_INFINITE",
      "FP_ZERO", "FP_SUBNORMAL", "FP_NORMAL", "FP_ILOGB0", "FP_ILOGBNAN", "FP_FAST_FMA",
      "FP_FAST_FMAF", "FP_FAST_FMAL", "MATH_ERRNO", "MATH_ERREXCEPT", "math_errhandling", "errno",
      // identifiers of the generated code
      "x", "g", "j", "t", "q", "p", "u"};
  return names;
}

// True when `name` is a <math.h> function's float or long double form (sinf, powl).
bool IsMathVariant(const std::string& name) {
  if (name.size() < 2 || (name.back() != 'f' && name.back() != 'l')) return false;
  return ReservedCNames().count(name.substr(0, name.size() - 1)) > 0;
}

// True for the generated code's stack slots s0, s1, ... and d0, d1, ...
bool IsStackSlot(const std::string& name) {
  return name.size() >= 2 && (name[0] == 's' || name[0] == 'd') &&
         std::all_of(name.begin() + 1, name.end(),
                     [](char c) { return std::isdigit(static_cast<unsigned char>(c)); });
}

// A C double literal that the compiler reads back to exactly v (C compilers round decimal
// literals correctly, and FormatNumber prints the shortest round-trip form).
std::string CNumber(double v) {
  if (std::isnan(v)) return "NAN";
  if (std::isinf(v)) return v > 0 ? "INFINITY" : "(-INFINITY)";
  std::string s = FormatNumber(v);
  // "-0" or "3" would be integer literals: -0 would even lose its sign.
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return v < 0 || std::signbit(v) ? "(" + s + ")" : s;
}

// Comment text must not close the comment.
std::string CommentSafe(std::string s) {
  for (std::size_t p = s.find("*/"); p != std::string::npos; p = s.find("*/", p))
    s.replace(p, 2, "* /");
  for (char& c : s) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  return s;
}

const char* CUnary(Op op) {
  switch (op) {
    case Op::kSin:
      return "sin";
    case Op::kCos:
      return "cos";
    case Op::kTan:
      return "tan";
    case Op::kSinh:
      return "sinh";
    case Op::kCosh:
      return "cosh";
    case Op::kTanh:
      return "tanh";
    case Op::kExp:
      return "exp";
    case Op::kLog:
      return "log";
    case Op::kSqrt:
      return "sqrt";
    case Op::kAbs:
      return "fabs";
    default:
      return nullptr;
  }
}

void CheckFeatures(const Expression& e, const std::vector<std::string>& names) {
  std::string err;
  if (!IsWellFormed(e, static_cast<int>(names.size()), &err)) {
    throw Error("export: the expression does not fit the " + std::to_string(names.size()) +
                " variable names: " + err);
  }
}

// Value code: the double interpreter (EvaluateRow) step by step on named stack slots.
void EmitValue(std::ostream& o, const Expression& e, const std::string& fn) {
  const int depth = std::max(1, StackDepth(e));
  o << "double " << fn << "(const double* x) {\n";
  o << "  double s0";
  for (int k = 1; k < depth; ++k) o << ", s" << k;
  o << ";\n  (void)x;\n";
  int sp = 0;
  for (const Node& n : e.nodes) {
    if (n.arity == 0) {
      o << "  s" << sp << " = "
        << (n.op == Op::kVariable ? "x[" + std::to_string(n.index) + "]"
                                  : CNumber(e.constants[n.index]))
        << ";\n";
      ++sp;
      continue;
    }
    if (n.arity == 1) {
      const std::string s = "s" + std::to_string(sp - 1);
      o << "  ";
      switch (n.op) {
        case Op::kNeg:
          o << s << " = -" << s << ";";
          break;
        case Op::kInv:
          o << s << " = 1.0 / " << s << ";";
          break;
        case Op::kSquare:
          o << s << " = " << s << " * " << s << ";";
          break;
        case Op::kCube:
          o << s << " = " << s << " * " << s << " * " << s << ";";
          break;
        case Op::kQuart:
          o << "{ const double t = " << s << " * " << s << "; " << s << " = t * t; }";
          break;
        case Op::kSign:
          o << s << " = " << fn << "_sign(" << s << ");";
          break;
        default:
          o << s << " = " << CUnary(n.op) << "(" << s << ");";
          break;
      }
      o << "  /* " << Name(n.op) << " */\n";
      continue;
    }
    const std::string a = "s" + std::to_string(sp - 2), b = "s" + std::to_string(sp - 1);
    if (n.op == Op::kPow) {
      o << "  " << a << " = pow(" << a << ", " << b << ");\n";
    } else {
      o << "  " << a << " = " << a << " " << Info(n.op).infix << " " << b << ";\n";
    }
    --sp;
  }
  o << "  return s0;\n}\n\n";
}

// Gradient code: forward mode with ceres::Jet's formulas (ValueAndGradient): slot k holds the
// value sk and the derivatives dk[0..nf).
// Writes one C statement "for (j = 0; j < N; ++j) body" of the gradient code.
struct GradientLoop {
  std::ostream& o;
  std::string n;  // number of fitted variables
  void operator()(const std::string& body) const {
    o << "  for (j = 0; j < " << n << "; ++j) " << body << "\n";
  }
};

// The value s and derivatives d[] of a unary node, in place, as ceres::Jet computes them.
void EmitUnaryGradient(std::ostream& o, const Node& n, const std::string& s, const std::string& d,
                       const std::string& fn, const GradientLoop& loop) {
  switch (n.op) {
    case Op::kNeg:
      o << "  " << s << " = -" << s << ";\n";
      loop(d + "[j] = -" + d + "[j];");
      break;
    case Op::kSin:
      o << "  const double t = cos(" << s << ");\n  " << s << " = sin(" << s << ");\n";
      loop(d + "[j] = t * " + d + "[j];");
      break;
    case Op::kCos:
      o << "  const double t = -sin(" << s << ");\n  " << s << " = cos(" << s << ");\n";
      loop(d + "[j] = t * " + d + "[j];");
      break;
    case Op::kTan:
      o << "  const double t = tan(" << s << ");\n  const double u = 1.0 + t * t;\n  " << s
        << " = t;\n";
      loop(d + "[j] = u * " + d + "[j];");
      break;
    case Op::kSinh:
      o << "  const double t = cosh(" << s << ");\n  " << s << " = sinh(" << s << ");\n";
      loop(d + "[j] = t * " + d + "[j];");
      break;
    case Op::kCosh:
      o << "  const double t = sinh(" << s << ");\n  " << s << " = cosh(" << s << ");\n";
      loop(d + "[j] = t * " + d + "[j];");
      break;
    case Op::kTanh:
      o << "  const double t = tanh(" << s << ");\n  const double u = 1.0 - t * t;\n  " << s
        << " = t;\n";
      loop(d + "[j] = u * " + d + "[j];");
      break;
    case Op::kExp:
      o << "  const double t = exp(" << s << ");\n  " << s << " = t;\n";
      loop(d + "[j] = t * " + d + "[j];");
      break;
    case Op::kLog:
      o << "  const double t = 1.0 / " << s << ";\n  " << s << " = log(" << s << ");\n";
      loop(d + "[j] = " + d + "[j] * t;");
      break;
    case Op::kSqrt:
      o << "  const double t = sqrt(" << s << ");\n  const double u = 1.0 / (2.0 * t);\n  " << s
        << " = t;\n";
      loop(d + "[j] = " + d + "[j] * u;");
      break;
    case Op::kAbs:
      o << "  const double t = copysign(1.0, " << s << ");\n  " << s << " = fabs(" << s << ");\n";
      loop(d + "[j] = t * " + d + "[j];");
      break;
    case Op::kInv:  // Jet(1) / a
      o << "  const double t = 1.0 / " << s << ";\n  const double q = 1.0 * t;\n  " << s
        << " = q;\n";
      loop(d + "[j] = (0.0 - q * " + d + "[j]) * t;");
      break;
    case Op::kSquare:
      o << "  const double a = " << s << ";\n  " << s << " = a * a;\n";
      loop(d + "[j] = a * " + d + "[j] + " + d + "[j] * a;");
      break;
    case Op::kCube:  // (a * a) * a
      o << "  const double a = " << s << ";\n  const double p = a * a;\n  " << s << " = p * a;\n";
      loop("{ const double dp = a * " + d + "[j] + " + d + "[j] * a; " + d + "[j] = p * " + d +
           "[j] + dp * a; }");
      break;
    case Op::kQuart:  // (a * a) * (a * a)
      o << "  const double a = " << s << ";\n  const double p = a * a;\n  " << s << " = p * p;\n";
      loop("{ const double dp = a * " + d + "[j] + " + d + "[j] * a; " + d +
           "[j] = p * dp + dp * p; }");
      break;
    case Op::kSign:
      o << "  " << s << " = " << fn << "_sign(" << s << ");\n";
      loop(d + "[j] = 0.0;");
      break;
    default:
      throw Error(std::string("export: no C code for operator ") + Name(n.op));
  }
}

// The binary node (a, b) -> a, with its derivatives da[] (db[] is popped), as ceres::Jet does.
void EmitBinaryGradient(std::ostream& o, const Node& n, const std::string& sa,
                        const std::string& da, const std::string& sb, const std::string& db,
                        const GradientLoop& loop) {
  switch (n.op) {
    case Op::kAdd:
      o << "  " << sa << " = " << sa << " + " << sb << ";\n";
      loop(da + "[j] = " + da + "[j] + " + db + "[j];");
      break;
    case Op::kSub:
      o << "  " << sa << " = " << sa << " - " << sb << ";\n";
      loop(da + "[j] = " + da + "[j] - " + db + "[j];");
      break;
    case Op::kMul:
      loop(da + "[j] = " + sa + " * " + db + "[j] + " + da + "[j] * " + sb + ";");
      o << "  " << sa << " = " << sa << " * " << sb << ";\n";
      break;
    case Op::kDiv:  // ceres: q = a * (1 / b), dq = (da - q db) / b
      o << "  const double t = 1.0 / " << sb << ";\n  const double q = " << sa << " * t;\n";
      loop(da + "[j] = (" + da + "[j] - q * " + db + "[j]) * t;");
      o << "  " << sa << " = q;\n";
      break;
    case Op::kPow:  // ceres::pow(Jet, Jet) and its special cases
      o << "  if (fpclassify(" << sa << ") == FP_ZERO && " << sb << " >= 1) {\n";
      o << "    if (" << sb << " > 1) {\n      " << sa << " = 0.0;\n  ";
      loop(da + "[j] = 0.0;");
      o << "    } /* else: 0^1, the value and derivative of the base */\n";
      o << "  } else if (" << sa << " < 0 && " << sb << " == floor(" << sb << ")) {\n";
      o << "    const double t = " << sb << " * pow(" << sa << ", " << sb << " - 1.0);\n";
      o << "    " << sa << " = pow(" << sa << ", " << sb << ");\n  ";
      loop("{ " + da + "[j] = t * " + da + "[j]; if (" + db + "[j] != 0.0) " + da + "[j] = NAN; }");
      o << "  } else {\n";
      o << "    const double p = pow(" << sa << ", " << sb << ");\n";
      o << "    const double t = " << sb << " * pow(" << sa << ", " << sb << " - 1.0);\n";
      o << "    const double u = p * log(" << sa << ");\n  ";
      loop(da + "[j] = t * " + da + "[j] + u * " + db + "[j];");
      o << "    " << sa << " = p;\n  }\n";
      break;
    default:
      throw Error(std::string("export: no C code for operator ") + Name(n.op));
  }
}

void EmitGradient(std::ostream& o, const Expression& e, const std::string& fn, int nf) {
  o << "double " << fn << "_grad(const double* x, double* g) {\n";
  if (nf == 0) {
    // ValueAndGradient evaluates in plain doubles when there is nothing to differentiate.
    o << "  (void)g;\n  return " << fn << "(x);\n}\n";
    return;
  }
  const int depth = std::max(1, StackDepth(e));
  const std::string N = std::to_string(nf);
  o << "  double s0";
  for (int k = 1; k < depth; ++k) o << ", s" << k;
  o << ";\n  double d0[" << N << "]";
  for (int k = 1; k < depth; ++k) o << ", d" << k << "[" << N << "]";
  o << ";\n  int j;\n  (void)x;\n";
  const GradientLoop loop{o, N};
  int sp = 0;
  for (const Node& n : e.nodes) {
    const std::string k = std::to_string(n.arity == 0 ? sp : sp - 1);
    const std::string s = "s" + k, d = "d" + k;
    if (n.arity == 0) {
      if (n.op == Op::kVariable) {
        o << "  " << s << " = x[" << n.index << "];\n";
        loop(d + "[j] = 0.0;");
        o << "  " << d << "[" << n.index << "] = 1.0;\n";
      } else {
        o << "  " << s << " = " << CNumber(e.constants[n.index]) << ";\n";
        loop(d + "[j] = 0.0;");
      }
      ++sp;
      continue;
    }
    o << "  { /* " << Name(n.op) << " */\n";
    if (n.arity == 1) {
      EmitUnaryGradient(o, n, s, d, fn, loop);
    } else {
      const std::string ka = std::to_string(sp - 2), kb = std::to_string(sp - 1);
      EmitBinaryGradient(o, n, "s" + ka, "d" + ka, "s" + kb, "d" + kb, loop);
      --sp;
    }
    o << "  }\n";
  }
  o << "  for (j = 0; j < " << N << "; ++j) g[j] = d0[j];\n  return s0;\n}\n";
}

std::string PyName(const std::string& name) {
  std::string s = name;
  for (char& c : s) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) c = '_';
  }
  if (s.empty() || std::isdigit(static_cast<unsigned char>(s[0]))) s = "_" + s;
  return s;
}

std::string PyNumber(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "oo" : "(-oo)";
  const std::string s = FormatNumber(v);
  return v < 0 ? "(" + s + ")" : s;
}

std::string Sympy(const Expression& e, int i, const std::vector<std::string>& names) {
  const Node& n = e.nodes[i];
  if (n.op == Op::kConstant) return PyNumber(e.constants[n.index]);
  if (n.op == Op::kVariable) return PyName(names[n.index]);
  if (n.arity == 1) {
    const std::string a = Sympy(e, i - 1, names);
    switch (n.op) {
      case Op::kNeg:
        return "-(" + a + ")";
      case Op::kAbs:
        return "Abs(" + a + ")";
      case Op::kInv:
        return "1/(" + a + ")";
      case Op::kSquare:
        return "(" + a + ")**2";
      case Op::kCube:
        return "(" + a + ")**3";
      case Op::kQuart:
        return "(" + a + ")**4";
      default:
        return std::string(Name(n.op)) + "(" + a + ")";  // sin, cos, ..., exp, log, sqrt, sign
    }
  }
  // Operands that print with a top-level operator (-(a), 1/(a), (a)**2, a + b) are wrapped, so
  // that Python's precedence (** binds tighter than unary minus and /) cannot regroup them.
  auto operand = [&](int c) {
    const Op op = e.nodes[c].op;
    const bool bare =
        e.nodes[c].arity == 0 || (e.nodes[c].arity == 1 && op != Op::kNeg && op != Op::kInv &&
                                  op != Op::kSquare && op != Op::kCube && op != Op::kQuart);
    const std::string s = Sympy(e, c, names);
    return bare ? s : "(" + s + ")";
  };
  const std::string a = operand(e.Child(i, 0)), b = operand(e.Child(i, 1));
  const std::string op = n.op == Op::kPow ? "**" : Info(n.op).infix;
  return a + " " + op + " " + b;
}

}  // namespace

bool IsValidCFunctionName(const std::string& name, std::string* why) {
  const auto fail = [&](const std::string& m) {
    if (why) *why = "'" + name + "' " + m;
    return false;
  };
  if (!IsCIdentifier(name)) return fail("is not a C identifier ([A-Za-z_][A-Za-z0-9_]*)");
  if (name.size() > 200) return fail("is longer than 200 characters");
  // C reserves every identifier that starts with two underscores or an underscore and a
  // capital letter for the implementation.
  if (name[0] == '_' && (name[1] == '_' || std::isupper(static_cast<unsigned char>(name[1])))) {
    return fail("is reserved in C (it starts with __ or _ and a capital letter)");
  }
  if (ReservedCNames().count(name) || IsMathVariant(name) || IsStackSlot(name)) {
    return fail(
        "is a C or C++ keyword, a <math.h> name or a name the generated code uses; "
        "choose another, e.g. '" +
        name + "_model'");
  }
  return true;
}

std::string ToCFunction(const Expression& e, const std::vector<std::string>& names,
                        const std::string& function_name) {
  std::string why;
  if (!IsValidCFunctionName(function_name, &why)) throw Error("export: function name " + why);
  if (e.empty()) throw Error("export: empty expression");
  CheckFeatures(e, names);
  const std::string& fn = function_name;
  const int nf = static_cast<int>(names.size());
  std::ostringstream o;
  o << "/* Generated by " << kProducer
    << " (srmpc front export --format c). Standalone C99: needs only\n"
    << " * <math.h>; link with -lm. For bit-exact agreement with srmpc on targets with fused\n"
    << " * multiply-add, compile with -ffp-contract=off.\n"
    << " *\n"
    << " *   " << fn << "(x)         value of the model\n"
    << " *   " << fn << "_grad(x, g) value, and g[i] = d value / d x[i] for i < " << nf << "\n"
    << " *\n"
    << " * Model: " << CommentSafe(ToInfix(e, names)) << "\n"
    << " * Inputs:\n";
  for (int f = 0; f < nf; ++f) o << " *   x[" << f << "] = " << CommentSafe(names[f]) << "\n";
  o << " * No protected operators: NaN and Inf propagate as in srmpc (a non-finite result means "
       "the\n"
    << " * model is outside its domain). */\n"
    << "#include <math.h>\n\n"
    << "double " << fn << "(const double* x);\n"
    << "double " << fn << "_grad(const double* x, double* g);\n\n";
  bool uses_sign = false;
  for (const Node& n : e.nodes) uses_sign = uses_sign || n.op == Op::kSign;
  if (uses_sign) {  // emitted only when used, so that -Wall stays quiet about an unused function
    o << "/* sign(0) = 0, sign(NaN) = NaN; the derivative of sign is taken as 0. */\n"
      << "static double " << fn << "_sign(double v) {\n"
      << "  return v > 0 ? 1.0 : (v < 0 ? -1.0 : (v == 0 ? 0.0 : v));\n}\n\n";
  }
  EmitValue(o, e, fn);
  EmitGradient(o, e, fn, nf);
  return o.str();
}

std::string ToSympy(const Expression& e, const std::vector<std::string>& names) {
  if (e.empty()) throw Error("export: empty expression");
  CheckFeatures(e, names);
  return Sympy(e, e.size() - 1, names);
}

ExportFormat ParseExportFormat(const std::string& name) {
  if (name == "c") return ExportFormat::kC;
  if (name == "latex") return ExportFormat::kLatex;
  if (name == "sympy") return ExportFormat::kSympy;
  if (name == "infix") return ExportFormat::kInfix;
  throw Error("unknown export format '" + name + "' (expected c, latex, sympy or infix)");
}

std::string ExportExpression(const Expression& e, const std::vector<std::string>& names,
                             ExportFormat format, const std::string& function_name) {
  switch (format) {
    case ExportFormat::kC:
      return ToCFunction(e, names, function_name);
    case ExportFormat::kLatex:
      CheckFeatures(e, names);
      return ToLatex(e, names) + "\n";
    case ExportFormat::kSympy:
      return ToSympy(e, names) + "\n";
    case ExportFormat::kInfix:
      CheckFeatures(e, names);
      return ToInfix(e, names) + "\n";
  }
  return "";
}

}  // namespace srmpc::sr
