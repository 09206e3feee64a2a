// The general SQP on small problems with known closed-form solutions and multipliers: each
// Hessian mode, bounds, equalities, an infeasible linearisation (elastic mode), warm restarts,
// and the KKT residuals recomputed independently at the returned point.
#include "srmpc/nlp/sqp_solver.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "srmpc/common/error.h"

namespace srmpc::nlp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A problem from lambdas (values and analytic derivatives written out by hand).
struct LambdaProblem : NlpProblem {
  int n = 0, m = 0;
  Eigen::VectorXd xl, xu, cl, cu;
  std::function<void(const Eigen::VectorXd&, NlpEvaluation*)> eval;
  std::function<void(const Eigen::VectorXd&, double, const Eigen::VectorXd&, Eigen::MatrixXd*)>
      hess;
  NlpHessian kind = NlpHessian::kNone;

  int num_variables() const override { return n; }
  int num_constraints() const override { return m; }
  void GetBounds(Eigen::VectorXd* a, Eigen::VectorXd* b, Eigen::VectorXd* c,
                 Eigen::VectorXd* d) const override {
    *a = xl;
    *b = xu;
    *c = cl;
    *d = cu;
  }
  bool Evaluate(const Eigen::VectorXd& x, bool, NlpEvaluation* out) override {
    eval(x, out);
    return true;
  }
  NlpHessian hessian_kind() const override { return kind; }
  bool Hessian(const Eigen::VectorXd& x, double sigma, const Eigen::VectorXd& y,
               Eigen::MatrixXd* H) override {
    hess(x, sigma, y, H);
    return true;
  }
};

LambdaProblem Rosenbrock() {
  LambdaProblem p;
  p.n = 2;
  p.xl = Eigen::Vector2d(-kInf, -kInf);
  p.xu = Eigen::Vector2d(kInf, kInf);
  p.cl.resize(0);
  p.cu.resize(0);
  p.eval = [](const Eigen::VectorXd& x, NlpEvaluation* e) {
    const double a = x[1] - x[0] * x[0], b = 1 - x[0];
    e->f = 100 * a * a + b * b;
    e->c.resize(0);
    e->grad = Eigen::Vector2d(-400 * a * x[0] - 2 * b, 200 * a);
    e->jac.resize(0, 2);
  };
  return p;
}

// min x0 + x1 s.t. x0^2 + x1^2 = 2: x* = (-1, -1), y* = 1/2 (grad f + y grad c = 0).
LambdaProblem Circle() {
  LambdaProblem p;
  p.n = 2;
  p.m = 1;
  p.xl = Eigen::Vector2d(-kInf, -kInf);
  p.xu = Eigen::Vector2d(kInf, kInf);
  p.cl = Eigen::VectorXd::Constant(1, 2.0);
  p.cu = p.cl;
  p.eval = [](const Eigen::VectorXd& x, NlpEvaluation* e) {
    e->f = x[0] + x[1];
    e->c = Eigen::VectorXd::Constant(1, x.squaredNorm());
    e->grad = Eigen::Vector2d(1, 1);
    e->jac = 2 * x.transpose();
  };
  p.kind = NlpHessian::kExact;
  p.hess = [](const Eigen::VectorXd&, double, const Eigen::VectorXd& y, Eigen::MatrixXd* H) {
    *H = 2 * y[0] * Eigen::Matrix2d::Identity();
  };
  return p;
}

void ExpectKkt(NlpProblem* p, const Eigen::VectorXd& x, const SqpSolver::Summary& s, double tol) {
  KktResiduals r;
  ASSERT_TRUE(ComputeKktResiduals(p, x, s.y_constraints, s.y_bounds, &r));
  EXPECT_LE(r.stationarity, tol);
  EXPECT_LE(r.max_violation, tol);
  EXPECT_LE(r.complementarity, tol);
  EXPECT_EQ(r.wrong_sign, 0.0);
}

