// Front pruning (sr_engine/src/prune.h): bloated exact laws shrink to compact exact forms, and
// every candidate reported is smaller than its parent with a loss that is what it claims.
#include "prune.h"

#include <cmath>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "srmpc/sr_engine/dataset.h"
#include "srmpc/sr_engine/parser.h"
#include "srmpc/sr_engine/search.h"

namespace srmpc::sr {
namespace {

struct Problem {
  std::vector<double> x, y;  // one feature, columnar
  DataView view() const {
    return DataView{x.data(), static_cast<std::int64_t>(y.size()), 1,
                    static_cast<std::int64_t>(y.size())};
  }
};

Problem Nguyen7(int rows) {
  Problem p;
  for (int i = 0; i < rows; ++i) {
    const double x = 2.0 * (i + 0.5) / rows;  // (0, 2)
    p.x.push_back(x);
    p.y.push_back(std::log(x + 1) + std::log(x * x + 1));
  }
  return p;
}

double Mse(const Expression& e, const Problem& p) {
  double s = 0;
  for (std::size_t i = 0; i < p.y.size(); ++i) {
    const double r = EvaluateRow(e, &p.x[i]) - p.y[i];
    s += r * r;
  }
  return s / static_cast<double>(p.y.size());
}

internal::PruneContext Context(const internal::Grammar& g, const Problem& p) {
  internal::PruneContext c;
  c.grammar = &g;
  c.maxsize = 30;
  c.x = c.fit_x = p.view();
  c.y = c.fit_y = p.y.data();
  c.fit_options.max_iterations = 20;
  double mean = 0, var = 0;
  for (double v : p.y) mean += v / static_cast<double>(p.y.size());
  for (double v : p.y) var += (v - mean) * (v - mean) / static_cast<double>(p.y.size());
  c.loss_floor = 1e-24 * var;
  return c;
}

SearchOptions Operators() {
  SearchOptions o;
  o.unary_operators = {"sin", "cos", "exp", "log"};
  return o;
}

Member MakeMemberFrom(const std::string& text, const internal::Grammar& g, const Problem& p) {
  Member m;
  m.expr = ParseInfix(text, {"x0"});
  m.complexity = Complexity(m.expr, g.weights);
  m.loss = Mse(m.expr, p);
  return m;
}

// The bloated form evolution found on Nguyen-7 (seed 2, complexity 16) shrinks to the
// 10-node law log((x + 1)(x^2 + 1)).
TEST(SrPrune, BloatedExactLawShrinksToTheCompactForm) {
  const Problem p = Nguyen7(60);
  const internal::Grammar g(Operators(), 1);
  const Member m = MakeMemberFrom("log((x0 + x0 + 2) * (0.25 * (2 + x0 * (x0 + x0))))", g, p);
  ASSERT_EQ(m.complexity, 16);
  ASSERT_LT(m.loss, 1e-28);
  Rng rng(1, 0);
  const internal::PruneResult r = internal::PruneMember(Context(g, p), m, &rng);
  int smallest_exact = m.complexity;
  for (const Member& c : r.candidates) {
    EXPECT_LT(c.complexity, m.complexity);
    EXPECT_EQ(c.complexity, Complexity(c.expr, g.weights));
    // The reported loss is the expression's loss (independent row-by-row evaluation).
    EXPECT_NEAR(c.loss, Mse(c.expr, p), 1e-12 * std::max(1.0, c.loss));
    if (c.loss < 1e-26) smallest_exact = std::min(smallest_exact, c.complexity);
  }
  EXPECT_LE(smallest_exact, 10);
  EXPECT_GT(r.evaluations, static_cast<long long>(r.candidates.size()));
}

// The law in its minimal form: every smaller candidate (a child or a constant in place of a
// subtree, constants refitted) is clearly worse, so nothing is offered as exact.
TEST(SrPrune, CannotShrinkAMinimalLaw) {
  const Problem p = Nguyen7(60);
  const internal::Grammar g(Operators(), 1);
  const Member m = MakeMemberFrom("log((x0 + 1) * (1 + x0 * x0))", g, p);
  Rng rng(1, 0);
  const internal::PruneResult r = internal::PruneMember(Context(g, p), m, &rng);
  ASSERT_FALSE(r.candidates.empty());
  for (const Member& c : r.candidates) EXPECT_GT(c.loss, 1e-8) << ToInfix(c.expr, {"x0"});
}

// Redundant structure around an approximate fit is removed without losing accuracy:
// (x0 * 1.4168 - 0.0535) * (cos(x0 - x0) * 1.0) is the linear fit times one.
TEST(SrPrune, RedundantFactorOfAnApproximateFitIsRemoved) {
  const Problem p = Nguyen7(60);
  const internal::Grammar g(Operators(), 1);
  const Member m = MakeMemberFrom("(x0 * 1.4168 - 0.0535) * (cos(x0 - x0) * 1.0)", g, p);
  Rng rng(1, 0);
  const internal::PruneResult r = internal::PruneMember(Context(g, p), m, &rng);
  bool smaller_as_good = false;
  for (const Member& c : r.candidates) smaller_as_good |= c.complexity <= 5 && c.loss <= m.loss;
  EXPECT_TRUE(smaller_as_good);
}

// End to end: with pruning on, the search front's simplest exact member is never larger than
// with pruning off (same seed, so the evolution before the pruning is identical).
TEST(SrPrune, SearchWithPruningHasNoLargerExactMember) {
  const Problem p = Nguyen7(40);
  Dataset d;
  d.rows = 40;
  d.x = p.x;
  d.y = p.y;
  d.feature_names = {"x0"};
  d.target_name = "y";
  SearchOptions o = Operators();
  o.populations = 4;
  o.ncycles_per_iteration = 60;
  o.niterations = 3;
  o.seed = 3;
  // The law itself, written with a redundant part, as a guess: both runs then hold an exact
  // member (a short search alone finds none, and the comparison would be 1000 <= 1000).
  o.guesses = nlohmann::json::array({"log(x0 + 1) + log(x0 * x0 + 1) + x0 * (x0 - x0)"});
  auto simplest_exact = [&](bool prune) {
    SearchOptions oo = o;
    oo.prune_front = prune;
    RunControl rc;
    rc.threads = 1;
    const SearchResult r = RunSearch(d, oo, rc);
    int best = 1000;
    double best_loss_at_min = INFINITY;
    for (const Member& m : r.front) {
      if (m.loss < 1e-6 && m.complexity < best) best = m.complexity;
      best_loss_at_min = std::min(best_loss_at_min, m.loss);
    }
    return std::make_pair(best, best_loss_at_min);
  };
  const auto off = simplest_exact(false), on = simplest_exact(true);
  ASSERT_LT(off.first, 1000) << "no exact member without pruning";
  ASSERT_LT(on.first, 1000) << "no exact member with pruning";
  EXPECT_LE(on.first, off.first);
  EXPECT_LE(on.second, off.second * (1 + 1e-9));
}

}  // namespace
}  // namespace srmpc::sr

