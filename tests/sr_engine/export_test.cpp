// Exporters: the generated C is compiled with the system compiler inside the test, loaded with
// dlopen and compared with the interpreter (EvaluateRow, ValueAndGradient) on random points; the
// sympy string is read back by sympy (when python3 has it) and evaluated independently.
#include "srmpc/sr_engine/export.h"

#include <dlfcn.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "mutation.h"
#include "srmpc/common/error.h"
#include "srmpc/common/random.h"
#include "srmpc/sr_engine/interpreter.h"
#include "srmpc/sr_engine/parser.h"

namespace srmpc::sr {
namespace {

const std::vector<std::string> kNames = {"H_t1", "f_t0", "zc_t1"};

// Random trees over every operator, with constants that hit the special cases of the operators
// (zero, integers for pow of a negative base, signs).
std::vector<Expression> RandomExpressions(int count, std::uint64_t seed, bool with_pow) {
  SearchOptions o;
  o.binary_operators = {"+", "-", "*", "/"};
  if (with_pow) o.binary_operators.push_back("pow");
  o.unary_operators = {"neg", "sin",  "cos", "tan", "sinh",   "cosh", "tanh",  "exp",
                       "log", "sqrt", "abs", "inv", "square", "cube", "quart", "sign"};
  const internal::Grammar g(o, 3);
  Rng rng(seed);
  std::vector<Expression> out;
  for (int k = 0; k < count; ++k) {
    Expression e = g.RandomTree(rng, 1 + rng.Int(12));
    for (double& c : e.constants) {
      const double u = rng.Uniform();
      c = u < 0.05 ? 0.0
                   : (u < 0.25 ? static_cast<double>(rng.Int(7) - 3) : (rng.Uniform() - 0.5) * 6);
    }
    out.push_back(std::move(e));
  }
  return out;
}

bool Close(double a, double b, double rel) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  if (std::isinf(a) || std::isinf(b)) return a == b;
  return std::abs(a - b) <= rel * std::max(std::abs(a), std::abs(b));
}

bool HaveCompiler() { return std::system("cc --version > /dev/null 2>&1") == 0; }

TEST(SrExport, CompiledCMatchesTheInterpreter) {
  if (!HaveCompiler()) GTEST_SKIP() << "no C compiler (cc) on PATH; skipping the compiled-C check";
  std::vector<Expression> exprs = RandomExpressions(150, 11, true);
  // Hand-typed models with every feature, as a user would export them.
  exprs.push_back(ParseInfix(
      "|H_t1 + (sin((f_t0 - 0.2) * exp(-sin(zc_t1)^2)) - sin(0.32 * zc_t1)) * 0.83|", kNames));
  exprs.push_back(ParseInfix(
      "sign(zc_t1) * cube(f_t0) / quart(H_t1 - 1) + inv(tanh(zc_t1)) - pow(-2, f_t0)", kNames));
  exprs.push_back(
      ParseInfix("pow(H_t1, 3) + pow(0 * H_t1, zc_t1) + pow(0 * f_t0, 1) + pow(-0.0, 2)", kNames));
  exprs.push_back(ParseInfix("-1.5", kNames));  // no variable at all
  std::ostringstream src;
  for (std::size_t k = 0; k < exprs.size(); ++k)
    src << ToCFunction(exprs[k], kNames, "m" + std::to_string(k)) << "\n";
  test::TempDir dir;
  {
    std::ofstream f(dir / "models.c");
    f << src.str();
  }
  // -Werror with -Wall -Wextra -pedantic -std=c99: the source is clean, standalone C99.
  const std::string cmd =
      "cc -std=c99 -O2 -shared -fPIC -ffp-contract=off -Wall -Wextra -pedantic -Werror -o '" +
      (dir / "models.so").string() + "' '" + (dir / "models.c").string() + "' -lm 2> '" +
      (dir / "cc.log").string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << test::ReadFile(dir / "cc.log");
  void* lib = dlopen((dir / "models.so").c_str(), RTLD_NOW | RTLD_LOCAL);
  ASSERT_NE(lib, nullptr) << dlerror();
  using ValueFn = double (*)(const double*);
  using GradFn = double (*)(const double*, double*);
  Rng rng(3);
  int finite_values = 0, exact_values = 0, compared = 0;
  for (std::size_t k = 0; k < exprs.size(); ++k) {
    const std::string name = "m" + std::to_string(k);
    auto value = reinterpret_cast<ValueFn>(dlsym(lib, name.c_str()));
    auto grad = reinterpret_cast<GradFn>(dlsym(lib, (name + "_grad").c_str()));
    ASSERT_NE(value, nullptr);
    ASSERT_NE(grad, nullptr);
    for (int p = 0; p < 20; ++p) {
      double x[3];
      for (double& v : x) v = rng.Uniform() < 0.05 ? 0.0 : (rng.Uniform() - 0.5) * 6;
      const double want = EvaluateRow(exprs[k], x);
      double want_g[3], got_g[3];
      const double want_vg = ValueAndGradient(exprs[k], x, 3, want_g);
      const double got = value(x);
      const double got_vg = grad(x, got_g);
      ++compared;
      finite_values += std::isfinite(want);
      exact_values += got == want;
      ASSERT_TRUE(Close(got, want, 1e-12))
          << ToInfix(exprs[k], kNames) << " at " << x[0] << "," << x[1] << "," << x[2] << ": C "
          << got << " vs " << want;
      ASSERT_TRUE(Close(got_vg, want_vg, 1e-12))
          << ToInfix(exprs[k], kNames) << ": " << got_vg << " vs " << want_vg;
      for (int f = 0; f < 3; ++f) {
        ASSERT_TRUE(Close(got_g[f], want_g[f], 1e-12))
            << ToInfix(exprs[k], kNames) << " d/d" << kNames[f] << " at " << x[0] << "," << x[1]
            << "," << x[2] << ": C " << got_g[f] << " vs " << want_g[f];
      }
    }
  }
  dlclose(lib);
  // The comparison was not vacuous: most values are finite numbers, and most agree to the bit. The
  // others (about 20 %, all in trees with constant-only subtrees) differ in the last bits because
  // the C compiler folds those subtrees with correctly rounded arithmetic where glibc is 1 ulp off.
  EXPECT_GT(finite_values, compared / 3);
  EXPECT_GT(exact_values, compared * 7 / 10);
}

TEST(SrExport, GradientIsTheDerivative) {
  // Independent of the interpreter: a known model and its analytic gradient.
  if (!HaveCompiler()) GTEST_SKIP() << "no C compiler (cc) on PATH";
  const Expression e = ParseInfix("H_t1^2 * sin(f_t0) + exp(zc_t1) / H_t1", kNames);
  test::TempDir dir;
  {
    std::ofstream f(dir / "m.c");
    f << ToCFunction(e, kNames, "model");
  }
  const std::string cmd = "cc -std=c99 -O2 -shared -fPIC -o '" + (dir / "m.so").string() + "' '" +
                          (dir / "m.c").string() + "' -lm";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  void* lib = dlopen((dir / "m.so").c_str(), RTLD_NOW | RTLD_LOCAL);
  ASSERT_NE(lib, nullptr) << dlerror();
  auto grad = reinterpret_cast<double (*)(const double*, double*)>(dlsym(lib, "model_grad"));
  ASSERT_NE(grad, nullptr);
  const double x[3] = {1.7, 0.4, -0.3};
  double g[3];
  const double v = grad(x, g);
  EXPECT_NEAR(v, x[0] * x[0] * std::sin(x[1]) + std::exp(x[2]) / x[0], 1e-14);
  EXPECT_NEAR(g[0], 2 * x[0] * std::sin(x[1]) - std::exp(x[2]) / (x[0] * x[0]), 1e-13);
  EXPECT_NEAR(g[1], x[0] * x[0] * std::cos(x[1]), 1e-13);
  EXPECT_NEAR(g[2], std::exp(x[2]) / x[0], 1e-13);
  dlclose(lib);
}

TEST(SrExport, SympyStringStructure) {
  const std::vector<std::string> n = {"x0", "x[1]"};
  EXPECT_EQ(ToSympy(ParseInfix("|x0| + sign(x0)", n), n), "Abs(x0) + sign(x0)");
  EXPECT_EQ(ToSympy(ParseInfix("x0 ^ x[1]", n), n), "x0 ** x_1_");
  EXPECT_EQ(ToSympy(ParseInfix("square(x0) * inv(x0 - 1)", n), n), "((x0)**2) * (1/(x0 - 1))");
  EXPECT_EQ(ToSympy(ParseInfix("-2.5 * neg(x0)", n), n), "(-2.5) * (-(x0))");
  EXPECT_EQ(ToSympy(ParseInfix("x0 - (x0 - 1) - cube(x0) / quart(x0)", n), n),
            "(x0 - (x0 - 1)) - (((x0)**3) / ((x0)**4))");
  // Operands that are themselves operator results keep their own parentheses: x ** (1/(y)).
  EXPECT_EQ(ToSympy(ParseInfix("x0 ^ inv(x[1]) + neg(x0) ^ 2", n), n),
            "(x0 ** (1/(x_1_))) + ((-(x0)) ** 2)");
  EXPECT_EQ(ToSympy(ParseInfix("exp(inf) + nan", n), n), "exp(oo) + nan");
}

TEST(SrExport, SympyEvaluatesToTheSameValues) {
  // Debian's interpreter, where scripts/install_deps.sh puts python3-sympy (a python3 earlier on
  // PATH may be another installation without it).
  const std::string python =
      std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  if (std::system((python + " -c 'import sympy' > /dev/null 2>&1").c_str()) != 0) {
    GTEST_SKIP() << "python3 with sympy is not available; skipping the sympy evaluation";
  }
  const std::vector<Expression> exprs = RandomExpressions(40, 29, true);
  test::TempDir dir;
  Rng rng(8);
  std::vector<std::vector<double>> points;
  {
    // One line per (expression, point): the sympy string and the three values.
    std::ofstream f(dir / "cases.txt");
    for (const Expression& e : exprs) {
      for (int p = 0; p < 3; ++p) {
        std::vector<double> x = {0.1 + 1.9 * rng.Uniform(), 0.1 + 1.9 * rng.Uniform(),
                                 0.1 + 1.9 * rng.Uniform()};
        f << ToSympy(e, kNames) << "\t" << FormatNumber(x[0]) << "\t" << FormatNumber(x[1]) << "\t"
          << FormatNumber(x[2]) << "\n";
        points.push_back(x);
      }
    }
    std::ofstream py(dir / "eval.py");
    // sympy parses the string; mpmath at 30 digits evaluates what sympy understood (sympy's own
    // evalf takes minutes on some random trees).
    py << "import sys, sympy, mpmath\n"
          "mpmath.mp.dps = 30\n"
          "names = ['H_t1', 'f_t0', 'zc_t1']\n"
          "syms = [sympy.Symbol(n) for n in names]\n"
          "local = dict(zip(names, syms))\n"
          "for line in open(sys.argv[1]):\n"
          "    s, *xs = line.rstrip('\\n').split('\\t')\n"
          "    f = sympy.lambdify(syms, sympy.parse_expr(s, local_dict=local), 'mpmath')\n"
          "    try:\n"
          "        v = mpmath.mpc(f(*[mpmath.mpf(x) for x in xs]))\n"
          "        ok = mpmath.isfinite(v) and abs(v.imag) <= 1e-25 * (1 + abs(v.real))\n"
          "    except (ZeroDivisionError, OverflowError, ValueError):\n"
          "        ok = False\n"
          "    print(repr(float(v.real)) if ok else 'nan')\n";
  }
  const std::string cmd = "timeout 120 " + python + " '" + (dir / "eval.py").string() + "' '" +
                          (dir / "cases.txt").string() + "' > '" + (dir / "out.txt").string() +
                          "' 2> '" + (dir / "py.log").string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << test::ReadFile(dir / "py.log");
  std::istringstream out(test::ReadFile(dir / "out.txt"));
  int compared = 0;
  for (std::size_t k = 0; k < points.size(); ++k) {
    std::string line;
    ASSERT_TRUE(std::getline(out, line)) << "sympy printed fewer lines than cases";
    const Expression& e = exprs[k / 3];
    const double want = EvaluateRow(e, points[k].data());
    if (!std::isfinite(want) || std::abs(want) > 1e100)
      continue;  // NaN in the engine: sympy may go complex
    ASSERT_NE(line, "nan") << ToSympy(e, kNames) << " gave no real value; engine " << want;
    const double got = std::stod(line);
    ++compared;
    EXPECT_NEAR(got, want, 1e-9 * (1 + std::abs(want))) << ToSympy(e, kNames);
  }
  EXPECT_GT(compared, 40);  // most cases were compared
}

// Function names: C identifiers that are not reserved, keywords of C or C++, <math.h> names or
// the generated code's own identifiers. The accepted names below are close to refused ones
// (prefixes, suffixes, case); the code written with them compiles as C99 and as C++.
TEST(SrExport, FunctionNamesAreValidAndNeverBreakTheCode) {
  for (const char* bad :
       {"",         "2x",   "my-model", "a b",   "int",        "double",  "class", "template",
        "restrict", "bool", "sin",      "sinf",  "sinl",       "pow",     "exp",   "log1p",
        "j0",       "NAN",  "INFINITY", "isnan", "fpclassify", "FP_ZERO", "errno", "main",
        "x",        "g",    "t",        "s0",    "s12",        "d3",      "__m",   "_Model"}) {
    std::string why;
    EXPECT_FALSE(IsValidCFunctionName(bad, &why)) << bad;
    EXPECT_NE(why.find(std::string("'") + bad + "'"), std::string::npos) << why;
    EXPECT_THROW(ToCFunction(ParseInfix("x0 + 1", {"x0"}), {"x0"}, bad), Error) << bad;
  }
  const std::vector<std::string> good = {
      "H_t0_model", "_m",      "sin_model", "Sin",  "xx",      "s",         "d",
      "s0x",        "integer", "classify",  "pow2", "model_2", "sincosf_m", "INT"};
  std::ostringstream src;
  for (const std::string& name : good) {
    EXPECT_TRUE(IsValidCFunctionName(name)) << name;
    src << ToCFunction(ParseInfix("sign(x0) * pow(x0, 2) / (1 + x0)", {"x0"}), {"x0"}, name);
  }
  if (!HaveCompiler()) GTEST_SKIP() << "no C compiler (cc) on PATH; skipping the compile check";
  test::TempDir dir;
  std::ofstream(dir / "names.c") << src.str();
  const std::string log = (dir / "cc.log").string();
  const std::string c = "cc -std=c99 -Wall -Wextra -pedantic -Werror -c -o '" +
                        (dir / "names.o").string() + "' '" + (dir / "names.c").string() + "' 2> '" +
                        log + "'";
  ASSERT_EQ(std::system(c.c_str()), 0) << test::ReadFile(log);
  if (std::system("c++ --version > /dev/null 2>&1") == 0) {
    const std::string cxx = "c++ -x c++ -std=c++20 -Wall -Wextra -Werror -fsyntax-only '" +
                            (dir / "names.c").string() + "' 2> '" + log + "'";
    EXPECT_EQ(std::system(cxx.c_str()), 0) << test::ReadFile(log);
  }
}

TEST(SrExport, BadInputsAreErrors) {
  const Expression e = ParseInfix("x0 + x1", {"x0", "x1"});
  EXPECT_THROW(ToCFunction(e, {"x0", "x1"}, "2bad"), Error);
  EXPECT_THROW(ToCFunction(e, {"x0", "x1"}, "my-model"), Error);
  EXPECT_THROW(ToCFunction(e, {"x0"}, "model"), Error);  // feature 1 has no name
  EXPECT_THROW(ToSympy(e, {"x0"}), Error);
  EXPECT_THROW(ParseExportFormat("matlab"), Error);
  EXPECT_EQ(ParseExportFormat("c"), ExportFormat::kC);
  EXPECT_EQ(ExportExpression(e, {"x0", "x1"}, ExportFormat::kInfix), "x0 + x1\n");
  EXPECT_EQ(ExportExpression(e, {"x0", "x1"}, ExportFormat::kLatex),
            ToLatex(e, {"x0", "x1"}) + "\n");
}

}  // namespace
}  // namespace srmpc::sr