TEST(NlpSqpSolver, DefaultOptionsAreValidAndBadOnesRejected) {
  SqpSolver::Options o;
  std::string error;
  EXPECT_TRUE(o.IsValid(&error)) << error;
  o.backtrack = 1.0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("backtrack"), std::string::npos);
  EXPECT_THROW(SqpSolver{o}, srmpc::Error);
  SqpSolver::Summary s;
  EXPECT_EQ(s.status, SqpSolver::Status::kNotRun);
  EXPECT_FALSE(s.IsSolutionUsable());
}

TEST(NlpSqpSolver, BfgsSolvesRosenbrock) {
  LambdaProblem p = Rosenbrock();
  Eigen::VectorXd x = Eigen::Vector2d(-1.2, 1.0);
  SqpSolver solver;
  SqpSolver::Summary s;
  solver.Solve(&p, &x, &s);
  EXPECT_EQ(s.status, SqpSolver::Status::kConverged) << s.message;
  EXPECT_EQ(s.hessian_used, SqpSolver::HessianMode::kBfgs);
  EXPECT_NEAR(x[0], 1.0, 1e-7);
  EXPECT_NEAR(x[1], 1.0, 1e-7);
  EXPECT_LT(s.iterations, 100);
  ExpectKkt(&p, x, s, 1e-7);
}

TEST(NlpSqpSolver, ActiveBoundHasTheAnalyticMultiplier) {
  // Rosenbrock with x0 <= 0.5: at the optimum x1 = x0^2 = 0.25 and d f/d x0 = -2 (1 - 0.5) = -1,
  // so the bound's multiplier is +1 (upper bound active).
  LambdaProblem p = Rosenbrock();
  p.xu[0] = 0.5;
  Eigen::VectorXd x = Eigen::Vector2d(-1.2, 1.0);
  SqpSolver solver;
  SqpSolver::Summary s;
  solver.Solve(&p, &x, &s);
  ASSERT_EQ(s.status, SqpSolver::Status::kConverged) << s.message;
  EXPECT_NEAR(x[0], 0.5, 1e-9);
  EXPECT_NEAR(x[1], 0.25, 1e-7);
  EXPECT_NEAR(s.y_bounds[0], 1.0, 1e-6);
  EXPECT_NEAR(s.y_bounds[1], 0.0, 1e-9);
  ExpectKkt(&p, x, s, 1e-7);
}

TEST(NlpSqpSolver, ExactAndBfgsAgreeOnAnEqualityWithKnownMultiplier) {
  for (auto mode : {SqpSolver::HessianMode::kExact, SqpSolver::HessianMode::kBfgs}) {
    LambdaProblem p = Circle();
    Eigen::VectorXd x = Eigen::Vector2d(-0.5, -2.0);
    SqpSolver::Options o;
    o.hessian = mode;
    SqpSolver solver(o);
    SqpSolver::Summary s;
    solver.Solve(&p, &x, &s);
    ASSERT_EQ(s.status, SqpSolver::Status::kConverged) << ToString(mode) << ": " << s.message;
    EXPECT_EQ(s.hessian_used, mode);
    EXPECT_NEAR(x[0], -1.0, 1e-8) << ToString(mode);
    EXPECT_NEAR(x[1], -1.0, 1e-8) << ToString(mode);
    EXPECT_NEAR(s.y_constraints[0], 0.5, 1e-7) << ToString(mode);
    ExpectKkt(&p, x, s, 1e-7);
    if (mode == SqpSolver::HessianMode::kExact) {
      EXPECT_LE(s.iterations, 12);
    }
  }
}

