#include "srmpc/nlp/sqp_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "srmpc/common/error.h"
#include "srmpc/common/summary.h"
#include "srmpc/common/timing.h"
#include "srmpc/common/validation.h"
#include "srmpc/qp/solver.h"

namespace srmpc::nlp {
namespace {

// Bounds at or beyond srmpc::qp's infinity count as absent (as they do in the QP).
constexpr double kInfinity = 1e20;
bool IsFiniteBound(double b) { return std::abs(b) < kInfinity; }

double RowViolation(double a, double l, double u) {
  double v = 0;
  if (IsFiniteBound(l)) v = std::max(v, l - a);
  if (IsFiniteBound(u)) v = std::max(v, a - u);
  return v;
}

double MaxViolation(const Eigen::VectorXd& a, const Eigen::VectorXd& l, const Eigen::VectorXd& u) {
  double v = 0;
  for (Eigen::Index i = 0; i < a.size(); ++i) v = std::max(v, RowViolation(a[i], l[i], u[i]));
  return v;
}

// Summed violation of the rows listed in `rows` (in that order).
double SumViolation(const Eigen::VectorXd& a, const Eigen::VectorXd& l, const Eigen::VectorXd& u,
                    const std::vector<int>& rows) {
  double v = 0;
  for (int i : rows) v += RowViolation(a[i], l[i], u[i]);
  return v;
}

// max_i |y_i| * distance of a_i to the bound the sign of y_i selects; a multiplier that points
// at an absent bound goes to *wrong_sign instead.
void Complementarity(const Eigen::VectorXd& a, const Eigen::VectorXd& l, const Eigen::VectorXd& u,
                     const Eigen::VectorXd& y, double* compl_out, double* wrong_sign) {
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    if (y[i] > 0) {
      if (IsFiniteBound(u[i])) {
        *compl_out = std::max(*compl_out, y[i] * std::abs(u[i] - a[i]));
      } else {
        *wrong_sign = std::max(*wrong_sign, y[i]);
      }
    } else if (y[i] < 0) {
      if (IsFiniteBound(l[i])) {
        *compl_out = std::max(*compl_out, -y[i] * std::abs(a[i] - l[i]));
      } else {
        *wrong_sign = std::max(*wrong_sign, -y[i]);
      }
    }
  }
}

bool EvaluationIsSane(const NlpEvaluation& e, int n, int m, bool with_derivatives) {
  if (!std::isfinite(e.f) || e.c.size() != m || !e.c.allFinite()) return false;
  if (!with_derivatives) return true;
  return e.grad.size() == n && e.grad.allFinite() && e.jac.rows() == m && e.jac.cols() == n &&
         e.jac.allFinite();
}

// Least-squares multipliers of the rows active or violated at the start (see the header).
Eigen::VectorXd InitialMultipliers(const NlpEvaluation& ev, const Eigen::VectorXd& cl,
                                   const Eigen::VectorXd& cu) {
  const int m = static_cast<int>(ev.c.size());
  Eigen::VectorXd y = Eigen::VectorXd::Zero(m);
  std::vector<int> active;
  for (int i = 0; i < m; ++i) {
    const double tol = 1e-8 * std::max(1.0, std::abs(ev.c[i]));
    if ((IsFiniteBound(cl[i]) && ev.c[i] <= cl[i] + tol) ||
        (IsFiniteBound(cu[i]) && ev.c[i] >= cu[i] - tol)) {
      active.push_back(i);
    }
  }
  if (active.empty()) return y;
  Eigen::MatrixXd JtA(ev.jac.cols(), active.size());
  for (std::size_t k = 0; k < active.size(); ++k) JtA.col(k) = ev.jac.row(active[k]).transpose();
  const Eigen::VectorXd ya = JtA.completeOrthogonalDecomposition().solve(-ev.grad);
  for (std::size_t k = 0; k < active.size(); ++k) {
    const int i = active[k];
    const double v = ya[k];
    if (!std::isfinite(v)) continue;
    if (v > 0 && IsFiniteBound(cu[i])) y[i] = v;
    if (v < 0 && IsFiniteBound(cl[i])) y[i] = v;
  }
  return y;
}

// Makes a symmetric matrix positive definite by a shift along the identity when its smallest
// eigenvalue is below floor = regularization * max(1, largest): the QP solver needs strict
// convexity, and the shift keeps the step a descent direction of the merit function.
void Convexify(double regularization, Eigen::MatrixXd* H) {
  *H = 0.5 * (*H + H->transpose()).eval();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(*H, Eigen::EigenvaluesOnly);
  const double lmin = es.eigenvalues().minCoeff(), lmax = es.eigenvalues().maxCoeff();
  const double floor = regularization * std::max(1.0, std::abs(lmax));
  if (lmin < floor) H->diagonal().array() += floor - lmin;
}

// Damped BFGS (Powell) update of B with the step s and the change r of the Lagrangian's
// gradient; the first update scales the initial identity (Shanno-Phua).
void DampedBfgsUpdate(const Eigen::VectorXd& step, const Eigen::VectorXd& yv, bool* scaled,
                      Eigen::MatrixXd* B) {
  if (!*scaled) {
    const double sy = step.dot(yv), yy = yv.squaredNorm();
    if (sy > 0 && yy > 0) {
      *B *= yy / sy;
      *scaled = true;
    }
  }
  const Eigen::VectorXd Bs = *B * step;
  const double sBs = step.dot(Bs), sy = step.dot(yv);
  Eigen::VectorXd r = yv;
  if (sy < 0.2 * sBs) {
    const double theta = 0.8 * sBs / (sBs - sy);
    r = theta * yv + (1 - theta) * Bs;
  }
  const double sr = step.dot(r);
  if (sBs > 1e-300 && sr > 1e-300) {
    B->noalias() += r * r.transpose() / sr;
    B->noalias() -= Bs * Bs.transpose() / sBs;
  }
}

}  // namespace

