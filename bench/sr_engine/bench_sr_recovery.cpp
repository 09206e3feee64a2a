// Exact-recovery benchmark of srmpc::sr_engine on standard symbolic-regression problems
// (Nguyen 1-12, Keijzer, AI Feynman) at a fixed wall-time budget per problem — the kind of
// held-out suite issue 4 says the engine is judged on. Problem list, sources, ranges and the
// measured results: docs/results/sr_engine.md.
//
//   bench_sr_recovery [--seconds S] [--threads N] [--filter REGEX] [--json OUT] [--seed K]
//                     [--rows N] [--options FILE] [--operator-set problem|common]
//                     [--stop-on-recovery] [--list] [--verbose]
//
// A problem counts as recovered when a front member has a test NMSE (MSE / variance of y on a
// separate test sample over the same ranges) below 1e-10. The search stops early on an exact
// training fit (early_stop_condition 1e-24); "t_rec" is the wall time of the first
// synchronisation point at which the hall of fame held a recovering member (or the whole run
// when only the final constant refit made it exact).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iterator>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "srmpc/common/atomic_file.h"
#include "srmpc/common/error.h"
#include "srmpc/common/json_io.h"
#include "srmpc/common/random.h"
#include "srmpc/sr_engine/dataset.h"
#include "srmpc/sr_engine/expression.h"
#include "srmpc/sr_engine/interpreter.h"
#include "srmpc/sr_engine/options.h"
#include "srmpc/sr_engine/pareto.h"
#include "srmpc/sr_engine/parser.h"
#include "srmpc/sr_engine/search.h"