TEST(NlpSqpSolver, ElasticModeLeavesAnInfeasibleLinearisation) {
  // c(x) = x^2 = 1 has J = 0 at x = 0: the first QP is infeasible. f = (x - 2)^2 pulls x
  // to the right branch; the solution is x = 1 with y = -(d f/dx)/(d c/dx) = 2 * 1 / 2 = 1.
  LambdaProblem p;
  p.n = 1;
  p.m = 1;
  p.xl = Eigen::VectorXd::Constant(1, -kInf);
  p.xu = Eigen::VectorXd::Constant(1, kInf);
  p.cl = Eigen::VectorXd::Constant(1, 1.0);
  p.cu = p.cl;
  p.eval = [](const Eigen::VectorXd& x, NlpEvaluation* e) {
    e->f = (x[0] - 2) * (x[0] - 2);
    e->c = Eigen::VectorXd::Constant(1, x[0] * x[0]);
    e->grad = Eigen::VectorXd::Constant(1, 2 * (x[0] - 2));
    e->jac = Eigen::MatrixXd::Constant(1, 1, 2 * x[0]);
  };
  Eigen::VectorXd x = Eigen::VectorXd::Zero(1);
  SqpSolver solver;
  SqpSolver::Summary s;
  solver.Solve(&p, &x, &s);
  ASSERT_EQ(s.status, SqpSolver::Status::kConverged) << s.message;
  ASSERT_FALSE(s.per_iteration.empty());
  EXPECT_TRUE(s.per_iteration.front().elastic);
  EXPECT_NEAR(x[0], 1.0, 1e-9);
  EXPECT_NEAR(s.y_constraints[0], 1.0, 1e-7);
  ExpectKkt(&p, x, s, 1e-7);
}

TEST(NlpSqpSolver, GaussNewtonOnConstrainedLeastSquares) {
  // min |r|^2 with r = (x0 - 3, x1 - 3) (GN = 2 J_r'J_r, exact here) subject to x0 + x1 <= 2:
  // by symmetry x0 = x1 = 1, and the row's multiplier is -(d f/d x0) = -2 (1 - 3) = 4.
  LambdaProblem p;
  p.n = 2;
  p.m = 1;
  p.xl = Eigen::Vector2d(-kInf, -kInf);
  p.xu = Eigen::Vector2d(kInf, kInf);
  p.cl = Eigen::VectorXd::Constant(1, -kInf);
  p.cu = Eigen::VectorXd::Constant(1, 2.0);
  p.eval = [](const Eigen::VectorXd& x, NlpEvaluation* e) {
    e->f = (x[0] - 3) * (x[0] - 3) + (x[1] - 3) * (x[1] - 3);
    e->c = Eigen::VectorXd::Constant(1, x[0] + x[1]);
    e->grad = 2 * (x - Eigen::Vector2d(3, 3));
    e->jac = Eigen::RowVector2d(1, 1);
  };
  p.kind = NlpHessian::kGaussNewton;
  p.hess = [](const Eigen::VectorXd&, double sigma, const Eigen::VectorXd&, Eigen::MatrixXd* H) {
    *H = 2 * sigma * Eigen::Matrix2d::Identity();
  };
  Eigen::VectorXd x = Eigen::Vector2d(0, -5);
  SqpSolver solver;
  SqpSolver::Summary s;
  solver.Solve(&p, &x, &s);
  ASSERT_EQ(s.status, SqpSolver::Status::kConverged) << s.message;
  EXPECT_EQ(s.hessian_used, SqpSolver::HessianMode::kGaussNewton);
  EXPECT_NEAR(x[0], 1.0, 1e-9);
  EXPECT_NEAR(x[1], 1.0, 1e-9);
  EXPECT_NEAR(s.y_constraints[0], 4.0, 1e-7);
  EXPECT_LE(s.iterations, 3);  // a QP with an exact Hessian: one step, one check
  ExpectKkt(&p, x, s, 1e-7);
  // A second solve from the optimum reuses the working set and stops at once.
  SqpSolver::Summary s2;
  solver.Solve(&p, &x, &s2);
  EXPECT_EQ(s2.status, SqpSolver::Status::kConverged);
  EXPECT_EQ(s2.iterations, 1);
}

TEST(NlpSqpSolver, RequestedHessianTheProblemLacksIsAnInvalidProblem) {
  LambdaProblem p = Rosenbrock();
  Eigen::VectorXd x = Eigen::Vector2d(0, 0);
  SqpSolver::Options o;
  o.hessian = SqpSolver::HessianMode::kExact;
  SqpSolver solver(o);
  SqpSolver::Summary s;
  solver.Solve(&p, &x, &s);
  EXPECT_EQ(s.status, SqpSolver::Status::kInvalidProblem);
  EXPECT_FALSE(s.IsSolutionUsable());
}