std::string SqpSolver::Summary::BriefReport() const {
  return BriefReportLine(ToString(status), message,
                         {{"iterations", double(iterations)},
                          {"qp_iterations", double(qp_iterations)},
                          {"max_violation", max_violation},
                          {"time_ms", time_ms}});
}

const char* ToString(SqpSolver::Status status) {
  using S = SqpSolver::Status;
  switch (status) {
    case S::kNotRun:
      return "not_run";
    case S::kConverged:
      return "converged";
    case S::kIterationLimit:
      return "iteration_limit";
    case S::kTimeLimit:
      return "time_limit";
    case S::kInfeasible:
      return "infeasible";
    case S::kLineSearchFailed:
      return "line_search_failed";
    case S::kQpFailed:
      return "qp_failed";
    case S::kEvaluationFailed:
      return "evaluation_failed";
    case S::kInvalidProblem:
      return "invalid_problem";
  }
  return "unknown";
}

const char* ToString(SqpSolver::HessianMode mode) {
  using H = SqpSolver::HessianMode;
  switch (mode) {
    case H::kAuto:
      return "auto";
    case H::kExact:
      return "exact";
    case H::kGaussNewton:
      return "gauss_newton";
    case H::kBfgs:
      return "bfgs";
  }
  return "unknown";
}

bool SqpSolver::Options::IsValid(std::string* error) const {
  if (max_iterations < 1) return Fail(error, "sqp_solver.max_iterations: must be >= 1");
  const auto in01 = [](double v) { return v > 0 && v < 1; };
  if (!in01(stationarity_tolerance))
    return Fail(error, "sqp_solver.stationarity_tolerance: must be in (0, 1)");
  if (!in01(feasibility_tolerance))
    return Fail(error, "sqp_solver.feasibility_tolerance: must be in (0, 1)");
  if (!in01(complementarity_tolerance))
    return Fail(error, "sqp_solver.complementarity_tolerance: must be in (0, 1)");
  if (!in01(acceptable_tolerance))
    return Fail(error, "sqp_solver.acceptable_tolerance: must be in (0, 1)");
  if (!(step_tolerance >= 0 && step_tolerance < 1))
    return Fail(error, "sqp_solver.step_tolerance: must be in [0, 1)");
  if (!in01(merit_tolerance)) return Fail(error, "sqp_solver.merit_tolerance: must be in (0, 1)");
  if (step_scale.size() > 0 && !(step_scale.allFinite() && step_scale.minCoeff() > 0)) {
    return Fail(error, "sqp_solver.step_scale: must be empty or finite and > 0");
  }
  if (!(objective_scale > 0 && std::isfinite(objective_scale))) {
    return Fail(error, "sqp_solver.objective_scale: must be finite and > 0");
  }
  if (!in01(hessian_regularization))
    return Fail(error, "sqp_solver.hessian_regularization: must be in (0, 1)");
  if (!(armijo > 0 && armijo < 0.5)) return Fail(error, "sqp_solver.armijo: must be in (0, 0.5)");
  if (!in01(backtrack)) return Fail(error, "sqp_solver.backtrack: must be in (0, 1)");
  if (max_line_search < 1) return Fail(error, "sqp_solver.max_line_search: must be >= 1");
  if (!(penalty_initial > 0)) return Fail(error, "sqp_solver.penalty_initial: must be > 0");
  if (!(penalty_margin > 1)) return Fail(error, "sqp_solver.penalty_margin: must be > 1");
  if (!(elastic_weight > 0)) return Fail(error, "sqp_solver.elastic_weight: must be > 0");
  if (!(time_limit_s >= 0)) return Fail(error, "sqp_solver.time_limit_s: must be >= 0");
  return qp.IsValid(error);
}