namespace srmpc::sr {
namespace {

constexpr double kRecoveredNmse = 1e-10;
// Stricter level: an exact form with least-squares constants reaches ~1e-28, while the
// approximations that pass 1e-10 (Taylor tricks such as A*sin(y/A) ~ y - y^3/(6A^2), or
// 1/cos(u) for 1/sqrt(1 - u^2)) typically stay between 1e-22 and 1e-11.
constexpr double kExactNmse = 1e-20;
constexpr double kPi = 3.14159265358979323846;

// Operator sets. Nguyen: Uy et al. (2011). Keijzer's own set {+, *, 1/x, -x, sqrt} cannot
// express ln, sin or arcsinh exactly, so Keijzer problems use the Nguyen set plus sqrt (the
// usual choice when exact recovery, not approximation, is measured). Feynman: PySR-style
// arithmetic plus the functions the equations use.
enum class OpSet { kNguyen, kKeijzer, kFeynman };

std::vector<std::string> UnaryOps(OpSet s) {
  switch (s) {
    case OpSet::kNguyen:
      return {"sin", "cos", "exp", "log"};
    case OpSet::kKeijzer:
      return {"sin", "cos", "exp", "log", "sqrt"};
    case OpSet::kFeynman:
      return {"sin", "cos", "exp", "log", "sqrt", "square"};
  }
  return {};
}

// `--operator-set common`: one set for every problem, as SRBench runs its methods (binary
// + - * / and these unary operators), instead of each suite's own set above.
const std::vector<std::string> kCommonUnaryOps = {"sin", "cos", "exp", "log", "sqrt"};

// Sampling of one variable: uniform U[lo, hi] (step == 0) or the evenly spaced grid
// E[lo, hi, step] (1-D problems only).
struct Range {
  double lo = 0, hi = 1, step = 0;
};

struct Problem {
  const char* name;
  const char* suite;
  const char* formula;  // as published
  std::vector<std::string> vars;
  std::vector<Range> ranges;  // one per variable
  int train_rows;             // uniform sampling; ignored for a grid
  OpSet ops;
  // The true expression written with the operator set only (e.g. sqrt(x) = exp(log(x)/2) in
  // the Nguyen set) and in the most compact form we know (factored polynomials, e.g.
  // x + x^2 + x^3 + x^4 = (x^2 + 1)(x + 1)x, which the engine found itself), so that its
  // complexity is what the engine would have to find.
  const char* truth;
  std::function<double(const double*)> f;  // independent reference implementation
};

Range U(double lo, double hi) { return Range{lo, hi, 0}; }
Range E(double lo, double hi, double step) { return Range{lo, hi, step}; }

std::vector<Problem> Problems() {
  using V = const double*;
  const OpSet N = OpSet::kNguyen, K = OpSet::kKeijzer, F = OpSet::kFeynman;
  return {
      // --- Nguyen (Uy et al. 2011; ranges and sizes as tabulated by McDermott et al. 2012) ---
      {"Nguyen-1",
       "nguyen",
       "x^3 + x^2 + x",
       {"x"},
       {U(-1, 1)},
       20,
       N,
       "x*(1 + x*(1 + x))",
       [](V v) { return std::pow(v[0], 3) + std::pow(v[0], 2) + v[0]; }},
      {"Nguyen-2",
       "nguyen",
       "x^4 + x^3 + x^2 + x",
       {"x"},
       {U(-1, 1)},
       20,
       N,
       "(x*x + 1)*(x + 1)*x",
       [](V v) { return std::pow(v[0], 4) + std::pow(v[0], 3) + std::pow(v[0], 2) + v[0]; }},
      {"Nguyen-3",
       "nguyen",
       "x^5 + x^4 + x^3 + x^2 + x",
       {"x"},
       {U(-1, 1)},
       20,
       N,
       "x*(1 + x*(1 + x*(1 + x*(1 + x))))",
       [](V v) {
         double s = 0;
         for (int k = 1; k <= 5; ++k) s += std::pow(v[0], k);
         return s;
       }},
      {"Nguyen-4",
       "nguyen",
       "x^6 + x^5 + x^4 + x^3 + x^2 + x",
       {"x"},
       {U(-1, 1)},
       20,
       N,
       "x*(1 + x*(1 + x))*(1 + x*x*x)",
       [](V v) {
         double s = 0;
         for (int k = 1; k <= 6; ++k) s += std::pow(v[0], k);
         return s;
       }},
      {"Nguyen-5",
       "nguyen",
       "sin(x^2) cos(x) - 1",
       {"x"},
       {U(-1, 1)},
       20,
       N,
       "sin(x*x)*cos(x) - 1",
       [](V v) { return std::sin(v[0] * v[0]) * std::cos(v[0]) - 1; }},
      {"Nguyen-6",
       "nguyen",
       "sin(x) + sin(x + x^2)",
       {"x"},
       {U(-1, 1)},
       20,
       N,
       "sin(x) + sin(x + x*x)",
       [](V v) { return std::sin(v[0]) + std::sin(v[0] + v[0] * v[0]); }},
      {"Nguyen-7",
       "nguyen",
       "ln(x + 1) + ln(x^2 + 1)",
       {"x"},
       {U(0, 2)},
       20,
       N,
       "log((x + 1)*(x*x + 1))",
       [](V v) { return std::log(v[0] + 1) + std::log(v[0] * v[0] + 1); }},
      {"Nguyen-8",
       "nguyen",
       "sqrt(x)",
       {"x"},
       {U(0, 4)},
       20,
       N,
       "exp(log(x)/2)",
       [](V v) { return std::sqrt(v[0]); }},
      {"Nguyen-9",
       "nguyen",
       "sin(x) + sin(y^2)",
       {"x", "y"},
       {U(-1, 1), U(-1, 1)},
       100,
       N,
       "sin(x) + sin(y*y)",
       [](V v) { return std::sin(v[0]) + std::sin(v[1] * v[1]); }},
      {"Nguyen-10",
       "nguyen",
       "2 sin(x) cos(y)",
       {"x", "y"},
       {U(-1, 1), U(-1, 1)},
       100,
       N,
       "2*sin(x)*cos(y)",
       [](V v) { return 2 * std::sin(v[0]) * std::cos(v[1]); }},
      {"Nguyen-11",
       "nguyen",
       "x^y",
       {"x", "y"},
       {U(0, 1), U(0, 1)},
       100,
       N,
       "exp(y*log(x))",
       [](V v) { return std::pow(v[0], v[1]); }},
      {"Nguyen-12",
       "nguyen",
       "x^4 - x^3 + y^2/2 - y",
       {"x", "y"},
       {U(-1, 1), U(-1, 1)},
       100,
       N,
       "x*x*x*(x - 1) + y*(y/2 - 1)",
       [](V v) { return std::pow(v[0], 4) - std::pow(v[0], 3) + 0.5 * v[1] * v[1] - v[1]; }},
      // --- Keijzer (Keijzer 2003; numbering and ranges of McDermott et al. 2012) ---
      {"Keijzer-4",
       "keijzer",
       "x^3 e^-x cos(x) sin(x) (sin(x)^2 cos(x) - 1)",
       {"x"},
       {E(0, 10, 0.05)},
       0,
       K,
       "x*x*x/exp(x)*cos(x)*sin(x)*(sin(x)*sin(x)*cos(x) - 1)",
       [](V v) {
         const double x = v[0];
         return std::pow(x, 3) * std::exp(-x) * std::cos(x) * std::sin(x) *
                (std::pow(std::sin(x), 2) * std::cos(x) - 1);
       }},
      {"Keijzer-5",
       "keijzer",
       "30 x z / ((x - 10) y^2)",
       {"x", "y", "z"},
       {U(-1, 1), U(1, 2), U(-1, 1)},
       1000,
       K,
       "30*x*z/((x - 10)*y*y)",
       [](V v) { return 30 * v[0] * v[2] / ((v[0] - 10) * std::pow(v[1], 2)); }},
      {"Keijzer-7",
       "keijzer",
       "ln(x)",
       {"x"},
       {E(1, 100, 1)},
       0,
       K,
       "log(x)",
       [](V v) { return std::log(v[0]); }},
      {"Keijzer-9",
       "keijzer",
       "arcsinh(x) = ln(x + sqrt(x^2 + 1))",
       {"x"},
       {E(0, 100, 1)},
       0,
       K,
       "log(x + sqrt(x*x + 1))",
       [](V v) { return std::asinh(v[0]); }},
      {"Keijzer-10",
       "keijzer",
       "x^y",
       {"x", "y"},
       {U(0, 1), U(0, 1)},
       100,
       K,
       "exp(y*log(x))",
       [](V v) { return std::pow(v[0], v[1]); }},
      {"Keijzer-11",
       "keijzer",
       "x y + sin((x - 1)(y - 1))",
       {"x", "y"},
       {U(-3, 3), U(-3, 3)},
       20,
       K,
       "x*y + sin((x - 1)*(y - 1))",
       [](V v) { return v[0] * v[1] + std::sin((v[0] - 1) * (v[1] - 1)); }},
      {"Keijzer-12",
       "keijzer",
       "x^4 - x^3 + y^2/2 - y",
       {"x", "y"},
       {U(-3, 3), U(-3, 3)},
       20,
       K,
       "x*x*x*(x - 1) + y*(y/2 - 1)",
       [](V v) { return std::pow(v[0], 4) - std::pow(v[0], 3) + 0.5 * v[1] * v[1] - v[1]; }},
      {"Keijzer-14",
       "keijzer",
       "8 / (2 + x^2 + y^2)",
       {"x", "y"},
       {U(-3, 3), U(-3, 3)},
       20,
       K,
       "8/(2 + x*x + y*y)",
       [](V v) { return 8 / (2 + v[0] * v[0] + v[1] * v[1]); }},
      {"Keijzer-15",
       "keijzer",
       "x^3/5 + y^3/2 - y - x",
       {"x", "y"},
       {U(-3, 3), U(-3, 3)},
       20,
       K,
       "x*x*x/5 + y*y*y/2 - y - x",
       [](V v) { return std::pow(v[0], 3) / 5 + std::pow(v[1], 3) / 2 - v[1] - v[0]; }},
      // --- AI Feynman (Udrescu & Tegmark 2020, FeynmanEquations.csv ranges; 200 rows here) ---
      {"Feynman-I.6.2a",
       "feynman",
       "exp(-theta^2/2) / sqrt(2 pi)",
       {"theta"},
       {U(1, 3)},
       200,
       F,
       "0.3989422804014327/sqrt(exp(square(theta)))",
       [](V v) { return std::exp(-v[0] * v[0] / 2) / std::sqrt(2 * kPi); }},
      {"Feynman-I.8.14",
       "feynman",
       "sqrt((x2 - x1)^2 + (y2 - y1)^2)",
       {"x1", "x2", "y1", "y2"},
       {U(1, 5), U(1, 5), U(1, 5), U(1, 5)},
       200,
       F,
       "sqrt(square(x2 - x1) + square(y2 - y1))",
       [](V v) { return std::hypot(v[1] - v[0], v[3] - v[2]); }},
      {"Feynman-I.10.7",
       "feynman",
       "m_0 / sqrt(1 - v^2/c^2)",
       {"m_0", "v", "c"},
       {U(1, 5), U(1, 2), U(3, 10)},
       200,
       F,
       "m_0/sqrt(1 - square(v/c))",
       [](V v) { return v[0] / std::sqrt(1 - v[1] * v[1] / (v[2] * v[2])); }},
      {"Feynman-I.12.1",
       "feynman",
       "mu Nn",
       {"mu", "Nn"},
       {U(1, 5), U(1, 5)},
       200,
       F,
       "mu*Nn",
       [](V v) { return v[0] * v[1]; }},
      {"Feynman-I.12.2",
       "feynman",
       "q1 q2 / (4 pi epsilon r^2)",
       {"q1", "q2", "epsilon", "r"},
       {U(1, 5), U(1, 5), U(1, 5), U(1, 5)},
       200,
       F,
       "q1*q2/(epsilon*square(r))*0.07957747154594767",
       [](V v) { return v[0] * v[1] / (4 * kPi * v[2] * v[3] * v[3]); }},
      {"Feynman-I.14.3",
       "feynman",
       "m g z",
       {"m", "g", "z"},
       {U(1, 5), U(1, 5), U(1, 5)},
       200,
       F,
       "m*g*z",
       [](V v) { return v[0] * v[1] * v[2]; }},
      {"Feynman-I.18.4",
       "feynman",
       "(m1 r1 + m2 r2) / (m1 + m2)",
       {"m1", "m2", "r1", "r2"},
       {U(1, 5), U(1, 5), U(1, 5), U(1, 5)},
       200,
       F,
       "(m1*r1 + m2*r2)/(m1 + m2)",
       [](V v) { return (v[0] * v[2] + v[1] * v[3]) / (v[0] + v[1]); }},
      {"Feynman-I.25.13",
       "feynman",
       "q / C",
       {"q", "C"},
       {U(1, 5), U(1, 5)},
       200,
       F,
       "q/C",
       [](V v) { return v[0] / v[1]; }},
      {"Feynman-I.29.4",
       "feynman",
       "omega / c",
       {"omega", "c"},
       {U(1, 10), U(1, 10)},
       200,
       F,
       "omega/c",
       [](V v) { return v[0] / v[1]; }},
      {"Feynman-I.34.27",
       "feynman",
       "h omega / (2 pi)",
       {"h", "omega"},
       {U(1, 5), U(1, 5)},
       200,
       F,
       "h*omega*0.15915494309189535",
       [](V v) { return v[0] / (2 * kPi) * v[1]; }},
  };
}

bool IsGrid(const Problem& p) { return p.ranges.size() == 1 && p.ranges[0].step > 0; }

// Training sample: the grid, or `rows` uniform points (rows <= 0: the problem's standard size).
Dataset TrainingSample(const Problem& p, int rows, std::uint64_t seed) {
  const int nv = static_cast<int>(p.vars.size());
  std::vector<std::vector<double>> cols(nv);
  std::vector<double> y;
  if (IsGrid(p) && rows <= 0) {
    const Range& r = p.ranges[0];
    const int n = static_cast<int>(std::floor((r.hi - r.lo) / r.step + 1e-9)) + 1;
    for (int i = 0; i < n; ++i) {
      const double x = r.lo + i * r.step;
      cols[0].push_back(x);
      y.push_back(p.f(&x));
    }
    return MakeDataset(cols, y, p.vars);
  }
  const int n = rows > 0 ? rows : p.train_rows;
  Rng rng(seed, 101);
  std::vector<double> x(nv);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < nv; ++k) {
      x[k] = p.ranges[k].lo + (p.ranges[k].hi - p.ranges[k].lo) * rng.Uniform();
      cols[k].push_back(x[k]);
    }
    y.push_back(p.f(x.data()));
  }
  return MakeDataset(cols, y, p.vars);
}

