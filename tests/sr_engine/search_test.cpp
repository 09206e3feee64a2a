// Recovery of simple laws from noiseless data within a small fixed budget, and determinism.
#include "srmpc/sr_engine/search.h"

#include <cmath>
#include <functional>

#include <gtest/gtest.h>

#include "srmpc/common/error.h"
#include "srmpc/sr_engine/interpreter.h"
#include "srmpc/sr_engine/pareto.h"

namespace srmpc::sr {
namespace {

using Law = std::function<double(const double*)>;

Dataset Sample(const Law& f, int features, int rows, double lo, double hi, std::uint64_t seed) {
  Rng rng(seed, 99);
  std::vector<std::vector<double>> cols(features, std::vector<double>(rows));
  std::vector<double> y(rows);
  std::vector<double> x(features);
  for (int i = 0; i < rows; ++i) {
    for (int k = 0; k < features; ++k) x[k] = cols[k][i] = lo + (hi - lo) * rng.Uniform();
    y[i] = f(x.data());
  }
  return MakeDataset(cols, y);
}

SearchOptions Budget() {
  SearchOptions o;
#ifdef SRMPC_SR_SMALL_BUDGET
  o.populations = 6;
  o.ncycles_per_iteration = 60;
  o.niterations = 15;
#else
  o.populations = 12;
  o.ncycles_per_iteration = 150;
  o.niterations = 40;
#endif
  // Stop at an exact fit no larger than the law (early_stop_max_complexity, set per test).
  o.early_stop_condition = 1e-20;
  o.maxsize = 20;
  return o;
}

// The best front member must reproduce the law on fresh points (a held-out check of
// equivalence, not just of the training loss) and be no larger than `max_complexity`.
void ExpectRecovered(const SearchResult& r, const Law& f, int features, int max_complexity) {
  ASSERT_FALSE(r.front.empty());
  const Member* exact = nullptr;
  for (const Member& m : r.front) {
    if (m.loss < 1e-18) {
      exact = &m;
      break;
    }
  }
  ASSERT_NE(exact, nullptr) << "no exact member; best: " << ToInfix(r.front.back().expr) << " loss "
                            << r.front.back().loss;
  EXPECT_LE(exact->complexity, max_complexity) << ToInfix(exact->expr);
  const Dataset fresh = Sample(f, features, 200, -4.0, 4.0, 12345);  // wider range than training
  for (int i = 0; i < fresh.rows; ++i) {
    const auto row = fresh.Row(i);
    const double want = f(row.data());
    EXPECT_NEAR(EvaluateRow(exact->expr, row.data()), want, 1e-8 * (1 + std::abs(want)))
        << ToInfix(exact->expr);
  }
}

TEST(SrSearch, RecoversScaledProduct) {
  const Law f = [](const double* x) { return 2.5 * x[0] * x[1]; };
  const Dataset d = Sample(f, 2, 100, -3, 3, 1);
  RunControl c;
  c.threads = 2;
  SearchOptions o = Budget();
  o.early_stop_max_complexity = 5;
  o.seed = 1;
  const SearchResult r = RunSearch(d, o, c);
  EXPECT_EQ(r.summary.status, SearchStatus::kEarlyStop) << r.summary.message;
  ExpectRecovered(r, f, 2, 5);
}

TEST(SrSearch, RecoversSinPlusSquare) {
  const Law f = [](const double* x) { return std::sin(x[0]) + x[1] * x[1]; };
  const Dataset d = Sample(f, 2, 100, -3, 3, 2);
  SearchOptions o = Budget();
  o.unary_operators = {"sin", "cos", "exp"};
  o.early_stop_max_complexity = 6;
  o.seed = 2;
  RunControl c;
  c.threads = 2;
  ExpectRecovered(RunSearch(d, o, c), f, 2, 6);
}

TEST(SrSearch, RecoversCubicPolynomial) {
  const Law f = [](const double* x) { return x[0] * x[0] * x[0] + x[0] * x[0] + x[0]; };
  const Dataset d = Sample(f, 1, 100, -2, 2, 3);
  SearchOptions o = Budget();
  o.early_stop_max_complexity = 9;
  o.seed = 3;
  RunControl c;
  c.threads = 2;
  ExpectRecovered(RunSearch(d, o, c), f, 1, 9);
}

SearchOptions Tiny(unsigned long long seed) {
  SearchOptions o;
  o.populations = 5;
  o.population_size = 20;
  o.ncycles_per_iteration = 20;
  o.niterations = 3;
  o.unary_operators = {"sin", "exp"};
  o.seed = seed;
  return o;
}

std::string FrontDump(const SearchResult& r, const SearchOptions& o, const Dataset& d) {
  DatasetBundle b;
  b.train = d;
  return FrontToJson(MakeFront(r, o, b)).dump();
}

TEST(SrSearch, SameSeedGivesByteIdenticalFrontsForAnyThreadCount) {
  const Law f = [](const double* x) { return std::exp(0.3 * x[0]) - x[1]; };
  const Dataset d = Sample(f, 2, 300, -2, 2, 4);
  RunControl one, two;
  one.threads = 1;
  two.threads = 2;
  const SearchOptions o = Tiny(42);
  const std::string a = FrontDump(RunSearch(d, o, two), o, d);
  const std::string b = FrontDump(RunSearch(d, o, two), o, d);
  const std::string c = FrontDump(RunSearch(d, o, one), o, d);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a, c);
  const SearchOptions other = Tiny(43);
  EXPECT_NE(a, FrontDump(RunSearch(d, other, two), other, d));
}

// Arithmetic islands never introduce unary operators: with every island arithmetic, no member
// of the front has one although sin and exp are selected; with none, the same problem (a sine
// law) uses sin. Determinism across thread counts holds with mixed islands.
TEST(SrSearch, ArithmeticIslandsMutateWithBinaryOperatorsOnly) {
  const Law f = [](const double* x) { return std::sin(2.0 * x[0]) + x[0] * x[0]; };
  const Dataset d = Sample(f, 1, 120, -2, 2, 5);
  SearchOptions o = Tiny(7);
  o.unary_operators = {"sin", "exp"};
  auto unary_nodes = [](const SearchResult& r) {
    int n = 0;
    for (const Member& m : r.front) {
      for (const Node& node : m.expr.nodes) n += node.arity == 1;
    }
    return n;
  };
  RunControl rc;
  rc.threads = 2;
  o.arithmetic_island_fraction = 1.0;
  EXPECT_EQ(unary_nodes(RunSearch(d, o, rc)), 0);
  o.arithmetic_island_fraction = 0.0;
  EXPECT_GT(unary_nodes(RunSearch(d, o, rc)), 0);
  o.arithmetic_island_fraction = 0.2;  // 1 of 5 islands
  ASSERT_EQ(o.ArithmeticIslands(), 1);
  RunControl one;
  one.threads = 1;
  EXPECT_EQ(FrontDump(RunSearch(d, o, rc), o, d), FrontDump(RunSearch(d, o, one), o, d));
}

TEST(SrSearch, BudgetsStopTheRun) {
  const Law f = [](const double* x) { return std::exp(0.3 * x[0]) - x[1]; };
  const Dataset d = Sample(f, 2, 100, -2, 2, 5);
  SearchOptions o = Tiny(1);
  o.niterations = 1000;
  o.max_evals = 3000;
  const SearchResult r = RunSearch(d, o);
  EXPECT_EQ(r.summary.status, SearchStatus::kMaxEvals);
  EXPECT_GE(r.summary.evaluations, 3000);
  EXPECT_LT(r.summary.iterations, 1000);
  o.max_evals = 0;
  o.timeout_in_seconds = 0.5;
  // More iterations than any machine runs in 0.5 s (each takes well over a microsecond), so
  // that the time limit, not the iteration count, ends the run.
  o.niterations = 100000000;
  const SearchResult t = RunSearch(d, o);
  EXPECT_EQ(t.summary.status, SearchStatus::kTimeout);
  EXPECT_LT(t.summary.seconds, 5.0);
  // The front is a Pareto front: strictly decreasing loss with increasing complexity.
  for (std::size_t i = 1; i < t.front.size(); ++i) {
    EXPECT_GT(t.front[i].complexity, t.front[i - 1].complexity);
    EXPECT_LT(t.front[i].loss, t.front[i - 1].loss);
  }
}

TEST(SrSearch, RejectsInvalidInput) {
  const Dataset d = MakeDataset({{1, 2, 3}}, {1, 2, 3});
  SearchOptions o;
  o.unary_operators = {"frobnicate"};
  try {
    RunSearch(d, o);
    FAIL();
  } catch (const srmpc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("frobnicate"), std::string::npos);
  }
  Dataset bad = d;
  bad.y[1] = std::nan("");
  EXPECT_THROW(RunSearch(bad, Tiny(1)), srmpc::Error);
}

}  // namespace
}  // namespace srmpc::sr