// What lives across Solve calls: the two QP solvers (their working sets are the warm start of
// the next QP) and the matrices they are built from.
struct SqpSolver::Impl {
  Options o;
  qp::Solver hard, elastic;
  int hard_n = -1, hard_m = -1;        // the dimensions `hard` was set up for
  std::vector<int> elastic_soft_rows;  // the QP rows `elastic` was set up to soften
  int elastic_n = -1;
  Eigen::MatrixXd B, H, P, A;  // BFGS matrix, NLP Hessian, QP Hessian, QP rows
  Eigen::VectorXd q, l, u;
  Eigen::VectorXd d, yq_c, yq_x;  // the QP's step and multipliers (problem units)
  // The per-call state of SqpRun, kept here so that a real-time caller (a controller solving
  // one small problem per sample) allocates it once, not at every Solve.
  struct State {
    Eigen::VectorXd xl, xu, cl, cu;
    std::vector<int> elastic_rows;
    Eigen::VectorXd x, x_try, last_evaluated;
    NlpEvaluation ev, trial, trial_soc;
    Eigen::VectorXd y_c, y_x;
    Eigen::VectorXd best_x, best_y_c, best_y_x;
  } state;
};

namespace {

// One Solve call: the iterate x with its evaluation, the multipliers, the penalty and the best
// iterate so far, advanced one SQP iteration at a time. The QP has the variable bounds as its
// first n rows and the NLP's constraints after them.
class SqpRun {
 public:
  using Options = SqpSolver::Options;
  using Status = SqpSolver::Status;
  using Iteration = SqpSolver::Iteration;

  SqpRun(SqpSolver::Impl* w, NlpProblem* problem, SqpSolver::Summary* s)
      : w_(*w),
        o_(w->o),
        problem_(*problem),
        s_(*s),
        xl_(w->state.xl),
        xu_(w->state.xu),
        cl_(w->state.cl),
        cu_(w->state.cu),
        elastic_rows_(w->state.elastic_rows),
        x_(w->state.x),
        x_try_(w->state.x_try),
        last_evaluated_(w->state.last_evaluated),
        ev_(w->state.ev),
        trial_(w->state.trial),
        trial_soc_(w->state.trial_soc),
        y_c_(w->state.y_c),
        y_x_(w->state.y_x),
        best_x_(w->state.best_x),
        best_y_c_(w->state.best_y_c),
        best_y_x_(w->state.best_y_x) {
    last_evaluated_.resize(0);  // nothing evaluated in this call yet
  }

  void Solve(Eigen::VectorXd* x_io) {
    t0_ = Clock::now();
    if (Prepare(*x_io)) {
      Stop(Status::kIterationLimit, "iteration limit reached");
      for (int it = 0; it < o_.max_iterations && Iterate(it); ++it) {
      }
      Finish();
      *x_io = x_;
    }
    s_.time_ms = MsSince(t0_);
    s_.qp_time_ms = qp_ms_;
    s_.evaluation_time_ms = eval_ms_;
  }

 private:
  void Stop(Status status, std::string message) {
    s_.status = status;
    s_.message = std::move(message);
  }