// Test sample: 1000 uniform points over the same ranges, from a different random stream.
Dataset TestSample(const Problem& p, std::uint64_t seed) {
  const int nv = static_cast<int>(p.vars.size());
  std::vector<std::vector<double>> cols(nv);
  std::vector<double> y;
  Rng rng(seed, 202);
  std::vector<double> x(nv);
  for (int i = 0; i < 1000; ++i) {
    for (int k = 0; k < nv; ++k) {
      x[k] = p.ranges[k].lo + (p.ranges[k].hi - p.ranges[k].lo) * rng.Uniform();
      cols[k].push_back(x[k]);
    }
    y.push_back(p.f(x.data()));
  }
  return MakeDataset(cols, y, p.vars);
}

// MSE / variance of y; +inf for a non-finite prediction.
double Nmse(const Expression& e, const Dataset& d) {
  std::vector<double> pred;
  if (!Evaluate(e, d.view(), &pred)) return INFINITY;
  double mean = 0;
  for (double v : d.y) mean += v;
  mean /= static_cast<double>(d.rows);
  double var = 0, se = 0;
  for (std::int64_t i = 0; i < d.rows; ++i) {
    var += (d.y[i] - mean) * (d.y[i] - mean);
    const double r = pred[i] - d.y[i];
    if (!std::isfinite(r)) return INFINITY;
    se += r * r;
  }
  return var > 0 ? se / var : se / static_cast<double>(d.rows);
}