LambdaProblem ConstrainedLeastSquares() {
  // min |x - (3, 3)|^2 s.t. x0 + x1 <= 2: x* = (1, 1), y* = 4 (see GaussNewtonOn... above).
  LambdaProblem p;
  p.n = 2;
  p.m = 1;
  p.xl = Eigen::Vector2d(-kInf, -kInf);
  p.xu = Eigen::Vector2d(kInf, kInf);
  p.cl = Eigen::VectorXd::Constant(1, -kInf);
  p.cu = Eigen::VectorXd::Constant(1, 2.0);
  p.eval = [](const Eigen::VectorXd& x, NlpEvaluation* e) {
    e->f = (x[0] - 3) * (x[0] - 3) + (x[1] - 3) * (x[1] - 3);
    e->c = Eigen::VectorXd::Constant(1, x[0] + x[1]);
    e->grad = 2 * (x - Eigen::Vector2d(3, 3));
    e->jac = Eigen::RowVector2d(1, 1);
  };
  p.kind = NlpHessian::kGaussNewton;
  p.hess = [](const Eigen::VectorXd&, double sigma, const Eigen::VectorXd&, Eigen::MatrixXd* H) {
    *H = 2 * sigma * Eigen::Matrix2d::Identity();
  };
  return p;
}

TEST(NlpSqpSolver, ObjectiveScaleChangesNeitherThePointNorTheMultipliers) {
  for (double scale : {1.0, 0.5, 1e-3}) {
    LambdaProblem p = ConstrainedLeastSquares();
    Eigen::VectorXd x = Eigen::Vector2d(0, -5);
    SqpSolver::Options o;
    o.objective_scale = scale;
    SqpSolver solver(o);
    SqpSolver::Summary s;
    solver.Solve(&p, &x, &s);
    ASSERT_EQ(s.status, SqpSolver::Status::kConverged) << scale << ": " << s.message;
    EXPECT_NEAR(x[0], 1.0, 1e-9) << scale;
    EXPECT_NEAR(x[1], 1.0, 1e-9) << scale;
    EXPECT_NEAR(s.y_constraints[0], 4.0, 1e-7) << scale;  // in the problem's units
    ExpectKkt(&p, x, s, 1e-7);
  }
}

// f = (x - 2)^2, row 0: x <= 0.5 (linear), row 1: x^2 >= 1/16. At x = 0 row 1 has J = 0 and is
// violated, so the first QP is infeasible and goes elastic. The solution is x = 0.5 with row 0
// active, y_0 = -f'(0.5) = 3.
struct TwoRowProblem : LambdaProblem {
  std::vector<int> elastic;  // empty: the default (all rows)
  double largest_x = -kInf;  // over every evaluated point
  TwoRowProblem() {
    n = 1;
    m = 2;
    xl = Eigen::VectorXd::Constant(1, -kInf);
    xu = Eigen::VectorXd::Constant(1, kInf);
    cl = Eigen::Vector2d(-kInf, 1.0 / 16);
    cu = Eigen::Vector2d(0.5, kInf);
    eval = [this](const Eigen::VectorXd& x, NlpEvaluation* e) {
      largest_x = std::max(largest_x, x[0]);
      e->f = (x[0] - 2) * (x[0] - 2);
      e->c = Eigen::Vector2d(x[0], x[0] * x[0]);
      e->grad = Eigen::VectorXd::Constant(1, 2 * (x[0] - 2));
      e->jac = Eigen::Vector2d(1, 2 * x[0]);
    };
  }
  std::vector<int> elastic_rows() const override {
    return elastic.empty() ? NlpProblem::elastic_rows() : elastic;
  }
};