  // Checks the problem, picks the Hessian mode and evaluates the start point.
  bool Prepare(const Eigen::VectorXd& x0) {
    n_ = problem_.num_variables();
    m_ = problem_.num_constraints();
    if (n_ < 1 || m_ < 0 || x0.size() != n_ || !x0.allFinite()) {
      Stop(Status::kInvalidProblem,
           "the start point does not match the problem's n or is not finite");
      return false;
    }
    if (o_.step_scale.size() != 0 && o_.step_scale.size() != n_) {
      Stop(Status::kInvalidProblem, "Options::step_scale does not have the problem's n entries");
      return false;
    }
    problem_.GetBounds(&xl_, &xu_, &cl_, &cu_);
    if (xl_.size() != n_ || xu_.size() != n_ || cl_.size() != m_ || cu_.size() != m_ ||
        xl_.hasNaN() || xu_.hasNaN() || cl_.hasNaN() || cu_.hasNaN() ||
        (xl_.array() > xu_.array()).any() || (cl_.array() > cu_.array()).any()) {
      Stop(Status::kInvalidProblem, "bounds of the wrong size, NaN or with lower > upper");
      return false;
    }
    elastic_rows_ = problem_.elastic_rows();
    for (int i : elastic_rows_) {
      if (i < 0 || i >= m_) {
        Stop(Status::kInvalidProblem, "an elastic row index is outside the constraints");
        return false;
      }
    }
    if (!PickHessianMode()) return false;
    x_ = x0;
    Project(&x_);
    if (!Evaluate(x_, true, &ev_)) {
      Stop(Status::kEvaluationFailed, "the problem cannot be evaluated at the start point");
      return false;
    }
    ev_has_derivatives_ = true;
    y_c_.setZero(m_);
    y_x_.setZero(n_);
    if (mode_ == SqpSolver::HessianMode::kExact && m_ > 0) y_c_ = InitialMultipliers(ev_, cl_, cu_);
    w_.B.setIdentity(n_, n_);
    mu_ = o_.penalty_initial;
    const int rows = n_ + m_;
    w_.A.setZero(rows, n_);
    w_.A.topRows(n_).setIdentity();
    w_.l.resize(rows);
    w_.u.resize(rows);
    RememberIfBest();
    return true;
  }

  bool PickHessianMode() {
    using H = SqpSolver::HessianMode;
    const NlpHessian kind = problem_.hessian_kind();
    mode_ = o_.hessian;
    if (mode_ == H::kAuto) {
      mode_ = kind == NlpHessian::kExact         ? H::kExact
              : kind == NlpHessian::kGaussNewton ? H::kGaussNewton
                                                 : H::kBfgs;
    }
    if ((mode_ == H::kExact && kind != NlpHessian::kExact) ||
        (mode_ == H::kGaussNewton && kind != NlpHessian::kGaussNewton)) {
      Stop(Status::kInvalidProblem,
           std::string("the problem offers no ") + ToString(mode_) + " Hessian");
      return false;
    }
    s_.hessian_used = mode_;
    return true;
  }

  bool Evaluate(const Eigen::VectorXd& x, bool with_derivatives, NlpEvaluation* e) {
    const auto te = Clock::now();
    ++s_.evaluations;
    const bool ok =
        problem_.Evaluate(x, with_derivatives, e) && EvaluationIsSane(*e, n_, m_, with_derivatives);
    eval_ms_ += MsSince(te);
    // What the problem caches now belongs to x (nothing, when the evaluation failed).
    if (ok) {
      last_evaluated_ = x;
    } else {
      last_evaluated_.resize(0);
    }
    return ok;
  }

  // Projects *x onto the bounds (Options::project_onto_bounds; else leaves it).
  void Project(Eigen::VectorXd* x) const {
    if (o_.project_onto_bounds) *x = x->cwiseMax(xl_).cwiseMin(xu_);
  }
  double Violation(const Eigen::VectorXd& x, const NlpEvaluation& e) const {
    return std::max(MaxViolation(e.c, cl_, cu_), MaxViolation(x, xl_, xu_));
  }
  double Merit(const NlpEvaluation& e) const {
    return e.f + mu_ * SumViolation(e.c, cl_, cu_, elastic_rows_);
  }
  double StepNorm(const Eigen::VectorXd& d) const {
    if (o_.step_scale.size() == 0) return d.lpNorm<Eigen::Infinity>();
    return (d.array() / o_.step_scale.array()).abs().maxCoeff();
  }
  bool StepVanished(double step_norm) const {
    if (o_.termination == SqpSolver::Termination::kStepOrMerit)
      return step_norm <= o_.step_tolerance;
    return step_norm <= o_.step_tolerance * std::max(1.0, x_.lpNorm<Eigen::Infinity>());
  }

  // The best accepted iterate: feasible beats infeasible, then the lower f (feasible) or the
  // lower violation (infeasible).
  void RememberIfBest() {
    if (!o_.return_best_iterate) return;
    const double v = Violation(x_, ev_);
    const bool feasible = v <= o_.feasibility_tolerance;
    bool better = true;
    if (have_best_ && feasible != best_feasible_) {
      better = feasible;
    } else if (have_best_) {
      better = feasible ? ev_.f < best_f_ : v < best_violation_;
    }
    if (!better) return;
    have_best_ = true;
    best_x_ = x_;
    best_f_ = ev_.f;
    best_violation_ = v;
    best_feasible_ = feasible;
    best_y_c_ = y_c_;
    best_y_x_ = y_x_;
  }