// The problem's own operator set (the truth strings are written with it) or, with
// `common`, the one set for every problem.
SearchOptions OptionsFor(const Problem& p, bool common = false) {
  SearchOptions o;
  o.binary_operators = {"+", "-", "*", "/"};
  o.unary_operators = common ? kCommonUnaryOps : UnaryOps(p.ops);
  return o;
}

// Checks the problem definition against itself: the truth string parses over the variables,
// uses only the problem's operators, and agrees with the reference function on the test
// sample. Returns an error message, empty when fine.
std::string CheckProblem(const Problem& p, const Expression& truth, const Dataset& test) {
  const SearchOptions o = OptionsFor(p);
  std::vector<Op> allowed = o.BinaryOps();
  const std::vector<Op> un = o.UnaryOps();
  allowed.insert(allowed.end(), un.begin(), un.end());
  for (const Node& n : truth.nodes) {
    if (n.op == Op::kConstant || n.op == Op::kVariable) continue;
    if (std::find(allowed.begin(), allowed.end(), n.op) == allowed.end()) {
      return std::string("truth uses operator '") + Name(n.op) + "' outside the problem's set";
    }
  }
  std::vector<double> pred;
  if (!Evaluate(truth, test.view(), &pred)) return "truth is not finite on the test sample";
  for (std::int64_t i = 0; i < test.rows; ++i) {
    const double tol = 1e-12 * std::max(1.0, std::abs(test.y[i]));
    if (std::abs(pred[i] - test.y[i]) > tol) {
      std::ostringstream s;
      s << "truth and reference differ at test row " << i << ": " << pred[i] << " vs " << test.y[i];
      return s.str();
    }
  }
  if (Nmse(truth, test) >= kRecoveredNmse) return "truth does not pass the recovery test";
  return "";
}

