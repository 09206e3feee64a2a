// ParseInfix: a faithful parse (ToInfix's output parses back to the identical tree), the paper's
// hand-written equations, the grammar's precedence facts, and every error kind with its column.
#include "srmpc/sr_engine/parser.h"

#include <bit>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mutation.h"
#include "srmpc/common/error.h"
#include "srmpc/common/random.h"
#include "srmpc/sr_engine/interpreter.h"

namespace srmpc::sr {
namespace {

const std::vector<std::string> kX = {"x0", "x1", "x2"};

double Eval(const std::string& text, const std::vector<double>& x = {0, 0, 0},
            const std::vector<std::string>& names = kX) {
  return EvaluateRow(ParseInfix(text, names), x.data());
}

bool SameBits(double a, double b) {
  return (std::isnan(a) && std::isnan(b)) ||
         std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

bool HasNegatedConstant(const Expression& e) {
  for (int i = 1; i < e.size(); ++i) {
    if (e.nodes[i].op == Op::kNeg && e.nodes[i - 1].op == Op::kConstant) return true;
  }
  return false;
}

TEST(SrParser, RoundTripOfRandomExpressionsIsExact) {
  SearchOptions o;
  o.binary_operators = {"+", "-", "*", "/", "pow"};
  o.unary_operators = {"neg", "sin",  "cos", "tan", "sinh",   "cosh", "tanh",  "exp",
                       "log", "sqrt", "abs", "inv", "square", "cube", "quart", "sign"};
  const internal::Grammar g(o, 3);
  Rng rng(2024);
  int structurally_equal = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    Expression e = g.RandomTree(rng, 1 + rng.Int(14));
    // Constants of every magnitude and sign, so that exponents, negative literals and
    // shortest round-trip forms are all exercised.
    for (double& c : e.constants) c = (rng.Uniform() - 0.5) * std::pow(10.0, rng.Int(41) - 20);
    const std::string text = ToInfix(e, kX);
    Expression p;
    ASSERT_NO_THROW(p = ParseInfix(text, kX)) << text;
    std::string err;
    ASSERT_TRUE(IsWellFormed(p, 3, &err)) << err << " in " << text;
    // Only neg(constant) may change shape: "-2.5" is read as the constant -2.5 (same value).
    if (!HasNegatedConstant(e)) {
      ASSERT_EQ(p, e) << text;
      ++structurally_equal;
    }
    // The printed form is a fixed point after one parse (neg(2.5) prints as "-2.5", which reads
    // back as the constant -2.5 and then prints the same).
    const std::string again = ToInfix(p, kX);
    EXPECT_EQ(ToInfix(ParseInfix(again, kX), kX), again);
    if (!HasNegatedConstant(e)) {
      EXPECT_EQ(again, text);
    }
    for (int k = 0; k < 5; ++k) {
      const double x[3] = {(rng.Uniform() - 0.5) * 8, (rng.Uniform() - 0.5) * 8,
                           (rng.Uniform() - 0.5) * 8};
      const double a = EvaluateRow(e, x), b = EvaluateRow(p, x);
      ASSERT_TRUE(SameBits(a, b)) << text << ": " << a << " vs " << b;
    }
  }
  EXPECT_GT(structurally_equal, 1000);  // the shape check really ran
}

TEST(SrParser, PrecedenceAndAssociativity) {
  EXPECT_EQ(Eval("2 - 3 - 4"), -5.0);
  EXPECT_EQ(Eval("64 / 4 / 2"), 8.0);
  EXPECT_EQ(Eval("2 + 3 * 4"), 14.0);
  EXPECT_EQ(Eval("2^3^2"), 512.0);  // right-associative
  EXPECT_EQ(Eval("2 ** 3 ** 2"), 512.0);
  EXPECT_EQ(Eval("-2^2"), -4.0);  // the minus applies to the power
  EXPECT_EQ(Eval("(-2)^2"), 4.0);
  EXPECT_EQ(Eval("2^-1"), 0.5);
  EXPECT_EQ(Eval("- -3"), 3.0);
  EXPECT_EQ(Eval("+3"), 3.0);
  EXPECT_EQ(Eval("2 * -3"), -6.0);
  EXPECT_EQ(Eval("1e-3"), 1e-3);
  EXPECT_EQ(Eval(".5"), 0.5);
  EXPECT_EQ(Eval("2.5E+2"), 250.0);
  EXPECT_EQ(Eval("|-3| + abs(-4)"), 7.0);
  EXPECT_EQ(Eval("||x0| - 5|", {-2, 0, 0}), 3.0);
  EXPECT_EQ(Eval("pow(2, 10)"), 1024.0);
  EXPECT_EQ(Eval("x0 * x1 + x2", {2, 3, 4}), 10.0);
  EXPECT_TRUE(std::isinf(Eval("inf")));
  EXPECT_TRUE(std::isnan(Eval("nan")));
}

TEST(SrParser, TheParseIsFaithful) {
  // a^2 stays a power; only square() is a square node.
  const Expression p = ParseInfix("x0^2", kX);
  EXPECT_EQ(p.nodes.back().op, Op::kPow);
  EXPECT_EQ(ParseInfix("square(x0)", kX).nodes.back().op, Op::kSquare);
  EXPECT_EQ(ParseInfix("p1(x0)", kX).nodes.back().op, Op::kSquare);  // PySR-style aliases
  EXPECT_EQ(ParseInfix("p3(x0)", kX).nodes.back().op, Op::kQuart);
  EXPECT_EQ(ParseInfix("ln(x0)", kX).nodes.back().op, Op::kLog);
  EXPECT_EQ(ParseInfix("neg(x0)", kX).nodes.back().op, Op::kNeg);
  EXPECT_EQ(ParseInfix("|x0|", kX).nodes.back().op, Op::kAbs);
  // -x * y is (-x) * y; -2.5 * x has a negative constant; x - 2 a binary minus.
  const Expression m = ParseInfix("-x0 * x1", kX);
  EXPECT_EQ(m, MakeBinary(Op::kMul, MakeUnary(Op::kNeg, MakeVariable(0)), MakeVariable(1)));
  EXPECT_EQ(ParseInfix("-2.5 * x0", kX), MakeBinary(Op::kMul, MakeConstant(-2.5), MakeVariable(0)));
  EXPECT_EQ(ParseInfix("x0 - 2", kX), MakeBinary(Op::kSub, MakeVariable(0), MakeConstant(2.0)));
  // Constants in leaf order.
  const Expression c = ParseInfix("0.1 * x0 + 0.2 * sin(0.3 + x1)", kX);
  EXPECT_EQ(c.constants, (std::vector<double>{0.1, 0.2, 0.3}));
  // Bracketed names: a single token when it is one of the names.
  const std::vector<std::string> hs = {"x[0]", "x[1]", "x[10]"};
  EXPECT_EQ(Eval("pow(x[0], 2) + x[10] - x[1]", {3, 1, 5}, hs), 13.0);
  // A name that is also a function name is a variable unless a '(' follows.
  EXPECT_EQ(Eval("sin + sin(0)", {2}, {"sin"}), 2.0);
}

// The paper's Tables tab:symb_models and tab:symb_models_zones, typed by hand, against the same
// formulas written directly in C++.
TEST(SrParser, PaperEquationsParseAndEvaluate) {
  const std::vector<std::string> n = {"H_t1", "qc_t1", "f_t0", "f_t1", "zc_t0", "zc_t1"};
  using std::abs, std::cos, std::cosh, std::exp, std::pow, std::sin, std::sinh, std::sqrt, std::tan;
  struct Case {
    const char* text;
    double (*direct)(double H, double q, double f0, double f1, double z0, double z1);
  };
  static double (*sign)(double) = [](double v) { return v > 0 ? 1.0 : (v < 0 ? -1.0 : 0.0); };
  const Case cases[] = {
      // single zone, H: nominal, model I, model II
      {"|H_t1 + (sin((f_t0 - f_t1) * exp(-sin(zc_t1)^2)) - sin(0.32 * (zc_t0 - zc_t1))) * 0.83|",
       [](double H, double, double f0, double f1, double z0, double z1) {
         return abs(H + (sin((f0 - f1) * exp(-pow(sin(z1), 2))) - sin(0.32 * (z0 - z1))) * 0.83);
       }},
      {"|H_t1 + (sin((f_t0 - f_t1) * exp(-sin(zc_t1)^2)) - 0.32 * (zc_t0 - zc_t1)) * 0.83|",
       [](double H, double, double f0, double f1, double z0, double z1) {
         return abs(H + (sin((f0 - f1) * exp(-pow(sin(z1), 2))) - 0.32 * (z0 - z1)) * 0.83);
       }},
      {"abs(H_t1 + (f_t0 - (f_t1 + f_t0 * exp(-zc_t0^2) * (zc_t0 - zc_t1))) * exp(-zc_t1))",
       [](double H, double, double f0, double f1, double z0, double z1) {
         return abs(H + (f0 - (f1 + f0 * exp(-pow(z0, 2)) * (z0 - z1))) * exp(-z1));
       }},
      // single zone, q_c: nominal, model I, model II (q_c(t) on the right-hand side read as
      // q_c(t-1))
      {"sin(zc_t0^0.58 * cos(sqrt(sin(cos(sqrt(f_t0) + 0.44)))^3))",
       [](double, double, double f0, double, double z0, double) {
         return sin(pow(z0, 0.58) * cos(pow(sqrt(sin(cos(sqrt(f0) + 0.44))), 3)));
       }},
      {"qc_t1 + ((sin(zc_t0) * sin(f_t0 - (-0.33))) - qc_t1) * |sign(zc_t0 - zc_t1)|",
       [](double, double q, double f0, double, double z0, double z1) {
         return q + ((sin(z0) * sin(f0 - (-0.33))) - q) * abs(sign(z0 - z1));
       }},
      {"qc_t1 + (-f_t1 + f_t0) * (sinh(tan(qc_t1)) + 0.40)^zc_t0 / cosh(tan(cos(f_t0^zc_t1)))",
       [](double, double q, double f0, double f1, double z0, double z1) {
         return q + (-f1 + f0) * pow(sinh(tan(q)) + 0.40, z0) / cosh(tan(cos(pow(f0, z1))));
       }},
      // zones, H: zone 1 .. 4
      {"H_t1 + sin((f_t0 - f_t1) * (cos(sqrt(zc_t1)) + tan(sign(f_t0 - f_t1)) * (zc_t1 - zc_t0)))",
       [](double H, double, double f0, double f1, double z0, double z1) {
         return H + sin((f0 - f1) * (cos(sqrt(z1)) + tan(sign(f0 - f1)) * (z1 - z0)));
       }},
      {"|0.27 * zc_t1 - 0.27 * zc_t0 + H_t1 + 0.83 * (-f_t1 + f_t0) * exp(-zc_t1^2)|",
       [](double H, double, double f0, double f1, double z0, double z1) {
         return abs(0.27 * z1 - 0.27 * z0 + H + 0.83 * (-f1 + f0) * exp(-pow(z1, 2)));
       }},
      {"(H_t1 - (zc_t0 - zc_t1) * H_t1) - ((f_t1 - f_t0) * sin((1.37 / 1.8)^zc_t0)^2)",
       [](double H, double, double f0, double f1, double z0, double z1) {
         return (H - (z0 - z1) * H) - ((f1 - f0) * pow(sin(pow(1.37 / 1.8, z0)), 2));
       }},
      {"H_t1 - (f_t1 - f_t0) / sinh(cosh((zc_t1 - f_t0) * exp(f_t1) + H_t1 - zc_t0))^2",
       [](double H, double, double f0, double f1, double z0, double z1) {
         return H - (f1 - f0) / pow(sinh(cosh((z1 - f0) * exp(f1) + H - z0)), 2);
       }},
      // zones, q_c: zone 1 .. 4
      {"(qc_t1 / sinh(sqrt(f_t1)) - sin((zc_t1 - zc_t0) * cos(sin(sqrt(sqrt(qc_t1)))))) * "
       "sinh(sqrt(f_t0))",
       [](double, double q, double f0, double f1, double z0, double z1) {
         return (q / sinh(sqrt(f1)) - sin((z1 - z0) * cos(sin(sqrt(sqrt(q)))))) * sinh(sqrt(f0));
       }},
      {"||qc_t1 + tan(sinh(f_t0 - f_t1)) * 0.29^1.13| + (zc_t0 - zc_t1) * sqrt(0.29)|",
       [](double, double q, double f0, double f1, double z0, double z1) {
         return abs(abs(q + tan(sinh(f0 - f1)) * pow(0.29, 1.13)) + (z0 - z1) * sqrt(0.29));
       }},
      {"sin(sinh(qc_t1) * sin(sin(zc_t0)) / sin(sin(zc_t1)) * exp((f_t0 - f_t1) / 0.81))",
       [](double, double q, double f0, double f1, double z0, double z1) {
         return sin(sinh(q) * sin(sin(z0)) / sin(sin(z1)) * exp((f0 - f1) / 0.81));
       }},
      {"exp(-((zc_t0 + sin(zc_t1) + cos(exp(zc_t1^3)))^f_t0 - f_t0)^2) * (sinh(zc_t0) + 0.05)",
       [](double, double, double f0, double, double z0, double z1) {
         return exp(-pow(pow(z0 + sin(z1) + cos(exp(pow(z1, 3))), f0) - f0, 2)) * (sinh(z0) + 0.05);
       }},
  };
  Rng rng(5);
  for (const Case& c : cases) {
    Expression e;
    ASSERT_NO_THROW(e = ParseInfix(c.text, n)) << c.text;
    for (int k = 0; k < 20; ++k) {
      double x[6];
      for (double& v : x) v = 0.2 + 0.7 * rng.Uniform();
      const double want = c.direct(x[0], x[1], x[2], x[3], x[4], x[5]);
      ASSERT_TRUE(std::isfinite(want)) << c.text;
      EXPECT_DOUBLE_EQ(EvaluateRow(e, x), want) << c.text;
    }
  }
}

// The 1-based column in the message and the caret on the third line must agree.
void ExpectError(const std::string& text, const std::string& what, int column,
                 const std::vector<std::string>& names = kX) {
  try {
    ParseInfix(text, names);
    ADD_FAILURE() << "no error for '" << text << "'";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
    const std::string at = "at column " + std::to_string(column);
    EXPECT_TRUE(msg.find(at + "\n") != std::string::npos ||
                msg.find(at + " (") != std::string::npos)
        << msg;
    const auto l1 = msg.find('\n'), l2 = msg.find('\n', l1 + 1);
    ASSERT_NE(l2, std::string::npos) << msg;
    EXPECT_EQ(msg.substr(l1 + 1, l2 - l1 - 1), "  " + text) << msg;
    const std::string caret = msg.substr(l2 + 1);
    EXPECT_EQ(caret, std::string(static_cast<std::size_t>(column + 1), ' ') + "^") << msg;
  }
}

TEST(SrParser, ErrorsPointAtTheOffendingCharacter) {
  ExpectError("2 * foo + 1", "unknown identifier 'foo'", 5);
  ExpectError("2 * foo + 1", "variables: x0, x1, x2", 5);
  ExpectError("(x0 + 1", "unbalanced parenthesis", 1);
  ExpectError("sin(x0 + 1", "unbalanced parenthesis", 4);
  ExpectError("x0 + 1)", "unbalanced parenthesis", 7);
  ExpectError("x0 * ", "missing operand", 6);
  ExpectError("x0 * * 2", "missing operand", 6);
  ExpectError("()", "missing operand", 2);
  ExpectError("", "missing operand", 1);
  ExpectError("x0 + foo(x1)", "unknown function 'foo'", 6);
  ExpectError("sin(x0, x1)", "wrong argument count: 'sin' takes 1 argument, got 2", 1);
  ExpectError("1 + pow(x0)", "wrong argument count: 'pow' takes 2 arguments, got 1", 5);
  ExpectError("cos()", "wrong argument count", 1);
  ExpectError("x0 x1", "missing operator", 4);
  ExpectError("2x0", "missing operator", 2);
  ExpectError("x0 # 1", "unexpected character '#'", 4);
  ExpectError("x0 + 1e+", "malformed number", 6);
  ExpectError("|x0 + 1", "unbalanced '|'", 1);
  ExpectError("x0 + 1|", "unbalanced '|'", 7);
  ExpectError("x1(2)", "'x1' is a variable, not a function", 1);
  ExpectError("sin + 1", "needs its arguments in parentheses", 1);
  ExpectError("x0 + 1e999", "out of the range", 6);
  ExpectError("x[3] + 1", "unknown identifier 'x[3]'", 1, {"x[0]", "x[1]"});
  std::string deep(600, '(');
  deep += "x0" + std::string(600, ')');
  try {
    ParseInfix(deep, kX);
    ADD_FAILURE() << "no error for deep nesting";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("nested deeper"), std::string::npos);
  }
}

}  // namespace
}  // namespace srmpc::sr