  // The Hessian of the QP at x (into w_.H, unscaled).
  bool BuildHessian() {
    if (mode_ == SqpSolver::HessianMode::kBfgs) {
      w_.H = w_.B;
      return true;
    }
    if (!ev_has_derivatives_) {
      // The problem computes its Hessian from the derivatives of the last evaluation at x.
      NlpEvaluation full;
      if (!Evaluate(x_, true, &full)) return false;
      ev_ = std::move(full);
      ev_has_derivatives_ = true;
    }
    const auto th = Clock::now();
    ++s_.hessian_evaluations;
    const bool ok = problem_.Hessian(x_, 1.0, y_c_, &w_.H);
    eval_ms_ += MsSince(th);
    if (!ok || w_.H.rows() != n_ || w_.H.cols() != n_ || !w_.H.allFinite()) return false;
    if (o_.convexify) Convexify(o_.hessian_regularization, &w_.H);
    return true;
  }

  qp::Status RunQp(qp::Solver* solver) {
    const auto tq = Clock::now();
    const qp::Status st = solver->Solve();
    qp_ms_ += MsSince(tq);
    return st;
  }

  // The QP subproblem at x, hot-started from the last working set; in elastic mode when the
  // linearisation is infeasible. Returns the solver that solved it, or nullptr.
  qp::Solver* SolveSubproblem(Iteration* info) {
    const double sc = o_.objective_scale;
    w_.P = sc * w_.H;
    w_.q = sc * ev_.grad;
    w_.A.bottomRows(m_) = ev_.jac;
    w_.l.head(n_) = xl_ - x_;
    w_.u.head(n_) = xu_ - x_;
    w_.l.tail(m_) = cl_ - ev_.c;
    w_.u.tail(m_) = cu_ - ev_.c;
    qp::Settings hard_settings = o_.qp;
    hard_settings.warm_start = o_.warm_start;
    if (w_.hard_n != n_ || w_.hard_m != m_) {
      w_.hard.Setup(w_.P, w_.q, w_.A, w_.l, w_.u, hard_settings);
      w_.hard_n = n_;
      w_.hard_m = m_;
    } else {
      w_.hard.Update(w_.P, w_.A);
      w_.hard.Update(w_.q, w_.l, w_.u);
      if (!o_.warm_start) w_.hard.ColdStart();
    }
    qp::Status st = RunQp(&w_.hard);
    last_qp_status_ = st;
    info->qp_iterations = w_.hard.info().iterations;
    if (st != qp::Status::kPrimalInfeasible || elastic_rows_.empty()) {
      return qp::IsSolutionUsable(st) ? &w_.hard : nullptr;
    }
    std::vector<int> soft(elastic_rows_.size());
    for (std::size_t k = 0; k < soft.size(); ++k) soft[k] = n_ + elastic_rows_[k];
    if (w_.elastic_n != n_ || w_.elastic_soft_rows != soft) {
      qp::Settings es = hard_settings;
      es.elastic_weight = o_.elastic_weight * sc;
      w_.elastic.Setup(w_.P, w_.q, w_.A, w_.l, w_.u, es, soft);
      w_.elastic_n = n_;
      w_.elastic_soft_rows = soft;
    } else {
      w_.elastic.Update(w_.P, w_.A);
      w_.elastic.Update(w_.q, w_.l, w_.u);
    }
    st = RunQp(&w_.elastic);
    info->qp_iterations += w_.elastic.info().iterations;
    info->elastic = true;
    last_qp_status_ = st;
    return qp::IsSolutionUsable(st) ? &w_.elastic : nullptr;
  }

  // KKT residuals at x with the QP's multipliers (for d -> 0 they are the NLP's).
  void KktAtIterate(const Eigen::VectorXd& yq_c, const Eigen::VectorXd& yq_x, Iteration* info) {
    info->stationarity = (ev_.grad + ev_.jac.transpose() * yq_c + yq_x).lpNorm<Eigen::Infinity>();
    double wrong = 0;
    Complementarity(ev_.c, cl_, cu_, yq_c, &info->complementarity, &wrong);
    Complementarity(x_, xl_, xu_, yq_x, &info->complementarity, &wrong);
  }

  // The tests before any trial step: a KKT point, or a vanishing step. True = stop.
  bool StopsBeforeLineSearch(const Iteration& info) {
    const bool feasible = info.max_violation <= o_.feasibility_tolerance;
    if (o_.termination == SqpSolver::Termination::kKkt && !info.elastic &&
        info.stationarity <= o_.stationarity_tolerance * GradScale() && feasible &&
        info.complementarity <= o_.complementarity_tolerance) {
      Stop(Status::kConverged, "KKT conditions satisfied");
      return true;
    }
    if (!StepVanished(info.step_norm)) return false;
    if (feasible) {
      Stop(Status::kConverged, "the step vanished at a feasible point");
    } else {
      Stop(Status::kInfeasible, "the step vanished at an infeasible point (least violation)");
    }
    return true;
  }
  double GradScale() const { return std::max(1.0, ev_.grad.lpNorm<Eigen::Infinity>()); }