struct Result {
  std::string name, suite, formula, ops, truth;
  int vars = 0, train_rows = 0, true_complexity = 0;
  bool recovered = false, recovered_best = false;
  int simplest_complexity = -1;
  std::string simplest_expr;
  bool exact = false;
  int exact_complexity = -1;  // simplest member with test NMSE < kExactNmse
  std::string best_expr;
  int best_complexity = -1;
  double best_test_nmse = INFINITY, min_test_nmse = INFINITY;
  double t_rec = -1;  // seconds; -1 = not recovered
  double seconds = 0, evals_per_second = 0;
  long long evaluations = 0;
  int iterations = 0;
  std::string status;
};

nlohmann::json ToJson(const Result& r) {
  auto num = [](double v) -> nlohmann::json {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
  };
  return {{"name", r.name},
          {"suite", r.suite},
          {"formula", r.formula},
          {"operators", r.ops},
          {"truth", r.truth},
          {"variables", r.vars},
          {"train_rows", r.train_rows},
          {"true_complexity", r.true_complexity},
          {"recovered", r.recovered},
          {"recovered_best", r.recovered_best},
          {"simplest_recovering_complexity", r.simplest_complexity >= 0
                                                 ? nlohmann::json(r.simplest_complexity)
                                                 : nlohmann::json(nullptr)},
          {"simplest_recovering_expression", r.simplest_expr},
          {"exact", r.exact},
          {"simplest_exact_complexity",
           r.exact ? nlohmann::json(r.exact_complexity) : nlohmann::json(nullptr)},
          {"best_expression", r.best_expr},
          {"best_complexity", r.best_complexity},
          {"best_test_nmse", num(r.best_test_nmse)},
          {"min_front_test_nmse", num(r.min_test_nmse)},
          {"seconds_to_recovery", r.t_rec >= 0 ? nlohmann::json(r.t_rec) : nlohmann::json(nullptr)},
          {"seconds", r.seconds},
          {"evaluations", r.evaluations},
          {"evaluations_per_second", r.evals_per_second},
          {"iterations", r.iterations},
          {"status", r.status}};
}