TEST(NlpSqpSolver, OnlyTheProblemsElasticRowsAreSoftened) {
  SqpSolver::Options o;
  o.elastic_weight = 1.0;  // cheap slack: a softened row 0 would be given up for f
  {
    TwoRowProblem p;
    p.elastic = {1};
    Eigen::VectorXd x = Eigen::VectorXd::Zero(1);
    SqpSolver solver(o);
    SqpSolver::Summary s;
    solver.Solve(&p, &x, &s);
    ASSERT_EQ(s.status, SqpSolver::Status::kConverged) << s.message;
    ASSERT_FALSE(s.per_iteration.empty());
    EXPECT_TRUE(s.per_iteration.front().elastic);
    EXPECT_LE(p.largest_x, 0.5 + 1e-12);  // the hard row held at every evaluated point
    EXPECT_NEAR(x[0], 0.5, 1e-9);
    EXPECT_NEAR(s.y_constraints[0], 3.0, 1e-7);
    ExpectKkt(&p, x, s, 1e-7);
  }
  {
    // The same problem with every row elastic: the first elastic step leaves row 0.
    TwoRowProblem p;
    Eigen::VectorXd x = Eigen::VectorXd::Zero(1);
    SqpSolver solver(o);
    SqpSolver::Summary s;
    solver.Solve(&p, &x, &s);
    EXPECT_GT(p.largest_x, 0.5 + 1e-3);
  }
}

TEST(NlpSqpSolver, ReturnBestIterateReturnsTheLeastViolationWhenStoppedEarly) {
  // The circle equality from far away: every iterate is infeasible for a few iterations, so
  // the best one is the one of least violation.
  for (int iterations : {1, 2, 3, 4}) {
    LambdaProblem p = Circle();
    Eigen::VectorXd x = Eigen::Vector2d(-4.0, 0.3);
    SqpSolver::Options o;
    o.max_iterations = iterations;
    o.return_best_iterate = true;
    SqpSolver solver(o);
    SqpSolver::Summary s;
    solver.Solve(&p, &x, &s);
    ASSERT_FALSE(s.per_iteration.empty());
    // The returned violation recomputed independently: |x|^2 - 2.
    EXPECT_NEAR(s.max_violation, std::abs(x.squaredNorm() - 2.0), 1e-12);
    for (const auto& it : s.per_iteration) {
      if (it.max_violation <= o.feasibility_tolerance) {
        EXPECT_LE(s.max_violation, o.feasibility_tolerance) << iterations;
      } else {
        EXPECT_LE(s.max_violation, it.max_violation) << iterations;
      }
    }
  }
}

TEST(NlpSqpSolver, StepOrMeritTerminationStopsOnTheScaledStep) {
  LambdaProblem p = ConstrainedLeastSquares();
  Eigen::VectorXd x = Eigen::Vector2d(0, -5);
  SqpSolver::Options o;
  o.termination = SqpSolver::Termination::kStepOrMerit;
  o.step_tolerance = 1e-6;
  o.step_scale = Eigen::Vector2d(2.0, 0.5);
  SqpSolver solver(o);
  SqpSolver::Summary s;
  solver.Solve(&p, &x, &s);
  ASSERT_EQ(s.status, SqpSolver::Status::kConverged) << s.message;
  EXPECT_NEAR(x[0], 1.0, 1e-6);
  EXPECT_NEAR(x[1], 1.0, 1e-6);
  ASSERT_FALSE(s.per_iteration.empty());
  // The first step is (1, 6) (one exact QP step); scaled by (2, 0.5) its norm is 12.
  EXPECT_NEAR(s.per_iteration.front().step_norm, 12.0, 1e-9);
  EXPECT_LE(s.iterations, 3);

  // A scale of the wrong size is an invalid problem; a non-positive one invalid options.
  o.step_scale = Eigen::Vector3d(1, 1, 1);
  SqpSolver wrong(o);
  x = Eigen::Vector2d(0, -5);
  wrong.Solve(&p, &x, &s);
  EXPECT_EQ(s.status, SqpSolver::Status::kInvalidProblem);
  o.step_scale = Eigen::Vector2d(1, 0);
  std::string error;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("step_scale"), std::string::npos);
}

}  // namespace
}  // namespace srmpc::nlp