  // Armijo backtracking on the l1 merit along d (with one second-order correction after a
  // rejected full step, Options::second_order_correction). On success the accepted point and
  // its evaluation are in x_try_ / trial_.
  struct LineSearchResult {
    bool accepted = false;
    bool with_derivatives = false;  // trial_ has the derivatives
    bool soc = false;
    double alpha = 0;
    double merit0 = 0, merit = 0;
  };
  LineSearchResult LineSearch(const Eigen::VectorXd& d, const qp::Solver& solver, bool elastic) {
    LineSearchResult r;
    const double sum0 = SumViolation(ev_.c, cl_, cu_, elastic_rows_);
    r.merit0 = ev_.f + mu_ * sum0;
    const double lin_sum = elastic ? solver.solution().elastic_slack.sum() : 0.0;
    double D = ev_.grad.dot(d) + mu_ * (lin_sum - sum0);  // directional derivative of the merit
    // Not a descent estimate (constraints drive the step): the QP model's curvature along d.
    if (!(D < 0)) D = -std::abs(d.dot(w_.P * d));
    double alpha = 1.0;
    for (int ls = 0; ls < o_.max_line_search; ++ls, alpha *= o_.backtrack) {
      x_try_ = x_ + alpha * d;
      Project(&x_try_);
      const bool want = ls == 0 && o_.derivatives_at_full_step;
      const bool ok = Evaluate(x_try_, want, &trial_);
      if (ok && Merit(trial_) <= r.merit0 + o_.armijo * alpha * D) {
        r.accepted = true;
        r.with_derivatives = want;
        r.alpha = alpha;
        r.merit = Merit(trial_);
        return r;
      }
      if (ls == 0 && ok && o_.second_order_correction && m_ > 0 && !elastic &&
          TrySecondOrderCorrection(d, r.merit0, D, want)) {
        r.accepted = r.soc = true;
        r.with_derivatives = want;
        r.alpha = alpha;
        r.merit = Merit(trial_);
        return r;
      }
    }
    return r;
  }

  // Shifts the linearised constraints by the curvature the full step met,
  // c(x + d) - c(x) - J d, and re-solves (same matrices: a hot start).
  bool TrySecondOrderCorrection(const Eigen::VectorXd& d, double merit0, double D, bool want) {
    const Eigen::VectorXd curvature = trial_.c - ev_.c - ev_.jac * d;
    w_.l.tail(m_) = cl_ - ev_.c - curvature;
    w_.u.tail(m_) = cu_ - ev_.c - curvature;
    w_.hard.Update(w_.q, w_.l, w_.u);
    const qp::Status st = RunQp(&w_.hard);
    s_.qp_iterations += w_.hard.info().iterations;
    if (!qp::IsSolutionUsable(st)) return false;
    Eigen::VectorXd x_soc = x_ + w_.hard.solution().x;
    Project(&x_soc);
    if (!Evaluate(x_soc, want, &trial_soc_) || !(Merit(trial_soc_) <= merit0 + o_.armijo * D)) {
      return false;
    }
    x_try_ = x_soc;
    std::swap(trial_, trial_soc_);
    return true;
  }