std::string Fmt(double v, const char* f = "%.3g") {
  if (!std::isfinite(v)) return "inf";
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

struct Flags {
  double seconds = 20;
  int threads = 2;
  std::string filter;
  std::string json;
  unsigned long long seed = 1;
  int rows = 0;
  std::string options_file;
  bool common_operators = false;  // --operator-set common
  bool stop_on_recovery = false;
  bool list = false;
  bool verbose = false;
};

const char* kUsage =
    "usage: bench_sr_recovery [--seconds S=20] [--threads N=2] [--filter REGEX] [--json OUT]\n"
    "                         [--seed K=1] [--rows N (0 = standard sizes)] [--options FILE]\n"
    "                         [--operator-set problem|common] [--stop-on-recovery] [--list]\n"
    "                         [--verbose]\n"
    "  --options FILE      SearchOptions JSON (any subset, as for `srmpc fit --options`) merged\n"
    "                      last over each problem's settings: operators given there replace\n"
    "                      the problem's set, and it may override the benchmark's own\n"
    "                      timeout_in_seconds, early_stop_condition (1e-24) and seed.\n"
    "  --operator-set SET  problem (default): each suite's own unary operators; common:\n"
    "                      sin cos exp log sqrt for every problem (binary + - * / always).\n"
    "  --stop-on-recovery  end a run as soon as the test criterion is met (uses the test set as\n"
    "                      an oracle: for measuring time to recovery only).\n";

bool ParseArgs(int argc, char** argv, Flags* f) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* what) -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "bench_sr_recovery: %s needs a value\n%s", what, kUsage);
        std::exit(2);
      }
      return argv[++i];
    };
    try {
      if (a == "--seconds")
        f->seconds = std::stod(value("--seconds"));
      else if (a == "--threads")
        f->threads = std::stoi(value("--threads"));
      else if (a == "--filter")
        f->filter = value("--filter");
      else if (a == "--json")
        f->json = value("--json");
      else if (a == "--seed")
        f->seed = std::stoull(value("--seed"));
      else if (a == "--rows")
        f->rows = std::stoi(value("--rows"));
      else if (a == "--options")
        f->options_file = value("--options");
      else if (a == "--operator-set") {
        const std::string set = value("--operator-set");
        if (set != "problem" && set != "common") {
          std::fprintf(stderr,
                       "bench_sr_recovery: --operator-set must be problem or common, got '%s'\n%s",
                       set.c_str(), kUsage);
          return false;
        }
        f->common_operators = set == "common";
      } else if (a == "--stop-on-recovery")
        f->stop_on_recovery = true;
      else if (a == "--list")
        f->list = true;
      else if (a == "--verbose")
        f->verbose = true;
      else if (a == "--help" || a == "-h") {
        std::fputs(kUsage, stdout);
        std::exit(0);
      } else {
        std::fprintf(stderr, "bench_sr_recovery: unknown flag '%s'\n%s", a.c_str(), kUsage);
        return false;
      }
    } catch (const std::exception&) {
      std::fprintf(stderr, "bench_sr_recovery: bad value for %s\n%s", a.c_str(), kUsage);
      return false;
    }
  }
  if (!(f->seconds > 0) || f->threads < 1 || f->rows < 0) {
    std::fprintf(stderr, "bench_sr_recovery: --seconds must be > 0, --threads >= 1, --rows >= 0\n");
    return false;
  }
  return true;
}

// Merges the --options JSON. One file serves problems with different operator sets, so
// "constraints" and "nested_constraints" entries naming an operator outside a problem's set
// are dropped for that problem (the engine rejects them) instead of failing the run.
void MergeExtraOptions(const nlohmann::json& extra, const std::string& source, SearchOptions* o) {
  nlohmann::json rest = extra;
  nlohmann::json limits = nlohmann::json::object();
  for (const char* key : {"constraints", "nested_constraints"}) {
    if (rest.is_object() && rest.contains(key)) {
      limits[key] = rest[key];
      rest.erase(key);
    }
  }
  MergeOptionsJson(rest, source, o);
  std::string error;
  if (limits.empty() || !o->IsValid(&error)) {
    if (!limits.empty()) MergeOptionsJson(limits, source, o);
    return;
  }
  std::vector<Op> ops = o->BinaryOps();
  const std::vector<Op> un = o->UnaryOps();
  ops.insert(ops.end(), un.begin(), un.end());
  auto selected = [&](const std::string& name) {
    const auto op = ParseOperator(name);
    return op && std::find(ops.begin(), ops.end(), *op) != ops.end();
  };
  for (auto& [key, table] : limits.items()) {
    if (!table.is_object()) continue;
    nlohmann::json kept = nlohmann::json::object();
    for (auto& [outer, inner] : table.items()) {
      if (!selected(outer)) continue;
      if (key == "nested_constraints" && inner.is_object()) {
        nlohmann::json k2 = nlohmann::json::object();
        for (auto& [name, n] : inner.items()) {
          if (selected(name)) k2[name] = n;
        }
        kept[outer] = k2;
      } else {
        kept[outer] = inner;
      }
    }
    table = kept;
  }
  MergeOptionsJson(limits, source, o);
}

