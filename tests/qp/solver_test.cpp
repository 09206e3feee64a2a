// srmpc::qp::Solver: KKT conditions on random QPs, certificates of infeasible and unbounded
// problems, degenerate and cycling-prone LPs, warm/hot starts, updates, limits, settings,
// elastic mode. Every expectation is checked against the problem data, not solver internals.
#include "srmpc/qp/solver.h"

#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "qp_test_util.h"
#include "srmpc/common/error.h"

namespace srmpc::qp {
namespace {

using test::Inf;
using test::QpData;

Status SolveData(const QpData& d, Solver* s, const Settings& settings = {}) {
  s->Setup(d.P, d.q, d.A, d.l, d.u, settings);
  return s->Solve();
}

double Objective(const QpData& d, const Eigen::VectorXd& x) {
  return 0.5 * x.dot(d.P * x) + d.q.dot(x);
}

// ---------------------------------------------------------------- random problems / KKT

struct RandomCase {
  int n, m, rank;
};

class QpRandomKkt : public ::testing::TestWithParam<RandomCase> {};

TEST_P(QpRandomKkt, SatisfiesKktConditions) {
  const RandomCase c = GetParam();
  for (unsigned seed = 1; seed <= 15; ++seed) {
    const QpData d = test::RandomFeasibleQp(c.n, c.m, c.rank, seed);
    Solver s;
    ASSERT_EQ(SolveData(d, &s), Status::kSolved) << "seed " << seed << ": " << s.info().message;
    const std::string kkt = test::KktViolation(d, s.solution().x, s.solution().y, 1e-7);
    EXPECT_EQ(kkt, "") << "seed " << seed;
    EXPECT_NEAR(s.info().objective, Objective(d, s.solution().x),
                1e-9 * std::max(1.0, std::abs(s.info().objective)));
    // Working set and duals agree: an active-upper row has y >= 0, active-lower y <= 0.
    for (int i = 0; i < d.A.rows(); ++i) {
      const RowState st = s.solution().working_set[i];
      if (st == RowState::kUpper) {
        EXPECT_GE(s.solution().y[i], -1e-9);
      } else if (st == RowState::kLower) {
        EXPECT_LE(s.solution().y[i], 1e-9);
      } else if (st == RowState::kInactive) {
        EXPECT_EQ(s.solution().y[i], 0.0);
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(QpSolver, QpRandomKkt,
                         ::testing::Values(RandomCase{5, 8, 5}, RandomCase{12, 40, 12},
                                           RandomCase{30, 60, 30}, RandomCase{20, 30, 5},
                                           RandomCase{15, 25, 0}, RandomCase{40, 10, 40}));

TEST(QpSolver, UnconstrainedMatchesLinearSolve) {
  QpData d;
  d.P = Eigen::MatrixXd::Random(6, 6);
  d.P = d.P.transpose() * d.P + Eigen::MatrixXd::Identity(6, 6);
  d.q = Eigen::VectorXd::Random(6);
  d.A.setZero(0, 6);
  Solver s;
  ASSERT_EQ(SolveData(d, &s), Status::kSolved);
  const Eigen::VectorXd expected = -d.P.ldlt().solve(d.q);
  EXPECT_LE((s.solution().x - expected).lpNorm<Eigen::Infinity>(), 1e-10);
}

TEST(QpSolver, EqualityConstrainedMatchesKktSystem) {
  const int n = 8, me = 3;
  QpData d;
  d.P = Eigen::MatrixXd::Random(n, n);
  d.P = d.P.transpose() * d.P + 0.1 * Eigen::MatrixXd::Identity(n, n);
  d.q = Eigen::VectorXd::Random(n);
  d.A = Eigen::MatrixXd::Random(me, n);
  d.l = d.u = Eigen::VectorXd::Random(me);
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + me, n + me);
  K.topLeftCorner(n, n) = d.P;
  K.topRightCorner(n, me) = d.A.transpose();
  K.bottomLeftCorner(me, n) = d.A;
  Eigen::VectorXd rhs(n + me);
  rhs << -d.q, d.l;
  const Eigen::VectorXd sol = K.fullPivLu().solve(rhs);
  Solver s;
  ASSERT_EQ(SolveData(d, &s), Status::kSolved);
  EXPECT_LE((s.solution().x - sol.head(n)).lpNorm<Eigen::Infinity>(), 1e-9);
  EXPECT_LE((s.solution().y - sol.tail(me)).lpNorm<Eigen::Infinity>(), 1e-8);
  for (int i = 0; i < me; ++i) EXPECT_EQ(s.solution().working_set[i], RowState::kEquality);
}

// ---------------------------------------------------------------- infeasible / unbounded

TEST(QpSolver, PrimalInfeasibleCertificateVerifies) {
  // x1 + x2 >= 2 against x1 <= 0.5, x2 <= 0.5, plus random unrelated rows.
  for (unsigned seed = 1; seed <= 10; ++seed) {
    QpData d = test::RandomFeasibleQp(6, 10, 6, seed);
    const int m0 = static_cast<int>(d.A.rows());
    d.A.conservativeResize(m0 + 3, Eigen::NoChange);
    d.l.conservativeResize(m0 + 3);
    d.u.conservativeResize(m0 + 3);
    d.A.bottomRows(3).setZero();
    d.A(m0, 0) = d.A(m0, 1) = 1.0;
    d.l[m0] = 2.0 + 10.0;  // far beyond what the boxes allow
    d.u[m0] = Inf();
    d.A(m0 + 1, 0) = 1.0;
    d.l[m0 + 1] = -Inf();
    d.u[m0 + 1] = 0.5;
    d.A(m0 + 2, 1) = 2.0;
    d.l[m0 + 2] = -Inf();
    d.u[m0 + 2] = 1.0;
    Solver s;
    ASSERT_EQ(SolveData(d, &s), Status::kPrimalInfeasible) << "seed " << seed;
    EXPECT_EQ(test::PrimalCertificateViolation(d, s.info().primal_certificate, 1e-9), "")
        << "seed " << seed;
  }
}

TEST(QpSolver, InconsistentEqualitiesAreInfeasible) {
  QpData d;
  d.P = Eigen::MatrixXd::Identity(3, 3);
  d.q = Eigen::VectorXd::Zero(3);
  d.A.resize(3, 3);
  d.A << 1, 1, 0, 0, 1, 1, 1, 2, 1;            // row 2 = row 0 + row 1
  d.l = d.u = Eigen::Vector3d(1.0, 1.0, 3.0);  // but 1 + 1 != 3
  Solver s;
  ASSERT_EQ(SolveData(d, &s), Status::kPrimalInfeasible);
  EXPECT_EQ(test::PrimalCertificateViolation(d, s.info().primal_certificate, 1e-9), "");
}

TEST(QpSolver, UnboundedLpCertificateVerifies) {
  // min -x1 - x2  s.t. x1 - x2 <= 1, x1 >= 0, x2 >= 0: unbounded along (1, 1).
  QpData d;
  d.P = Eigen::MatrixXd::Zero(2, 2);
  d.q = Eigen::Vector2d(-1.0, -1.0);
  d.A.resize(3, 2);
  d.A << 1, -1, 1, 0, 0, 1;
  d.l = Eigen::Vector3d(-Inf(), 0.0, 0.0);
  d.u = Eigen::Vector3d(1.0, Inf(), Inf());
  Solver s;
  ASSERT_EQ(SolveData(d, &s), Status::kDualInfeasible) << s.info().message;
  EXPECT_EQ(test::DualCertificateViolation(d, s.info().dual_certificate, 1e-7), "");
}

TEST(QpSolver, UnboundedSingularQpCertificateVerifies) {
  // Random PSD P with a null space that q points into; only some rows bound the problem.
  for (unsigned seed = 1; seed <= 8; ++seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> g;
    const int n = 8;
    Eigen::MatrixXd M(5, n);
    for (int i = 0; i < 5; ++i)
      for (int j = 0; j < n; ++j) M(i, j) = g(rng);
    QpData d;
    d.P = M.transpose() * M;
    // A null-space direction of P.
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(M, Eigen::ComputeFullV);
    const Eigen::VectorXd ray = svd.matrixV().col(n - 1);
    d.q = -ray;
    for (int j = 0; j < n; ++j) d.q[j] += 0.01 * g(rng);
    // Rows that the ray does not leave: a_i'ray = 0 (two-sided) or a_i'ray > 0 (lower only).
    d.A.resize(4, n);
    d.l.resize(4);
    d.u.resize(4);
    for (int i = 0; i < 4; ++i) {
      Eigen::VectorXd a(n);
      for (int j = 0; j < n; ++j) a[j] = g(rng);
      if (i < 2) {
        a -= a.dot(ray) * ray;
        d.l[i] = -1.0;
        d.u[i] = 1.0;
      } else {
        a += (1.0 - a.dot(ray)) * ray;
        d.l[i] = -1.0;
        d.u[i] = Inf();
      }
      d.A.row(i) = a.transpose();
    }
    Solver s;
    ASSERT_EQ(SolveData(d, &s), Status::kDualInfeasible) << "seed " << seed;
    EXPECT_EQ(test::DualCertificateViolation(d, s.info().dual_certificate, 1e-6), "")
        << "seed " << seed;
  }
}

TEST(QpSolver, NonConvexIsReported) {
  QpData d;
  d.P = Eigen::Vector2d(1.0, -1.0).asDiagonal();
  d.q = Eigen::Vector2d(0.0, 0.0);
  d.A = Eigen::MatrixXd::Identity(2, 2);
  d.l = Eigen::Vector2d(-1, -1);
  d.u = Eigen::Vector2d(1, 1);
  Solver s;
  EXPECT_EQ(SolveData(d, &s), Status::kNonConvex);
  EXPECT_FALSE(IsSolutionUsable(s.info().status));
}

// ---------------------------------------------------------------- degenerate / cycling

// LP in the form min c'x s.t. G x <= h, x >= 0.
QpData Lp(const Eigen::VectorXd& c, const Eigen::MatrixXd& G, const Eigen::VectorXd& h) {
  const int n = static_cast<int>(c.size()), mg = static_cast<int>(G.rows());
  QpData d;
  d.P = Eigen::MatrixXd::Zero(n, n);
  d.q = c;
  d.A.setZero(mg + n, n);
  d.A.topRows(mg) = G;
  d.A.bottomRows(n).setIdentity();
  d.l.resize(mg + n);
  d.u.resize(mg + n);
  d.l.head(mg).setConstant(-Inf());
  d.u.head(mg) = h;
  d.l.tail(n).setZero();
  d.u.tail(n).setConstant(Inf());
  return d;
}

TEST(QpSolver, BealeCyclingLp) {
  // Beale (1955): the simplex method with the textbook rule cycles; the optimum is -5/4.
  Eigen::VectorXd c(4);
  c << -0.75, 20.0, -0.5, 6.0;
  Eigen::MatrixXd G(3, 4);
  G << 0.25, -8.0, -1.0, 9.0, 0.5, -12.0, -0.5, 3.0, 0.0, 0.0, 1.0, 0.0;
  const QpData d = Lp(c, G, Eigen::Vector3d(0.0, 0.0, 1.0));
  Solver s;
  ASSERT_EQ(SolveData(d, &s), Status::kSolved) << s.info().message;
  EXPECT_NEAR(Objective(d, s.solution().x), -1.25, 1e-9);
  EXPECT_EQ(test::KktViolation(d, s.solution().x, s.solution().y, 1e-7), "");
}

TEST(QpSolver, KuhnCyclingLp) {
  // Kuhn's cycling example (in Balinski–Tucker); optimality is checked by the KKT conditions,
  // which for an LP certify the optimum.
  Eigen::VectorXd c(4);
  c << -2.0, -3.0, 1.0, 12.0;
  Eigen::MatrixXd G(3, 4);
  G << -2.0, -9.0, 1.0, 9.0, 1.0 / 3.0, 1.0, -1.0 / 3.0, -2.0, 2.0, 3.0, -1.0, -12.0;
  const QpData d = Lp(c, G, Eigen::Vector3d(0.0, 0.0, 2.0));
  Solver s;
  ASSERT_EQ(SolveData(d, &s), Status::kSolved) << s.info().message;
  EXPECT_EQ(test::KktViolation(d, s.solution().x, s.solution().y, 1e-7), "");
}

TEST(QpSolver, DuplicatedAndRedundantActiveConstraints) {
  // A random QP whose rows are each repeated three times (once scaled by 2), plus many
  // redundant rows passing through its optimum: same optimum as the plain problem.
  for (unsigned seed = 1; seed <= 6; ++seed) {
    const QpData base = test::RandomFeasibleQp(10, 15, 10, seed, 0.0);
    Solver s0;
    ASSERT_EQ(SolveData(base, &s0), Status::kSolved);
    const Eigen::VectorXd xs = s0.solution().x;
    const int m = static_cast<int>(base.A.rows());
    const int extra = 30;
    QpData d;
    d.P = base.P;
    d.q = base.q;
    d.A.resize(3 * m + extra, 10);
    d.l.resize(3 * m + extra);
    d.u.resize(3 * m + extra);
    d.A << base.A, 2.0 * base.A, base.A, Eigen::MatrixXd::Zero(extra, 10);
    d.l << base.l, 2.0 * base.l, base.l, Eigen::VectorXd::Zero(extra);
    d.u << base.u, 2.0 * base.u, base.u, Eigen::VectorXd::Zero(extra);
    std::mt19937 rng(seed);
    std::normal_distribution<double> g;
    for (int k = 0; k < extra; ++k) {
      // Nonnegative combinations of active rows of the solution, bounded exactly at x*.
      Eigen::VectorXd a = Eigen::VectorXd::Zero(10);
      for (int i = 0; i < m; ++i) {
        const RowState st = s0.solution().working_set[i];
        if (st == RowState::kUpper) a += std::abs(g(rng)) * base.A.row(i).transpose();
        if (st == RowState::kLower) a -= std::abs(g(rng)) * base.A.row(i).transpose();
      }
      d.A.row(3 * m + k) = a.transpose();
      d.l[3 * m + k] = -Inf();
      d.u[3 * m + k] = a.dot(xs);
    }
    Solver s;
    ASSERT_EQ(SolveData(d, &s), Status::kSolved) << "seed " << seed;
    EXPECT_LE((s.solution().x - xs).lpNorm<Eigen::Infinity>(), 1e-7) << "seed " << seed;
    EXPECT_EQ(test::KktViolation(d, s.solution().x, s.solution().y, 1e-7), "");
  }
}

TEST(QpSolver, DegenerateVertexLp) {
  // Many constraints active at the optimal vertex (0, 0) of min x1 + x2 (a highly degenerate
  // vertex: 20 rows through it).
  const int extra = 20;
  QpData d;
  d.P = Eigen::MatrixXd::Zero(2, 2);
  d.q = Eigen::Vector2d(1.0, 1.0);
  d.A.resize(extra, 2);
  d.l.resize(extra);
  d.u.setConstant(extra, Inf());
  for (int k = 0; k < extra; ++k) {
    const double t = (k + 0.5) / extra;
    d.A.row(k) << t, 1.0 - t;  // t x1 + (1 - t) x2 >= 0
    d.l[k] = 0.0;
  }
  Solver s;
  ASSERT_EQ(SolveData(d, &s), Status::kSolved) << s.info().message;
  EXPECT_LE(s.solution().x.lpNorm<Eigen::Infinity>(), 1e-9);
  EXPECT_EQ(test::KktViolation(d, s.solution().x, s.solution().y, 1e-7), "");
}

// ---------------------------------------------------------------- warm start / updates

TEST(QpSolver, WarmStartNeedsNoMoreIterationsThanColdStart) {
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const QpData d = test::RandomFeasibleQp(12, 60, 12, seed, 0.0);
    Solver warm;
    ASSERT_EQ(SolveData(d, &warm), Status::kSolved);
    std::mt19937 rng(seed + 100);
    std::normal_distribution<double> g;
    QpData p = d;
    for (int j = 0; j < p.q.size(); ++j) p.q[j] += 0.01 * g(rng);
    for (int i = 0; i < p.l.size(); ++i) {
      const double shift = 0.01 * g(rng);
      p.l[i] += shift;
      p.u[i] += shift;
    }
    warm.Update(p.q, p.l, p.u);
    ASSERT_EQ(warm.Solve(), Status::kSolved);
    Solver cold;
    ASSERT_EQ(SolveData(p, &cold), Status::kSolved);
    EXPECT_LE(warm.info().iterations, cold.info().iterations) << "seed " << seed;
    EXPECT_LE((warm.solution().x - cold.solution().x).lpNorm<Eigen::Infinity>(), 1e-8);
    // Explicit warm start of a fresh solver from the previous working set.
    Solver seeded;
    seeded.Setup(p.P, p.q, p.A, p.l, p.u);
    seeded.WarmStart(warm.solution().x, warm.solution().y, warm.solution().working_set);
    ASSERT_EQ(seeded.Solve(), Status::kSolved);
    EXPECT_LE(seeded.info().iterations, cold.info().iterations) << "seed " << seed;
    EXPECT_LE((seeded.solution().x - cold.solution().x).lpNorm<Eigen::Infinity>(), 1e-8);
  }
}

TEST(QpSolver, WarmStartFromDualsOfTheSameProblemIsImmediate) {
  const QpData d = test::RandomFeasibleQp(15, 40, 15, 7);
  Solver a;
  ASSERT_EQ(SolveData(d, &a), Status::kSolved);
  Solver b;
  b.Setup(d.P, d.q, d.A, d.l, d.u);
  b.WarmStart(a.solution().x, a.solution().y);
  ASSERT_EQ(b.Solve(), Status::kSolved);
  EXPECT_EQ(b.info().iterations, 0);
  EXPECT_LE((a.solution().x - b.solution().x).lpNorm<Eigen::Infinity>(), 1e-10);
}

TEST(QpSolver, UpdateMatricesMatchesFreshSetup) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const QpData d = test::RandomFeasibleQp(10, 30, 10, seed);
    Solver s;
    ASSERT_EQ(SolveData(d, &s), Status::kSolved);
    QpData p = d;
    p.P += 0.1 * Eigen::MatrixXd::Identity(10, 10);
    p.A.topRows(30) *= 1.01;
    s.Update(p.P, p.A);
    EXPECT_EQ(s.info().status, Status::kNotRun);
    ASSERT_EQ(s.Solve(), Status::kSolved);
    Solver fresh;
    ASSERT_EQ(SolveData(p, &fresh), Status::kSolved);
    EXPECT_LE((s.solution().x - fresh.solution().x).lpNorm<Eigen::Infinity>(), 1e-8);
    EXPECT_EQ(test::KktViolation(p, s.solution().x, s.solution().y, 1e-7), "");
  }
}

TEST(QpSolver, ColdStartAndWarmStartGiveTheSameSolution) {
  const QpData d = test::RandomFeasibleQp(10, 20, 3, 11);  // singular P: proximal loop
  Solver s;
  ASSERT_EQ(SolveData(d, &s), Status::kSolved);
  EXPECT_TRUE(s.info().proximal);
  const double f1 = Objective(d, s.solution().x);
  ASSERT_EQ(s.Solve(), Status::kSolved);  // hot start from its own solution
  EXPECT_NEAR(Objective(d, s.solution().x), f1, 1e-8 * std::max(1.0, std::abs(f1)));
  s.ColdStart();
  ASSERT_EQ(s.Solve(), Status::kSolved);
  EXPECT_NEAR(Objective(d, s.solution().x), f1, 1e-8 * std::max(1.0, std::abs(f1)));
}

// The documented rule (settings.h): with scaling off, P counts as positive definite when its
// smallest eigenvalue exceeds strict_convexity_tol * max(1, largest), is non-convex below
// -nonconvex_tol * max(1, largest), and takes the proximal loop in between. P = Q diag(lambda) Q'
// with a random rotation Q, so no entry shows the spectrum; the largest eigenvalue is 4 (the
// thresholds are 4e-7 and -4e-9) and the row sums of |P| are larger than 4, which is where a
// Cholesky certificate with a looser shift could decide differently.
TEST(QpSolver, ConvexityIsDecidedByTheSmallestEigenvalue) {
  struct Case {
    double lambda_min;
    Status status;
    bool proximal;
  };
  const std::vector<Case> cases = {
      {1e-3, Status::kSolved, false},    {1e-6, Status::kSolved, false},
      {5e-7, Status::kSolved, false},    {3e-7, Status::kSolved, true},
      {1e-9, Status::kSolved, true},     {0.0, Status::kSolved, true},
      {-3e-9, Status::kSolved, true},    {-1e-8, Status::kNonConvex, false},
      {-1e-2, Status::kNonConvex, false}};
  const int n = 6;
  std::mt19937 gen(5);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd G(n, n);
  for (int i = 0; i < G.size(); ++i) G.data()[i] = normal(gen);
  const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(G).householderQ();
  Eigen::VectorXd q(n);
  for (int i = 0; i < n; ++i) q[i] = normal(gen);
  Settings settings;
  settings.scaling_iters = 0;
  for (const Case& c : cases) {
    SCOPED_TRACE("lambda_min = " + std::to_string(c.lambda_min));
    Eigen::VectorXd lambda = Eigen::VectorXd::LinSpaced(n, 1.0, 4.0);
    lambda[0] = c.lambda_min;
    QpData d;
    d.P = Q * lambda.asDiagonal() * Q.transpose();
    d.P = 0.5 * (d.P + d.P.transpose()).eval();
    ASSERT_GT(d.P.cwiseAbs().rowwise().sum().maxCoeff(), 4.0);
    d.q = q;
    d.A = Eigen::MatrixXd::Identity(n, n);
    d.l = Eigen::VectorXd::Constant(n, -10.0);
    d.u = Eigen::VectorXd::Constant(n, 10.0);
    Solver s;
    EXPECT_EQ(SolveData(d, &s, settings), c.status);
    if (c.status == Status::kSolved) {
      EXPECT_EQ(s.info().proximal, c.proximal);
      EXPECT_EQ(test::KktViolation(d, s.solution().x, s.solution().y, 1e-6), "");
    }
  }
}

// ---------------------------------------------------------------- limits

TEST(QpSolver, IterationLimitIsReported) {
  const QpData d = test::RandomFeasibleQp(30, 80, 30, 3);
  Settings st;
  st.max_iter = 2;
  Solver s;
  EXPECT_EQ(SolveData(d, &s, st), Status::kIterationLimit);
  EXPECT_LE(s.info().iterations, 2);
  EXPECT_TRUE(s.solution().x.allFinite());
}

TEST(QpSolver, TimeLimitReturnsBestIterateWithItsStatus) {
  const QpData d = test::RandomFeasibleQp(120, 400, 40, 5);
  Settings st;
  st.time_limit_s = 1e-5;
  Solver s;
  EXPECT_EQ(SolveData(d, &s, st), Status::kTimeLimit);
  EXPECT_TRUE(s.solution().x.allFinite());
  EXPECT_LT(s.info().solve_time_s, 0.5);
  // Without the limit the same problem solves.
  Solver full;
  EXPECT_EQ(SolveData(d, &full), Status::kSolved);
}

// ---------------------------------------------------------------- settings / misuse

TEST(QpSettings, DefaultsAreValid) {
  std::string error = "untouched";
  EXPECT_TRUE(Settings{}.IsValid(&error));
  EXPECT_EQ(error, "");
}

TEST(QpSettings, InvalidValuesAreRejected) {
  const std::vector<std::pair<std::string, std::function<void(Settings*)>>> bad = {
      {"max_iter", [](Settings* s) { s->max_iter = 0; }},
      {"time_limit_s", [](Settings* s) { s->time_limit_s = -1; }},
      {"eps_primal", [](Settings* s) { s->eps_primal = 0; }},
      {"eps_dual", [](Settings* s) { s->eps_dual = NAN; }},
      {"eps_zero", [](Settings* s) { s->eps_zero = 1.0; }},
      {"scaling_iters", [](Settings* s) { s->scaling_iters = -1; }},
      {"proximal_rho", [](Settings* s) { s->proximal_rho = 0; }},
      {"strict_convexity_tol", [](Settings* s) { s->strict_convexity_tol = 1.0; }},
      {"nonconvex_tol", [](Settings* s) { s->nonconvex_tol = -1; }},
      {"max_prox_iter", [](Settings* s) { s->max_prox_iter = 0; }},
      {"eps_prox", [](Settings* s) { s->eps_prox = 0.1; }},
      {"eps_unbounded", [](Settings* s) { s->eps_unbounded = 0; }},
      {"elastic_weight", [](Settings* s) { s->elastic_weight = 0; }},
      {"infinity", [](Settings* s) { s->infinity = 10; }},
  };
  const QpData d = test::RandomFeasibleQp(3, 2, 3, 1);
  for (const auto& [field, spoil] : bad) {
    Settings s;
    spoil(&s);
    std::string error;
    EXPECT_FALSE(s.IsValid(&error)) << field;
    EXPECT_NE(error.find(field), std::string::npos) << error;
    Solver solver;
    EXPECT_THROW(solver.Setup(d.P, d.q, d.A, d.l, d.u, s), srmpc::Error) << field;
  }
}

TEST(QpSolver, MisuseThrowsAndSolveBeforeSetupIsNotRun) {
  Solver s;
  EXPECT_EQ(s.Solve(), Status::kNotRun);
  const QpData d = test::RandomFeasibleQp(3, 2, 3, 1);
  EXPECT_THROW(s.Setup(d.P, Eigen::VectorXd::Zero(4), d.A, d.l, d.u), srmpc::Error);
  Eigen::VectorXd bad_l = d.l;
  bad_l[0] = d.u[0] + 1.0;
  EXPECT_THROW(s.Setup(d.P, d.q, d.A, bad_l, d.u), srmpc::Error);
  s.Setup(d.P, d.q, d.A, d.l, d.u);
  EXPECT_EQ(s.info().status, Status::kNotRun);
  EXPECT_THROW(s.Update(Eigen::MatrixXd::Zero(2, 2), d.A), srmpc::Error);
  EXPECT_THROW(s.WarmStart(Eigen::VectorXd::Zero(2), Eigen::VectorXd::Zero(d.A.rows())),
               srmpc::Error);
}

// ---------------------------------------------------------------- elastic mode

TEST(QpElastic, HardInfeasibleProblemBecomesSolvable) {
  // x1 + x2 >= 2 (soft) against hard boxes x <= 0.5: the cheapest violation is 1.
  QpData d;
  d.P = Eigen::MatrixXd::Identity(2, 2);
  d.q = Eigen::Vector2d::Zero();
  d.A.resize(3, 2);
  d.A << 1, 1, 1, 0, 0, 1;
  d.l = Eigen::Vector3d(2.0, -Inf(), -Inf());
  d.u = Eigen::Vector3d(Inf(), 0.5, 0.5);
  Solver hard;
  ASSERT_EQ(SolveData(d, &hard), Status::kPrimalInfeasible);
  Solver soft;
  const std::vector<int> rows = {0};
  soft.Setup(d.P, d.q, d.A, d.l, d.u, Settings{}, rows);
  ASSERT_EQ(soft.Solve(), Status::kSolved) << soft.info().message;
  EXPECT_NEAR(soft.solution().x[0], 0.5, 1e-9);
  EXPECT_NEAR(soft.solution().x[1], 0.5, 1e-9);
  EXPECT_NEAR(soft.solution().elastic_slack[0], 1.0, 1e-9);
  EXPECT_NEAR(soft.info().elastic_penalty, Settings{}.elastic_weight * 1.0, 1e-3);
  // Hard rows hold exactly.
  EXPECT_LE(soft.solution().x.maxCoeff(), 0.5 + 1e-12);
}

TEST(QpElastic, LargePenaltyReproducesTheFeasibleHardSolution) {
  for (unsigned seed = 1; seed <= 8; ++seed) {
    const QpData d = test::RandomFeasibleQp(10, 30, 10, seed, 0.0);
    Solver hard;
    ASSERT_EQ(SolveData(d, &hard), Status::kSolved);
    std::vector<int> rows;
    for (int i = 0; i < 30; i += 2) rows.push_back(i);
    Settings st;
    st.elastic_weight = 10.0 * std::max(1.0, hard.solution().y.lpNorm<Eigen::Infinity>());
    Solver soft;
    soft.Setup(d.P, d.q, d.A, d.l, d.u, st, rows);
    ASSERT_EQ(soft.Solve(), Status::kSolved) << "seed " << seed;
    EXPECT_LE((soft.solution().x - hard.solution().x).lpNorm<Eigen::Infinity>(), 1e-7)
        << "seed " << seed;
    EXPECT_LE(soft.solution().elastic_slack.lpNorm<Eigen::Infinity>(), 1e-9);
    EXPECT_LE((soft.solution().y - hard.solution().y).lpNorm<Eigen::Infinity>(),
              1e-6 * std::max(1.0, hard.solution().y.lpNorm<Eigen::Infinity>()));
  }
}

// ---------------------------------------------------------------- badly scaled data

// min 1/2 s x'x + t q'x  s.t. 1 <= x1 + x2 <= 2, with s (and t) far from 1: the minimiser is
// found analytically. With s = t it is x = -q projected on the constraint; a badly scaled but
// feasible problem must never be called infeasible.
QpData ScaledProblem(double p_scale, double q_scale) {
  QpData d;
  d.P = p_scale * Eigen::MatrixXd::Identity(2, 2);
  d.q = q_scale * Eigen::Vector2d(1.0, 1.0);
  d.A = Eigen::RowVector2d(1.0, 1.0);
  d.l = Eigen::VectorXd::Constant(1, 1.0);
  d.u = Eigen::VectorXd::Constant(1, 2.0);
  return d;
}

// Certificate checks relative to the data's own scale (the absolute ones of qp_test_util.h would
// call a certificate of 1e-60-sized data zero): each sum against the largest term it adds.
std::string RelativePrimalCertificateViolation(const QpData& d, const Eigen::VectorXd& y) {
  const double yn = y.lpNorm<Eigen::Infinity>();
  if (!(yn > 0)) return "certificate is zero";
  for (int j = 0; j < d.A.cols(); ++j) {
    const double r = d.A.col(j).dot(y), mag = d.A.col(j).cwiseAbs().dot(y.cwiseAbs());
    if (std::abs(r) > 1e-9 * mag) return "(A'y)_" + std::to_string(j) + " is not 0";
  }
  double support = 0, mag = 0;
  for (int i = 0; i < y.size(); ++i) {
    if (std::abs(y[i]) <= 1e-12 * yn) continue;
    const double b = y[i] > 0 ? d.u[i] : d.l[i];
    if (!std::isfinite(b)) return "weight on an infinite bound";
    support += b * y[i];
    mag += std::abs(b * y[i]);
  }
  return support < -1e-9 * mag ? "" : "support is not negative";
}

std::string RelativeDualCertificateViolation(const QpData& d, const Eigen::VectorXd& x) {
  const double xn = x.lpNorm<Eigen::Infinity>();
  if (!(xn > 0)) return "certificate is zero";
  const Eigen::VectorXd px = d.P * x;
  for (int j = 0; j < px.size(); ++j) {
    if (std::abs(px[j]) > 1e-9 * d.P.row(j).cwiseAbs().dot(x.cwiseAbs())) return "Px is not 0";
  }
  if (!(d.q.dot(x) < -1e-9 * d.q.cwiseAbs().dot(x.cwiseAbs()))) return "q'x is not negative";
  for (int i = 0; i < d.A.rows(); ++i) {
    const double ax = d.A.row(i).dot(x), tol = 1e-9 * d.A.row(i).cwiseAbs().dot(x.cwiseAbs());
    if (std::isfinite(d.u[i]) && ax > tol) return "Ax leaves the recession cone (upper)";
    if (std::isfinite(d.l[i]) && ax < -tol) return "Ax leaves the recession cone (lower)";
  }
  return "";
}

TEST(QpBadScaling, HugeHessianOfAFeasibleProblemIsSolved) {
  // P = 1e60 I, q = (1, 1): unconstrained optimum -1e-60 (1, 1) violates x1 + x2 >= 1, so the
  // row is active: x = (0.5, 0.5) (by symmetry and x1 + x2 = 1).
  Solver s;
  const Status st = SolveData(ScaledProblem(1e60, 1.0), &s);
  ASSERT_NE(st, Status::kPrimalInfeasible) << s.info().message;
  ASSERT_EQ(st, Status::kSolved) << s.info().message;
  EXPECT_NEAR(s.solution().x[0], 0.5, 1e-12);
  EXPECT_NEAR(s.solution().x[1], 0.5, 1e-12);
}

TEST(QpBadScaling, HugeAndTinyCostsGiveTheSameMinimiser) {
  // Scaling the whole cost by c > 0 does not move the minimiser: P = c I, q = c (3, -1) has the
  // unconstrained optimum (-3, 1), whose sum -2 is below 1, so x1 + x2 = 1 is active and x is
  // the projection (-3, 1) + 1.5 (1, 1) = (-1.5, 2.5).
  for (const double c : {1e-60, 1e-30, 1.0, 1e30, 1e60}) {
    QpData d = ScaledProblem(c, c);
    d.q = c * Eigen::Vector2d(3.0, -1.0);
    Solver s;
    ASSERT_EQ(SolveData(d, &s), Status::kSolved) << "c = " << c << ": " << s.info().message;
    EXPECT_NEAR(s.solution().x[0], -1.5, 1e-9) << "c = " << c;
    EXPECT_NEAR(s.solution().x[1], 2.5, 1e-9) << "c = " << c;
  }
}

TEST(QpBadScaling, TinyConstraintRowsAreScaledNotIgnored) {
  // 1e-60 (x1 + x2) in [1e-60, 2e-60] is the same constraint as 1 <= x1 + x2 <= 2.
  QpData d = ScaledProblem(1.0, 0.0);
  d.q = Eigen::Vector2d(3.0, -1.0);
  d.A *= 1e-60;
  d.l *= 1e-60;
  d.u *= 1e-60;
  Solver s;
  ASSERT_EQ(SolveData(d, &s), Status::kSolved) << s.info().message;
  EXPECT_NEAR(s.solution().x[0] + s.solution().x[1], 1.0, 1e-9);
  EXPECT_NEAR(s.solution().x[0], -1.5, 1e-9);
}

TEST(QpBadScaling, InfeasibilityOfBadlyScaledDataIsCertifiedOrNotClaimed) {
  // x1 + x2 >= 3 and x1 + x2 <= 1 (two rows), with the rows and the cost scaled far apart:
  // genuinely infeasible. Whatever the scale, a reported certificate must verify on the data.
  for (const double a : {1e-60, 1.0, 1e60}) {
    for (const double c : {1e-60, 1.0, 1e60}) {
      QpData d;
      d.P = c * Eigen::MatrixXd::Identity(2, 2);
      d.q = c * Eigen::Vector2d(1.0, -1.0);
      d.A.setZero(2, 2);
      d.A << a, a, 1.0, 1.0;
      d.l = Eigen::Vector2d(3.0 * a, -Inf());
      d.u = Eigen::Vector2d(Inf(), 1.0);
      Solver s;
      const Status st = SolveData(d, &s);
      // Never a solution; an infeasibility claim only with a certificate that verifies.
      ASSERT_TRUE(st == Status::kPrimalInfeasible || st == Status::kIllConditioned ||
                  st == Status::kNumericalError)
          << "a = " << a << ", c = " << c << ": " << ToString(st);
      if (st == Status::kPrimalInfeasible) {
        EXPECT_EQ(RelativePrimalCertificateViolation(d, s.info().primal_certificate), "")
            << "a = " << a << ", c = " << c;
      }
      // Rows of 1 or 1e-60: the certificate is found at every cost scale. (Rows of 1e60 end in
      // numerical_error, docs/qp.md: no false claim, but no certificate either.)
      if (a != 1e60) {
        EXPECT_EQ(st, Status::kPrimalInfeasible) << "a = " << a << ", c = " << c;
      }
    }
  }
}

TEST(QpBadScaling, UnboundedBadlyScaledLpHasAVerifiedRay) {
  // min -c x1 s.t. 1e40 (x1 - x2) <= 0: unbounded along (1, 1).
  for (const double c : {1e-60, 1.0, 1e60}) {
    QpData d;
    d.P.setZero(2, 2);
    d.q = Eigen::Vector2d(-c, 0.0);
    d.A = Eigen::RowVector2d(1e40, -1e40);
    d.l = Eigen::VectorXd::Constant(1, -Inf());
    d.u = Eigen::VectorXd::Constant(1, 0.0);
    Solver s;
    const Status st = SolveData(d, &s);
    ASSERT_EQ(st, Status::kDualInfeasible) << "c = " << c << ": " << s.info().message;
    EXPECT_EQ(RelativeDualCertificateViolation(d, s.info().dual_certificate), "") << "c = " << c;
  }
}

}  // namespace
}  // namespace srmpc::qp