namespace srmpc::sr {
namespace {

// A subtree that equals a feature (square(x0 / sqrt(x0)) = x0 on x0 > 0) is replaced by it.
TEST(SrPrune, SubtreeEqualToAFeatureBecomesTheFeature) {
  Problem p;
  for (int i = 0; i < 40; ++i) {
    const double x = 1.0 + 4.0 * i / 39.0;
    p.x.push_back(x);
    p.y.push_back(0.5 * x);
  }
  SearchOptions o;
  o.unary_operators = {"sqrt", "square"};
  const internal::Grammar g(o, 1);
  const Member m = MakeMemberFrom("0.5 * square(x0 / sqrt(x0))", g, p);
  ASSERT_LT(m.loss, 1e-28);
  Rng rng(1, 0);
  const internal::PruneResult r = internal::PruneMember(Context(g, p), m, &rng);
  bool found = false;
  for (const Member& c : r.candidates) found |= c.complexity == 3 && c.loss < 1e-28;
  EXPECT_TRUE(found);
}

}  // namespace
}  // namespace srmpc::sr

namespace srmpc::sr {
namespace {

// Least-squares round-off next to integers is removed when the loss holds, and kept when
// rounding would cost accuracy.
TEST(SrPrune, ConstantsNextToIntegersAreSnappedWhenTheLossHolds) {
  const Problem p = Nguyen7(60);
  const internal::Grammar g(Operators(), 1);
  internal::PruneContext c = Context(g, p);
  Member m =
      MakeMemberFrom("log((x0 + 0.9999999999999998) * (1.0000000000000002 + x0 * x0))", g, p);
  ASSERT_LT(m.loss, 1e-26);
  ASSERT_TRUE(internal::SnapConstants(c, &m));
  EXPECT_EQ(m.expr.constants, (std::vector<double>{1.0, 1.0}));
  EXPECT_NEAR(m.loss, Mse(m.expr, p), 1e-30);
  // 2500000.0001 is within 1e-9 (relative) of an integer, but the law has it: rounding turns
  // an exact fit (loss below the floor) into a loss of ~1e-8, so it is kept.
  Problem q;
  for (int i = 0; i < 30; ++i) {
    q.x.push_back(0.1 * i);
    q.y.push_back(2.5000000001 * q.x.back() * 1e6);
  }
  Member exact = MakeMemberFrom("2500000.0001 * x0", g, q);
  const internal::PruneContext cq = Context(g, q);
  ASSERT_LT(exact.loss, cq.loss_floor);
  EXPECT_FALSE(internal::SnapConstants(cq, &exact));
  EXPECT_EQ(exact.expr.constants[0], 2500000.0001);
}

}  // namespace
}  // namespace srmpc::sr