Result RunProblem(const Problem& p, const Flags& flags, const nlohmann::json& extra_options) {
  Result r;
  r.name = p.name;
  r.suite = p.suite;
  r.formula = p.formula;
  r.vars = static_cast<int>(p.vars.size());
  const Dataset train = TrainingSample(p, flags.rows, flags.seed);
  const Dataset test = TestSample(p, flags.seed);
  r.train_rows = static_cast<int>(train.rows);
  const Expression truth = ParseInfix(p.truth, p.vars);
  const std::string problem = CheckProblem(p, truth, test);
  if (!problem.empty()) throw Error(std::string(p.name) + ": bad problem definition: " + problem);
  r.truth = p.truth;

  // The options file is merged last so that it can also override the benchmark's own
  // settings (e.g. "early_stop_condition": -1 to use the whole budget).
  SearchOptions o = OptionsFor(p, flags.common_operators);
  o.timeout_in_seconds = flags.seconds;
  o.niterations = 1000000;
  o.early_stop_condition = 1e-24;
  o.seed = flags.seed;
  if (!extra_options.is_null()) MergeExtraOptions(extra_options, flags.options_file, &o);
  std::string error;
  if (!o.IsValid(&error)) throw Error(std::string(p.name) + ": invalid options: " + error);
  for (const auto& op : o.binary_operators) r.ops += op;  // "+-*/ sin cos ..."
  for (const auto& op : o.unary_operators) r.ops += " " + op;
  r.true_complexity = Complexity(truth, o.Weights());

  std::atomic<bool> stop{false};
  RunControl c;
  c.threads = flags.threads;
  c.progress_interval_seconds = 0;  // every synchronisation point
  c.stop = &stop;
  c.progress = [&](const ProgressInfo& info) {
    if (r.t_rec >= 0) return;
    for (const Member& m : info.front) {
      if (Nmse(m.expr, test) < kRecoveredNmse) {
        r.t_rec = info.seconds;
        if (flags.stop_on_recovery) stop = true;
        return;
      }
    }
  };
  const SearchResult sr = RunSearch(train, o, c);
  DatasetBundle b;
  b.train = train;
  const ParetoFront front = MakeFront(sr, o, b);
  for (const FrontMember& m : front.members) {
    const double e = Nmse(m.expr, test);
    r.min_test_nmse = std::min(r.min_test_nmse, e);
    if (e < kRecoveredNmse && r.simplest_complexity < 0) {
      r.simplest_complexity = m.complexity;
      r.simplest_expr = ToInfix(m.expr, p.vars);
    }
    if (e < kExactNmse && !r.exact) {
      r.exact = true;
      r.exact_complexity = m.complexity;
    }
  }
  r.recovered = r.simplest_complexity >= 0;
  // The run can end before the first progress report (early stop in the first iteration), or
  // only the final refit can make a member exact: then recovery took the whole run.
  if (r.recovered && r.t_rec < 0) r.t_rec = sr.summary.seconds;
  if (!r.recovered) r.t_rec = -1;
  const int best = SelectMember(front, "best");
  if (best >= 0) {
    r.best_expr = ToInfix(front.members[best].expr, p.vars);
    r.best_complexity = front.members[best].complexity;
    r.best_test_nmse = Nmse(front.members[best].expr, test);
    r.recovered_best = r.best_test_nmse < kRecoveredNmse;
  }
  r.seconds = sr.summary.seconds;
  r.evaluations = sr.summary.evaluations;
  r.evals_per_second = sr.summary.evaluations_per_second;
  r.iterations = sr.summary.iterations;
  r.status = ToString(sr.summary.status);
  if (flags.verbose) {
    std::fprintf(stderr, "%s front (test NMSE):\n", p.name);
    for (const FrontMember& m : front.members) {
      std::fprintf(stderr, "  c=%2d  train_mse=%-10.3g test_nmse=%-10.3g %s\n", m.complexity,
                   m.loss, Nmse(m.expr, test), ToInfix(m.expr, p.vars).c_str());
    }
  }
  return r;
}

std::string Shorten(std::string s, std::size_t n) {
  if (s.size() > n) s = s.substr(0, n - 3) + "...";
  for (char& ch : s) {
    if (ch == '|') ch = '/';
  }
  return s;
}