  // One SQP iteration; false = stop (status set).
  bool Iterate(int it) {
    const auto ti = Clock::now();
    if (o_.time_limit_s > 0 && MsSince(t0_) > 1000.0 * o_.time_limit_s) {
      Stop(Status::kTimeLimit, "time limit reached");
      return false;
    }
    Iteration info;
    info.f = ev_.f;
    info.max_violation = Violation(x_, ev_);
    const auto done = [&](bool go_on) {
      info.time_ms = MsSince(ti);
      s_.per_iteration.push_back(info);
      return go_on;
    };
    if (!BuildHessian()) {
      Stop(Status::kEvaluationFailed, "the Hessian cannot be evaluated at an iterate");
      return false;
    }
    last_qp_status_ = qp::Status::kNotRun;
    qp::Solver* solver = SolveSubproblem(&info);
    s_.qp_iterations += info.qp_iterations;
    ++s_.iterations;
    if (!solver) {
      Stop(Status::kQpFailed, std::string("QP subproblem failed at iteration ") +
                                  std::to_string(it + 1) + ": " + qp::ToString(last_qp_status_));
      return done(false);
    }
    // Kept in the workspace: a real-time caller solves many small problems, and these
    // buffers are then allocated once.
    Eigen::VectorXd& d = w_.d;
    Eigen::VectorXd& yq_x = w_.yq_x;
    Eigen::VectorXd& yq_c = w_.yq_c;
    d = solver->solution().x;
    yq_x = solver->solution().y.head(n_) / o_.objective_scale;
    yq_c = solver->solution().y.tail(m_) / o_.objective_scale;
    const bool kkt = o_.termination == SqpSolver::Termination::kKkt;
    if (kkt) KktAtIterate(yq_c, yq_x, &info);  // kStepOrMerit does not look at them
    info.step_norm = StepNorm(d);
    info.penalty = mu_;
    if (StopsBeforeLineSearch(info)) {
      y_c_ = yq_c;
      y_x_ = yq_x;
      return done(false);
    }
    // mu above the elastic rows' multipliers makes the QP step a descent direction.
    for (int i : elastic_rows_) mu_ = std::max(mu_, o_.penalty_margin * std::abs(yq_c[i]));
    info.penalty = mu_;
    const LineSearchResult ls = LineSearch(d, *solver, info.elastic);
    if (!ls.accepted) {
      y_c_ = yq_c;
      y_x_ = yq_x;
      LineSearchFailed(info);
      return done(false);
    }
    info.alpha = ls.alpha;
    info.second_order_correction = ls.soc;
    if (!Accept(ls, yq_c, yq_x)) {
      Stop(Status::kEvaluationFailed, "the derivatives cannot be evaluated at an accepted iterate");
      return done(false);
    }
    if (o_.termination == SqpSolver::Termination::kStepOrMerit &&
        (ls.alpha * info.step_norm <= o_.step_tolerance ||
         std::abs(ls.merit0 - ls.merit) <=
             o_.merit_tolerance * std::max(1.0, std::abs(ls.merit0)))) {
      Stop(Status::kConverged, "the step or the merit change fell below its tolerance");
      return done(false);
    }
    return done(true);
  }

  void LineSearchFailed(const Iteration& info) {
    if (o_.termination == SqpSolver::Termination::kKkt &&
        info.max_violation <= o_.feasibility_tolerance &&
        info.stationarity <= o_.acceptable_tolerance * GradScale() &&
        info.complementarity <= o_.acceptable_tolerance * std::max(1.0, std::abs(ev_.f))) {
      Stop(Status::kConverged,
           "KKT conditions at the acceptable level (the line search stalled at round-off)");
    } else {
      Stop(Status::kLineSearchFailed, "no trial step decreased the merit function");
    }
  }

  // Moves to the accepted trial point. Its derivatives are evaluated here only when the BFGS
  // update needs them; otherwise the next iteration asks for them (none when the run stops).
  // False (and x unchanged) when the BFGS update's derivatives cannot be evaluated.
  bool Accept(const LineSearchResult& ls, const Eigen::VectorXd& yq_c,
              const Eigen::VectorXd& yq_x) {
    bool trial_has_derivatives = ls.with_derivatives;
    const bool bfgs = mode_ == SqpSolver::HessianMode::kBfgs;
    if (bfgs && !trial_has_derivatives) {
      if (!Evaluate(x_try_, true, &trial_)) return false;
      trial_has_derivatives = true;
    }
    y_c_ += ls.alpha * (yq_c - y_c_);
    y_x_ += ls.alpha * (yq_x - y_x_);
    if (bfgs) {
      // The bound rows are linear and drop out of the gradient difference.
      const Eigen::VectorXd yv = trial_.grad - ev_.grad + (trial_.jac - ev_.jac).transpose() * y_c_;
      DampedBfgsUpdate(x_try_ - x_, yv, &bfgs_scaled_, &w_.B);
    }
    std::swap(x_, x_try_);
    std::swap(ev_, trial_);
    ev_has_derivatives_ = trial_has_derivatives;
    RememberIfBest();
    return true;
  }

