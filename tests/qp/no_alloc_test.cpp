// Solve() must not touch the heap after Setup(): this binary replaces malloc with a counting
// one and checks that the count does not move across Solve() calls, for every path through the
// solver (cold, hot, warm-started, proximal, infeasible, unbounded, elastic, after
// Update(P, A), time limit).
#include <atomic>
#include <cstdlib>
#include <vector>

#include <gtest/gtest.h>

#include "qp_test_util.h"
#include "srmpc/qp/solver.h"

#include "common/malloc_counter.h"

namespace srmpc::qp {
namespace {

using test::Inf;
using test::QpData;

// Allocations made by one Solve().
long AllocationsInSolve(Solver* s) {
  const long before = g_allocations.load();
  s->Solve();
  return g_allocations.load() - before;
}

TEST(QpNoAlloc, CounterSeesAllocations) {
  SRMPC_REQUIRE_MALLOC_COUNTER();
  // The counter works (otherwise the other tests prove nothing): Setup() allocates its Eigen
  // workspaces, and so does a plain heap vector.
  const QpData d = test::RandomFeasibleQp(12, 60, 12, 3);
  long before = g_allocations.load();
  Solver s;
  s.Setup(d.P, d.q, d.A, d.l, d.u);
  EXPECT_GT(g_allocations.load() - before, 10);
  before = g_allocations.load();
  std::vector<double> v(1000, 1.0);
  EXPECT_GE(g_allocations.load() - before, 1);
  EXPECT_EQ(v[999], 1.0);
}

TEST(QpNoAlloc, StrictlyConvexColdHotAndWarm) {
  SRMPC_REQUIRE_MALLOC_COUNTER();
  const QpData d = test::RandomFeasibleQp(12, 60, 12, 3);
  Solver s;
  Settings st;
  st.warm_start = false;
  s.Setup(d.P, d.q, d.A, d.l, d.u, st);
  EXPECT_EQ(AllocationsInSolve(&s), 0);
  EXPECT_EQ(s.info().status, Status::kSolved);
  EXPECT_GT(s.info().iterations, 0);

  Solver h;
  h.Setup(d.P, d.q, d.A, d.l, d.u);
  EXPECT_EQ(AllocationsInSolve(&h), 0);
  const Eigen::VectorXd q2 = d.q * 1.01, l2 = d.l.array() - 0.01, u2 = d.u.array() + 0.01;
  h.Update(q2, l2, u2);
  EXPECT_EQ(AllocationsInSolve(&h), 0);
  EXPECT_EQ(h.info().status, Status::kSolved);
  const Eigen::VectorXd x = h.solution().x, y = h.solution().y;
  const std::vector<RowState> ws = h.solution().working_set;
  h.WarmStart(x, y, ws);
  EXPECT_EQ(AllocationsInSolve(&h), 0);
  h.Update(Eigen::MatrixXd(d.P * 1.1), Eigen::MatrixXd(d.A));
  EXPECT_EQ(AllocationsInSolve(&h), 0);
  EXPECT_EQ(h.info().status, Status::kSolved);
  h.ColdStart();
  EXPECT_EQ(AllocationsInSolve(&h), 0);
}

TEST(QpNoAlloc, ProximalInfeasibleUnboundedElasticAndTimeLimit) {
  SRMPC_REQUIRE_MALLOC_COUNTER();
  const QpData singular = test::RandomFeasibleQp(10, 20, 2, 4);
  Solver s;
  s.Setup(singular.P, singular.q, singular.A, singular.l, singular.u);
  EXPECT_EQ(AllocationsInSolve(&s), 0);
  EXPECT_EQ(s.info().status, Status::kSolved);
  EXPECT_TRUE(s.info().proximal);

  QpData inf;
  inf.P = Eigen::MatrixXd::Identity(2, 2);
  inf.q = Eigen::Vector2d::Zero();
  inf.A.resize(3, 2);
  inf.A << 1, 1, 1, 0, 0, 1;
  inf.l = Eigen::Vector3d(2.0, -Inf(), -Inf());
  inf.u = Eigen::Vector3d(Inf(), 0.5, 0.5);
  s.Setup(inf.P, inf.q, inf.A, inf.l, inf.u);
  EXPECT_EQ(AllocationsInSolve(&s), 0);
  EXPECT_EQ(s.info().status, Status::kPrimalInfeasible);
  const std::vector<int> soft = {0};
  s.Setup(inf.P, inf.q, inf.A, inf.l, inf.u, Settings{}, soft);
  EXPECT_EQ(AllocationsInSolve(&s), 0);
  EXPECT_EQ(s.info().status, Status::kSolved);

  QpData unb;
  unb.P = Eigen::MatrixXd::Zero(2, 2);
  unb.q = Eigen::Vector2d(-1.0, -1.0);
  unb.A.resize(1, 2);
  unb.A << 1, -1;
  unb.l = Eigen::VectorXd::Constant(1, -Inf());
  unb.u = Eigen::VectorXd::Constant(1, 1.0);
  s.Setup(unb.P, unb.q, unb.A, unb.l, unb.u);
  EXPECT_EQ(AllocationsInSolve(&s), 0);
  EXPECT_EQ(s.info().status, Status::kDualInfeasible);

  const QpData big = test::RandomFeasibleQp(80, 200, 80, 5);
  Settings st;
  st.time_limit_s = 1e-6;
  s.Setup(big.P, big.q, big.A, big.l, big.u, st);
  EXPECT_EQ(AllocationsInSolve(&s), 0);
  EXPECT_EQ(s.info().status, Status::kTimeLimit);
}

}  // namespace
}  // namespace srmpc::qp