int Main(int argc, char** argv) {
  Flags flags;
  if (!ParseArgs(argc, argv, &flags)) return 2;
  std::vector<Problem> problems = Problems();
  if (!flags.filter.empty()) {
    const std::regex re(flags.filter, std::regex::icase);
    std::erase_if(problems, [&](const Problem& p) { return !std::regex_search(p.name, re); });
  }
  if (problems.empty()) {
    std::fprintf(stderr, "bench_sr_recovery: no problem matches --filter '%s'\n",
                 flags.filter.c_str());
    return 2;
  }
  if (flags.list) {
    for (const Problem& p : problems) {
      const Expression t = ParseInfix(p.truth, p.vars);
      const Dataset test = TestSample(p, flags.seed);
      const std::string err = CheckProblem(p, t, test);
      std::printf("%-16s %-44s c=%-3d %s%s\n", p.name, p.formula,
                  Complexity(t, OptionsFor(p).Weights()), p.truth,
                  err.empty() ? "" : ("  ERROR: " + err).c_str());
    }
    return 0;
  }
  nlohmann::json extra;
  // The fields are read by MergeOptionsJson (JsonReader: errors name the file and the path).
  if (!flags.options_file.empty()) extra = ReadJsonFile(flags.options_file);

  std::vector<Result> results;
  for (const Problem& p : problems) {
    std::fprintf(stderr, "[%zu/%zu] %s ...\n", results.size() + 1, problems.size(), p.name);
    results.push_back(RunProblem(p, flags, extra));
    const Result& r = results.back();
    std::fprintf(stderr, "    %s in %.1f s (%s), best: %s\n",
                 r.recovered ? "recovered" : "NOT recovered", r.seconds, r.status.c_str(),
                 Shorten(r.best_expr, 90).c_str());
  }

  std::printf(
      "| problem | vars | rows | operators | true c | recovered | best rec. | simplest rec. c | "
      "exact c | "
      "best member (c) | best test NMSE | min front NMSE | t_rec [s] | seconds | evals/s |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  int k = 0, kb = 0, ke = 0;
  std::vector<double> times;
  for (const Result& r : results) {
    k += r.recovered;
    kb += r.recovered_best;
    ke += r.exact;
    if (r.recovered) times.push_back(r.t_rec);
    std::printf(
        "| %s | %d | %d | %s | %d | %s | %s | %s | %s | `%s` (%d) | %s | %s | %s | %.2f | %s |\n",
        r.name.c_str(), r.vars, r.train_rows, r.ops.c_str(), r.true_complexity,
        r.recovered ? "yes" : "no", r.recovered_best ? "yes" : "no",
        r.recovered ? std::to_string(r.simplest_complexity).c_str() : "-",
        r.exact ? std::to_string(r.exact_complexity).c_str() : "-",
        Shorten(r.best_expr, 60).c_str(), r.best_complexity, Fmt(r.best_test_nmse).c_str(),
        Fmt(r.min_test_nmse).c_str(), r.recovered ? Fmt(r.t_rec, "%.2f").c_str() : "-", r.seconds,
        Fmt(r.evals_per_second, "%.3g").c_str());
  }
  double median = NAN;
  if (!times.empty()) {
    std::sort(times.begin(), times.end());
    const std::size_t n = times.size();
    median = n % 2 ? times[n / 2] : 0.5 * (times[n / 2 - 1] + times[n / 2]);
  }
  std::printf(
      "\nrecovered %d/%zu (best member %d/%zu, exact to 1e-20 %d/%zu); median time to "
      "recovery %s s; budget %.3g s per problem, %d threads, seed %llu\n",
      k, results.size(), kb, results.size(), ke, results.size(),
      times.empty() ? "-" : Fmt(median, "%.2f").c_str(), flags.seconds, flags.threads, flags.seed);

  if (!flags.json.empty()) {
    nlohmann::json j;
    j["schema"] = "srmpc.sr_recovery";
    j["schema_version"] = 1;
    j["seconds_per_problem"] = flags.seconds;
    j["threads"] = flags.threads;
    j["seed"] = flags.seed;
    j["rows"] = flags.rows;
    j["options_file"] = flags.options_file;
    j["operator_set"] = flags.common_operators ? "common" : "problem";
    j["recovered"] = k;
    j["recovered_best"] = kb;
    j["exact"] = ke;
    j["problems"] = results.size();
    j["median_seconds_to_recovery"] =
        std::isfinite(median) ? nlohmann::json(median) : nlohmann::json(nullptr);
    j["results"] = nlohmann::json::array();
    for (const Result& r : results) j["results"].push_back(ToJson(r));
    WriteFileAtomically(flags.json, j.dump(2) + "\n");
  }
  return 0;
}

}  // namespace
}  // namespace srmpc::sr

int main(int argc, char** argv) {
  try {
    return srmpc::sr::Main(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_sr_recovery: %s\n", e.what());
    return 1;
  }
}