  // The returned point (the best one when asked), evaluated last, with its KKT residuals.
  void Finish() {
    if (o_.return_best_iterate && have_best_ && best_x_ != x_) {
      x_ = best_x_;
      y_c_ = best_y_c_;
      y_x_ = best_y_x_;
      ev_has_derivatives_ = false;
      last_evaluated_.resize(0);  // force the evaluation below
    }
    const bool want_kkt = o_.termination == SqpSolver::Termination::kKkt;
    if (last_evaluated_.size() != x_.size() || last_evaluated_ != x_ ||
        (want_kkt && !ev_has_derivatives_)) {
      const bool with = want_kkt || ev_has_derivatives_;
      if (Evaluate(x_, with, &ev_)) ev_has_derivatives_ = with;
    }
    s_.f = ev_.f;
    s_.max_violation = Violation(x_, ev_);
    s_.feasible = s_.max_violation <= o_.feasibility_tolerance;
    if (s_.status == Status::kConverged && !s_.feasible) {
      Stop(Status::kInfeasible,
           "converged to an iterate that violates the constraints (least violation)");
    }
    s_.y_constraints = y_c_;
    s_.y_bounds = y_x_;
    if (!ev_has_derivatives_ || !want_kkt) {
      s_.stationarity = s_.complementarity = std::numeric_limits<double>::quiet_NaN();
      return;
    }
    s_.stationarity = (ev_.grad + ev_.jac.transpose() * y_c_ + y_x_).lpNorm<Eigen::Infinity>();
    double wrong = 0;
    Complementarity(ev_.c, cl_, cu_, y_c_, &s_.complementarity, &wrong);
    Complementarity(x_, xl_, xu_, y_x_, &s_.complementarity, &wrong);
  }

  SqpSolver::Impl& w_;
  const Options& o_;
  NlpProblem& problem_;
  SqpSolver::Summary& s_;
  Clock::time_point t0_;
  double eval_ms_ = 0, qp_ms_ = 0;
  int n_ = 0, m_ = 0;
  SqpSolver::HessianMode mode_ = SqpSolver::HessianMode::kAuto;
  // References into SqpSolver::Impl::State (see there).
  Eigen::VectorXd &xl_, &xu_, &cl_, &cu_;
  std::vector<int>& elastic_rows_;
  Eigen::VectorXd &x_, &x_try_, &last_evaluated_;
  NlpEvaluation &ev_, &trial_, &trial_soc_;
  Eigen::VectorXd &y_c_, &y_x_;
  Eigen::VectorXd &best_x_, &best_y_c_, &best_y_x_;
  bool ev_has_derivatives_ = false;
  double mu_ = 0;
  bool bfgs_scaled_ = false;
  qp::Status last_qp_status_ = qp::Status::kNotRun;
  bool have_best_ = false, best_feasible_ = false;
  double best_f_ = 0, best_violation_ = 0;
};

}  // namespace

SqpSolver::SqpSolver() : SqpSolver(Options()) {}
SqpSolver::SqpSolver(const Options& options) : impl_(std::make_unique<Impl>()) {
  std::string error;
  if (!options.IsValid(&error)) throw Error(error);
  impl_->o = options;
}
SqpSolver::~SqpSolver() = default;
SqpSolver::SqpSolver(SqpSolver&&) noexcept = default;
SqpSolver& SqpSolver::operator=(SqpSolver&&) noexcept = default;

const SqpSolver::Options& SqpSolver::options() const { return impl_->o; }

void SqpSolver::Solve(NlpProblem* problem, Eigen::VectorXd* x, Summary* summary) {
  Summary local;
  Summary& s = summary ? *summary : local;
  // A fresh summary that keeps the capacity of its vectors (no allocation per call for a
  // caller that reuses its Summary).
  std::vector<Iteration> iterations = std::move(s.per_iteration);
  Eigen::VectorXd y_c = std::move(s.y_constraints), y_x = std::move(s.y_bounds);
  iterations.clear();
  s = Summary();
  s.per_iteration = std::move(iterations);
  s.y_constraints = std::move(y_c);
  s.y_bounds = std::move(y_x);
  SqpRun run(impl_.get(), problem, &s);
  run.Solve(x);
}

bool ComputeKktResiduals(NlpProblem* problem, const Eigen::VectorXd& x, const Eigen::VectorXd& y_c,
                         const Eigen::VectorXd& y_x, KktResiduals* out) {
  const int n = problem->num_variables(), m = problem->num_constraints();
  if (x.size() != n || y_c.size() != m || y_x.size() != n) return false;
  Eigen::VectorXd xl, xu, cl, cu;
  problem->GetBounds(&xl, &xu, &cl, &cu);
  NlpEvaluation e;
  if (!problem->Evaluate(x, true, &e) || !EvaluationIsSane(e, n, m, true)) return false;
  *out = KktResiduals();
  out->stationarity = (e.grad + e.jac.transpose() * y_c + y_x).lpNorm<Eigen::Infinity>();
  out->max_violation = std::max(MaxViolation(e.c, cl, cu), MaxViolation(x, xl, xu));
  Complementarity(e.c, cl, cu, y_c, &out->complementarity, &out->wrong_sign);
  Complementarity(x, xl, xu, y_x, &out->complementarity, &out->wrong_sign);
  return true;
}

}  // namespace srmpc::nlp
