#include "srmpc/rnmpc/sqp_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "srmpc/common/error.h"
#include "util.h"
#include "srmpc/qp/solver.h"

namespace srmpc::rnmpc {
namespace {

using internal::Clock;
using internal::Fail;
using internal::MsSince;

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

double SumViolation(const Eigen::VectorXd& a, const Eigen::VectorXd& l, const Eigen::VectorXd& u) {
  double v = 0;
  for (Eigen::Index i = 0; i < a.size(); ++i) v += RowViolation(a[i], l[i], u[i]);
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

}  // namespace

const char* ToString(SqpSolver::Status status) {
  using S = SqpSolver::Status;
  switch (status) {
    case S::kNotRun: return "not_run";
    case S::kConverged: return "converged";
    case S::kIterationLimit: return "iteration_limit";
    case S::kTimeLimit: return "time_limit";
    case S::kInfeasible: return "infeasible";
    case S::kLineSearchFailed: return "line_search_failed";
    case S::kQpFailed: return "qp_failed";
    case S::kEvaluationFailed: return "evaluation_failed";
    case S::kInvalidProblem: return "invalid_problem";
  }
  return "unknown";
}

const char* ToString(SqpSolver::HessianMode mode) {
  using H = SqpSolver::HessianMode;
  switch (mode) {
    case H::kAuto: return "auto";
    case H::kExact: return "exact";
    case H::kGaussNewton: return "gauss_newton";
    case H::kBfgs: return "bfgs";
  }
  return "unknown";
}

bool SqpSolver::Options::IsValid(std::string* error) const {
  if (max_iterations < 1) return Fail(error, "sqp_solver.max_iterations must be >= 1");
  const auto in01 = [](double v) { return v > 0 && v < 1; };
  if (!in01(stationarity_tolerance)) return Fail(error, "sqp_solver.stationarity_tolerance must be in (0, 1)");
  if (!in01(feasibility_tolerance)) return Fail(error, "sqp_solver.feasibility_tolerance must be in (0, 1)");
  if (!in01(complementarity_tolerance)) return Fail(error, "sqp_solver.complementarity_tolerance must be in (0, 1)");
  if (!in01(acceptable_tolerance)) return Fail(error, "sqp_solver.acceptable_tolerance must be in (0, 1)");
  if (!(step_tolerance >= 0 && step_tolerance < 1)) return Fail(error, "sqp_solver.step_tolerance must be in [0, 1)");
  if (!in01(hessian_regularization)) return Fail(error, "sqp_solver.hessian_regularization must be in (0, 1)");
  if (!(armijo > 0 && armijo < 0.5)) return Fail(error, "sqp_solver.armijo must be in (0, 0.5)");
  if (!in01(backtrack)) return Fail(error, "sqp_solver.backtrack must be in (0, 1)");
  if (max_line_search < 1) return Fail(error, "sqp_solver.max_line_search must be >= 1");
  if (!(penalty_initial > 0)) return Fail(error, "sqp_solver.penalty_initial must be > 0");
  if (!(penalty_margin > 1)) return Fail(error, "sqp_solver.penalty_margin must be > 1");
  if (!(elastic_weight > 0)) return Fail(error, "sqp_solver.elastic_weight must be > 0");
  if (!(time_limit_s >= 0)) return Fail(error, "sqp_solver.time_limit_s must be >= 0");
  return qp.IsValid(error);
}

struct SqpSolver::Impl {
  Options o;
  qp::Solver hard, elastic;
  int hard_n = -1, hard_m = -1, elastic_n = -1, elastic_m = -1;
  Eigen::MatrixXd B, H, A;
  Eigen::VectorXd q, l, u;
};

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

void SqpSolver::Solve(NlpProblem* problem, Eigen::VectorXd* x_io, Summary* summary) {
  const auto t0 = Clock::now();
  Impl& w = *impl_;
  const Options& o = w.o;
  Summary local;
  Summary& s = summary ? *summary : local;
  s = Summary();
  const auto stop = [&](Status status, std::string message) {
    s.status = status;
    s.message = std::move(message);
  };

  const int n = problem->num_variables(), m = problem->num_constraints();
  if (n < 1 || m < 0 || x_io->size() != n || !x_io->allFinite()) {
    stop(Status::kInvalidProblem, "the start point does not match the problem's n or is not finite");
    s.time_ms = MsSince(t0);
    return;
  }
  Eigen::VectorXd xl, xu, cl, cu;
  problem->GetBounds(&xl, &xu, &cl, &cu);
  if (xl.size() != n || xu.size() != n || cl.size() != m || cu.size() != m || xl.hasNaN() ||
      xu.hasNaN() || cl.hasNaN() || cu.hasNaN() || (xl.array() > xu.array()).any() ||
      (cl.array() > cu.array()).any()) {
    stop(Status::kInvalidProblem, "bounds of the wrong size, NaN or with lower > upper");
    s.time_ms = MsSince(t0);
    return;
  }
  const NlpHessian kind = problem->hessian_kind();
  HessianMode mode = o.hessian;
  if (mode == HessianMode::kAuto) {
    mode = kind == NlpHessian::kExact         ? HessianMode::kExact
           : kind == NlpHessian::kGaussNewton ? HessianMode::kGaussNewton
                                              : HessianMode::kBfgs;
  }
  if ((mode == HessianMode::kExact && kind != NlpHessian::kExact) ||
      (mode == HessianMode::kGaussNewton && kind != NlpHessian::kGaussNewton)) {
    stop(Status::kInvalidProblem, std::string("the problem offers no ") + ToString(mode) + " Hessian");
    s.time_ms = MsSince(t0);
    return;
  }
  s.hessian_used = mode;

  double eval_ms = 0, qp_ms = 0;
  const auto evaluate = [&](const Eigen::VectorXd& x, bool with_derivatives, NlpEvaluation* e) {
    const auto te = Clock::now();
    ++s.evaluations;
    const bool ok = problem->Evaluate(x, with_derivatives, e) &&
                    EvaluationIsSane(*e, n, m, with_derivatives);
    eval_ms += MsSince(te);
    return ok;
  };
  const auto clamp = [&](const Eigen::VectorXd& x) -> Eigen::VectorXd {
    return x.cwiseMax(xl).cwiseMin(xu);
  };
  const auto violation = [&](const Eigen::VectorXd& x, const NlpEvaluation& e) {
    return std::max(MaxViolation(e.c, cl, cu), MaxViolation(x, xl, xu));
  };

  Eigen::VectorXd x = clamp(*x_io);
  NlpEvaluation ev, trial, trial_soc;
  if (!evaluate(x, true, &ev)) {
    stop(Status::kEvaluationFailed, "the problem cannot be evaluated at the start point");
    s.time_ms = MsSince(t0);
    s.evaluation_time_ms = eval_ms;
    return;
  }
  Eigen::VectorXd y_c = Eigen::VectorXd::Zero(m), y_x = Eigen::VectorXd::Zero(n);
  if (mode == HessianMode::kExact && m > 0) y_c = InitialMultipliers(ev, cl, cu);
  w.B.setIdentity(n, n);
  bool bfgs_scaled = false;
  double mu = o.penalty_initial;
  const int rows = m + n;
  w.A.setZero(rows, n);
  w.A.bottomRows(n).setIdentity();
  w.l.resize(rows);
  w.u.resize(rows);
  qp::Settings hard_settings = o.qp;
  hard_settings.warm_start = o.warm_start;
  qp::Settings elastic_settings = hard_settings;
  elastic_settings.elastic_weight = o.elastic_weight;
  std::vector<int> soft(m);
  for (int i = 0; i < m; ++i) soft[i] = i;

  const auto solve_qp = [&](qp::Solver* solver) {
    const auto tq = Clock::now();
    const qp::Status st = solver->Solve();
    qp_ms += MsSince(tq);
    return st;
  };

  stop(Status::kIterationLimit, "iteration limit reached");
  for (int it = 0; it < o.max_iterations; ++it) {
    if (o.time_limit_s > 0 && MsSince(t0) > 1000.0 * o.time_limit_s) {
      stop(Status::kTimeLimit, "time limit reached");
      break;
    }
    Iteration info;
    info.f = ev.f;
    info.max_violation = violation(x, ev);
    // 1. The QP Hessian.
    if (mode == HessianMode::kBfgs) {
      w.H = w.B;
    } else {
      const auto th = Clock::now();
      ++s.hessian_evaluations;
      const bool ok = problem->Hessian(x, 1.0, y_c, &w.H);
      eval_ms += MsSince(th);
      if (!ok || w.H.rows() != n || w.H.cols() != n || !w.H.allFinite()) {
        stop(Status::kEvaluationFailed, "the Hessian cannot be evaluated at an iterate");
        break;
      }
      // Convexify: the QP solver needs a positive definite matrix, and a shift along the
      // identity keeps the step a descent direction of the merit function.
      w.H = 0.5 * (w.H + w.H.transpose()).eval();
      const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(w.H, Eigen::EigenvaluesOnly);
      const double lmin = es.eigenvalues().minCoeff(), lmax = es.eigenvalues().maxCoeff();
      const double floor = o.hessian_regularization * std::max(1.0, std::abs(lmax));
      if (lmin < floor) w.H.diagonal().array() += floor - lmin;
    }
    // 2. The QP subproblem, hot-started from the last working set.
    w.q = ev.grad;
    w.A.topRows(m) = ev.jac;
    w.l.head(m) = cl - ev.c;
    w.u.head(m) = cu - ev.c;
    w.l.tail(n) = xl - x;
    w.u.tail(n) = xu - x;
    if (w.hard_n != n || w.hard_m != m) {
      w.hard.Setup(w.H, w.q, w.A, w.l, w.u, hard_settings);
      w.hard_n = n;
      w.hard_m = m;
    } else {
      w.hard.Update(w.H, w.A);
      w.hard.Update(w.q, w.l, w.u);
      if (!o.warm_start) w.hard.ColdStart();
    }
    qp::Solver* solver = &w.hard;
    qp::Status st = solve_qp(solver);
    info.qp_iterations = w.hard.info().iterations;
    if (st == qp::Status::kPrimalInfeasible && m > 0) {
      if (w.elastic_n != n || w.elastic_m != m) {
        w.elastic.Setup(w.H, w.q, w.A, w.l, w.u, elastic_settings, soft);
        w.elastic_n = n;
        w.elastic_m = m;
      } else {
        w.elastic.Update(w.H, w.A);
        w.elastic.Update(w.q, w.l, w.u);
      }
      solver = &w.elastic;
      st = solve_qp(solver);
      info.qp_iterations += w.elastic.info().iterations;
      info.elastic = true;
    }
    s.qp_iterations += info.qp_iterations;
    if (!qp::IsSolutionUsable(st)) {
      stop(Status::kQpFailed, std::string("QP subproblem failed at iteration ") +
                                  std::to_string(it + 1) + ": " + qp::StatusName(st));
      ++s.iterations;
      s.per_iteration.push_back(info);
      break;
    }
    const Eigen::VectorXd d = solver->solution().x;
    const Eigen::VectorXd yq_c = solver->solution().y.head(m);
    const Eigen::VectorXd yq_x = solver->solution().y.tail(n);
    // 3. KKT conditions at x with the QP's multipliers (for d -> 0 they are the NLP's).
    info.stationarity = (ev.grad + ev.jac.transpose() * yq_c + yq_x).lpNorm<Eigen::Infinity>();
    double wrong = 0;
    Complementarity(ev.c, cl, cu, yq_c, &info.complementarity, &wrong);
    Complementarity(x, xl, xu, yq_x, &info.complementarity, &wrong);
    info.step_norm = d.lpNorm<Eigen::Infinity>();
    info.penalty = mu;
    ++s.iterations;
    const double grad_scale = std::max(1.0, ev.grad.lpNorm<Eigen::Infinity>());
    if (!info.elastic && info.stationarity <= o.stationarity_tolerance * grad_scale &&
        info.max_violation <= o.feasibility_tolerance &&
        info.complementarity <= o.complementarity_tolerance) {
      y_c = yq_c;
      y_x = yq_x;
      s.per_iteration.push_back(info);
      stop(Status::kConverged, "KKT conditions satisfied");
      break;
    }
    if (info.step_norm <= o.step_tolerance * std::max(1.0, x.lpNorm<Eigen::Infinity>())) {
      y_c = yq_c;
      y_x = yq_x;
      s.per_iteration.push_back(info);
      if (info.max_violation <= o.feasibility_tolerance) {
        stop(Status::kConverged, "the step vanished at a feasible point");
      } else {
        stop(Status::kInfeasible, "the step vanished at an infeasible point (least violation)");
      }
      break;
    }
    // 4. l1 merit line search. mu above the multipliers makes the QP step a descent direction.
    if (m > 0) mu = std::max(mu, o.penalty_margin * yq_c.lpNorm<Eigen::Infinity>());
    info.penalty = mu;
    const double sum0 = SumViolation(ev.c, cl, cu);
    const double merit0 = ev.f + mu * sum0;
    const double lin_sum = info.elastic ? solver->solution().elastic_slack.head(m).sum() : 0.0;
    double D = ev.grad.dot(d) + mu * (lin_sum - sum0);
    if (!(D < 0)) D = -std::abs(d.dot(w.H * d));
    double alpha = 1.0;
    bool accepted = false, trial_has_derivatives = false, soc = false;
    Eigen::VectorXd x_try;
    for (int ls = 0; ls < o.max_line_search; ++ls, alpha *= o.backtrack) {
      x_try = clamp(x + alpha * d);
      const bool want = ls == 0 && o.derivatives_at_full_step;
      const bool ok = evaluate(x_try, want, &trial);
      if (ok && trial.f + mu * SumViolation(trial.c, cl, cu) <= merit0 + o.armijo * alpha * D) {
        accepted = true;
        trial_has_derivatives = want;
        break;
      }
      if (ls == 0 && ok && o.second_order_correction && m > 0 && !info.elastic) {
        // Second-order correction: shift the linearised constraints by the curvature the full
        // step met, c(x + d) - c(x) - J d, and re-solve (same matrices: a hot start).
        const Eigen::VectorXd curvature = trial.c - ev.c - ev.jac * d;
        w.l.head(m) = cl - ev.c - curvature;
        w.u.head(m) = cu - ev.c - curvature;
        w.hard.Update(w.q, w.l, w.u);
        const qp::Status st2 = solve_qp(&w.hard);
        s.qp_iterations += w.hard.info().iterations;
        if (qp::IsSolutionUsable(st2)) {
          const Eigen::VectorXd x_soc = clamp(x + w.hard.solution().x);
          if (evaluate(x_soc, want, &trial_soc) &&
              trial_soc.f + mu * SumViolation(trial_soc.c, cl, cu) <= merit0 + o.armijo * D) {
            x_try = x_soc;
            std::swap(trial, trial_soc);
            accepted = soc = true;
            trial_has_derivatives = want;
            break;
          }
        }
      }
    }
    if (!accepted) {
      y_c = yq_c;
      y_x = yq_x;
      s.per_iteration.push_back(info);
      if (info.max_violation <= o.feasibility_tolerance &&
          info.stationarity <= o.acceptable_tolerance * grad_scale &&
          info.complementarity <= o.acceptable_tolerance * std::max(1.0, std::abs(ev.f))) {
        stop(Status::kConverged,
             "KKT conditions at the acceptable level (the line search stalled at round-off)");
      } else {
        stop(Status::kLineSearchFailed, "no trial step decreased the merit function");
      }
      break;
    }
    info.alpha = alpha;
    info.second_order_correction = soc;
    s.per_iteration.push_back(info);
    const Eigen::VectorXd y_c_new = y_c + alpha * (yq_c - y_c);
    const Eigen::VectorXd y_x_new = y_x + alpha * (yq_x - y_x);
    if (!trial_has_derivatives && !evaluate(x_try, true, &trial)) {
      stop(Status::kEvaluationFailed, "the derivatives cannot be evaluated at an accepted iterate");
      break;
    }
    // 5. Damped BFGS (Powell) on the gradient of the Lagrangian; the bound rows are linear and
    // drop out of the difference.
    if (mode == HessianMode::kBfgs) {
      const Eigen::VectorXd step = x_try - x;
      const Eigen::VectorXd yv =
          trial.grad - ev.grad + (trial.jac - ev.jac).transpose() * y_c_new;
      if (!bfgs_scaled) {
        // Shanno-Phua scaling of the initial identity before the first update.
        const double sy = step.dot(yv), yy = yv.squaredNorm();
        if (sy > 0 && yy > 0) {
          w.B *= yy / sy;
          bfgs_scaled = true;
        }
      }
      const Eigen::VectorXd Bs = w.B * step;
      const double sBs = step.dot(Bs), sy = step.dot(yv);
      Eigen::VectorXd r = yv;
      if (sy < 0.2 * sBs) {
        const double theta = 0.8 * sBs / (sBs - sy);
        r = theta * yv + (1 - theta) * Bs;
      }
      const double sr = step.dot(r);
      if (sBs > 1e-300 && sr > 1e-300) {
        w.B.noalias() += r * r.transpose() / sr;
        w.B.noalias() -= Bs * Bs.transpose() / sBs;
      }
    }
    x = x_try;
    std::swap(ev, trial);
    y_c = y_c_new;
    y_x = y_x_new;
  }

  // The returned point and its KKT residuals with the reported multipliers.
  s.f = ev.f;
  s.max_violation = violation(x, ev);
  s.feasible = s.max_violation <= o.feasibility_tolerance;
  s.y_constraints = y_c;
  s.y_bounds = y_x;
  s.stationarity = (ev.grad + ev.jac.transpose() * y_c + y_x).lpNorm<Eigen::Infinity>();
  double wrong = 0;
  Complementarity(ev.c, cl, cu, y_c, &s.complementarity, &wrong);
  Complementarity(x, xl, xu, y_x, &s.complementarity, &wrong);
  *x_io = x;
  s.time_ms = MsSince(t0);
  s.qp_time_ms = qp_ms;
  s.evaluation_time_ms = eval_ms;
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

}  // namespace srmpc::rnmpc
