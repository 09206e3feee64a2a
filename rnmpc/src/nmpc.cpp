#include "srmpc/rnmpc/nmpc.h"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <limits>

#include "srmpc/common/error.h"
#include "util.h"
#include "srmpc/qp/solver.h"
#include "srmpc/rnmpc/ipopt_backend.h"
#include "srmpc/rnmpc/nmpc_problem.h"

namespace srmpc::rnmpc {
namespace {

using internal::Clock;
using internal::Fail;
using internal::MsSince;


// Every command leaves the controller inside the input box (docs/reliability.md). The solver's
// bounds keep a solved move inside it, but the safe fallback holds the last command, which after
// Reset is the plant's start and may lie outside; and a NaN move would pass min/max unchanged.
// A non-finite component holds `keep` (the last command), or the box centre if that is not
// finite either.
esp::Inputs IntoBox(esp::Inputs u, const ControllerTuning& t, const esp::Inputs& keep) {
  const auto clamp = [](double v, double lo, double hi, double held) {
    if (!std::isfinite(v)) v = std::isfinite(held) ? held : 0.5 * (lo + hi);
    return std::min(std::max(v, lo), hi);
  };
  u.f_Hz = clamp(u.f_Hz, t.u_min[0], t.u_max[0], keep.f_Hz);
  u.zc = clamp(u.zc, t.u_min[1], t.u_max[1], keep.zc);
  assert(u.f_Hz >= t.u_min[0] && u.f_Hz <= t.u_max[0] && u.zc >= t.u_min[1] &&
         u.zc <= t.u_max[1]);
  return u;
}
}  // namespace

const char* ToString(NlpSolver solver) {
  switch (solver) {
    case NlpSolver::kSqp: return "sqp";
    case NlpSolver::kIpopt: return "ipopt";
  }
  return "unknown";
}

bool Parse(const std::string& text, NlpSolver* out) {
  if (text == "sqp") {
    *out = NlpSolver::kSqp;
  } else if (text == "ipopt") {
    *out = NlpSolver::kIpopt;
  } else {
    return false;
  }
  return true;
}

const char* ToString(SqpStatus status) {
  switch (status) {
    case SqpStatus::kNotRun: return "not_run";
    case SqpStatus::kConverged: return "converged";
    case SqpStatus::kIterationLimit: return "iteration_limit";
    case SqpStatus::kTimeLimit: return "time_limit";
    case SqpStatus::kInfeasible: return "infeasible";
    case SqpStatus::kLineSearchFailed: return "line_search_failed";
    case SqpStatus::kQpFailed: return "qp_failed";
    case SqpStatus::kPredictionFailed: return "prediction_failed";
  }
  return "unknown";
}

bool SqpOptions::IsValid(std::string* error) const {
  if (max_iterations < 1) return Fail(error, "sqp.max_iterations must be >= 1");
  if (!(step_tolerance > 0 && step_tolerance < 1)) return Fail(error, "sqp.step_tolerance must be in (0, 1)");
  if (!(merit_tolerance > 0 && merit_tolerance < 1)) return Fail(error, "sqp.merit_tolerance must be in (0, 1)");
  if (!(armijo > 0 && armijo < 0.5)) return Fail(error, "sqp.armijo must be in (0, 0.5)");
  if (!(backtrack > 0 && backtrack < 1)) return Fail(error, "sqp.backtrack must be in (0, 1)");
  if (max_line_search < 1) return Fail(error, "sqp.max_line_search must be >= 1");
  if (!(penalty_initial > 0)) return Fail(error, "sqp.penalty_initial must be > 0");
  if (!(elastic_weight > 0)) return Fail(error, "sqp.elastic_weight must be > 0");
  if (!(feasibility_tolerance > 0)) return Fail(error, "sqp.feasibility_tolerance must be > 0");
  return qp.IsValid(error);
}

bool NmpcOptions::IsValid(std::string* error) const {
  if (!(envelope_backoff_m >= 0 && std::isfinite(envelope_backoff_m))) {
    return Fail(error, "nmpc: envelope_backoff_m must be finite and >= 0");
  }
  if (!(y_scale.minCoeff() > 0 && u_scale.minCoeff() > 0 && y_scale.allFinite() &&
        u_scale.allFinite())) {
    return Fail(error, "nmpc: y_scale and u_scale must be finite and > 0");
  }
  if (!(ipopt_tolerance > 0 && ipopt_tolerance < 1)) {
    return Fail(error, "nmpc: ipopt_tolerance must be in (0, 1)");
  }
  return tuning.IsValid(error) && envelope.IsValid(error) && sqp.IsValid(error);
}

// Everything sized by the horizons lives here, allocated once in the constructor. The problem
// (values, derivatives, layout) is NmpcProblem's; this file holds only the solvers.
struct MultiModelNmpc::Impl {
  NmpcOptions o;
  NmpcProblem problem;
  int n, m_env, m;     // n = 2 Nc moves; envelope rows; QP rows = rate limits + NLP rows
  std::vector<OffsetFreeFilter> filters;
  std::vector<Eigen::Vector2d> corrections;
  esp::Inputs u_prev;      // last commanded input
  Eigen::VectorXd z_prev;  // last solution (shifted for the warm start)
  Eigen::VectorXd z0;      // start point of the last Step
  qp::Solver hard, elastic;
  bool hard_ready = false, elastic_ready = false;
  bool last_fallback = true;       // the last Step held the input (no predictions to show)
  Eigen::MatrixXd P, A;
  Eigen::VectorXd q, l, u;
  Eigen::VectorXd xl, xu, cl, cu;  // the NLP's bounds at the current sample
  NlpEvaluation ev;                // the NLP at the last evaluated moves
  IpoptBackend ipopt;
  Eigen::Vector2d one_step = Eigen::Vector2d::Zero(), next = Eigen::Vector2d::Zero();

  static IpoptBackend::Options IpoptOptions(const NmpcOptions& o) {
    IpoptBackend::Options io;
    io.tolerance = o.ipopt_tolerance;
    io.constraint_tolerance = o.sqp.feasibility_tolerance;
    io.time_limit_s = o.tuning.time_limit_s;
    // The problem's Gauss-Newton Hessian (the one our SQP uses): with IPOPT's limited-memory
    // approximation instead, a mechanistic NMPC_MM solve took tens of seconds (badly scaled
    // moves: Hz against a fraction).
    io.use_problem_hessian = true;
    return io;
  }

  Impl(const esp::Model& model, const NmpcOptions& options, std::vector<Predictor*> models)
      : o(options), problem(model, options, models), ipopt(IpoptOptions(options)) {
    const int num_models = static_cast<int>(models.size());
    n = problem.num_moves();
    m_env = problem.num_envelope_rows();
    m = n + problem.num_constraints();
    for (int p = 0; p < num_models; ++p) filters.emplace_back(kNumOutputs, o.tuning.filter);
    corrections.assign(num_models, Eigen::Vector2d::Zero());
    z_prev.setZero(n);
    z0.setZero(n);
    P.setZero(n, n);
    A.setZero(m, n);
    A.topRows(n).setIdentity();  // the rate limits on the step
    q.setZero(n);
    l.setZero(m);
    u.setZero(m);
  }
};

MultiModelNmpc::MultiModelNmpc(const esp::Model& plant_model, const NmpcOptions& options,
                               std::vector<std::unique_ptr<Predictor>> models, int nominal)
    : models_(std::move(models)), nominal_(nominal) {
  std::string error;
  if (!options.IsValid(&error)) throw Error(error);
  if (models_.empty()) throw Error("nmpc: the ensemble has no model");
  if (nominal < 0 || nominal >= static_cast<int>(models_.size())) {
    throw Error("nmpc: nominal model index out of range");
  }
  std::vector<Predictor*> raw;
  for (auto& m : models_) raw.push_back(m.get());
  impl_ = std::make_unique<Impl>(plant_model, options, std::move(raw));
}

MultiModelNmpc::~MultiModelNmpc() = default;

void MultiModelNmpc::Reset(const esp::Inputs& u0, const Eigen::Vector2d& y0) {
  for (auto& m : models_) m->Reset(u0, y0);
  for (auto& f : impl_->filters) f.Reset();
  impl_->u_prev = u0;
  impl_->z_prev.setZero();
  impl_->one_step = impl_->next = y0;
}

void MultiModelNmpc::SetNominal(int index) {
  if (index < 0 || index >= num_models()) throw Error("nmpc: nominal model index out of range");
  nominal_ = index;
}

const Eigen::Vector2d& MultiModelNmpc::nominal_one_step() const { return impl_->one_step; }
const Eigen::Vector2d& MultiModelNmpc::nominal_next() const { return impl_->next; }
NmpcProblem& MultiModelNmpc::problem() { return impl_->problem; }

const NmpcOptions& MultiModelNmpc::options() const { return impl_->o; }

bool MultiModelNmpc::constrained(int p) const { return impl_->problem.constrained(p); }

Eigen::Vector2d MultiModelNmpc::constraint_next(int p) const {
  const Impl& w = *impl_;
  if (w.last_fallback || (!w.problem.constrained(p) && p != nominal_) ||
      w.problem.prediction(p).Y.rows() == 0) {
    return Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  }
  return w.problem.prediction(p).Y.row(0).transpose() + w.problem.constraint_offset(p);
}

void MultiModelNmpc::SetConstrained(const std::vector<bool>& constrained) {
  impl_->problem.SetConstrained(constrained);
}
const Eigen::VectorXd& MultiModelNmpc::initial_guess() const { return impl_->z0; }

double MultiModelNmpc::StageCost(const Eigen::Vector2d& y, const Eigen::Vector2d& r,
                                 const esp::Inputs& du) const {
  const auto& o = impl_->o;
  double c = 0;
  for (int i = 0; i < 2; ++i) {
    const double e = (y[i] - r[i]) / o.y_scale[i];
    c += o.tuning.Q[i] * e * e;
  }
  const double d[2] = {du.f_Hz / o.u_scale[0], du.zc / o.u_scale[1]};
  return c + o.tuning.R[0] * d[0] * d[0] + o.tuning.R[1] * d[1] * d[1];
}

esp::Inputs MultiModelNmpc::Step(const esp::Inputs& applied, const Eigen::Vector2d& y,
                                 const Eigen::Vector2d& r, SqpSummary* summary) {
  const auto t0 = Clock::now();
  Impl& w = *impl_;
  const NmpcOptions& o = w.o;
  SqpSummary local;
  SqpSummary& s = summary ? *summary : local;
  s = SqpSummary();
  const int num_models = this->num_models();
  NmpcProblem& problem = w.problem;

  // 1. Models and their offset-free corrections see the new measurement.
  for (int p = 0; p < num_models; ++p) {
    const Eigen::Vector2d y_model = models_[p]->Advance(applied, y);
    if (p == nominal_) w.one_step = y_model;
    w.filters[p].Update(y, y_model);
    w.corrections[p] = w.filters[p].correction();
  }
  // The implementation error (applied - commanded) is measured; future inputs carry it too.
  const Eigen::Vector2d bias(applied.f_Hz - w.u_prev.f_Hz, applied.zc - w.u_prev.zc);
  const Eigen::Vector2d u_base(w.u_prev.f_Hz, w.u_prev.zc);
  const Eigen::Vector2d u_min(o.tuning.u_min[0], o.tuning.u_min[1]);
  const Eigen::Vector2d u_max(o.tuning.u_max[0], o.tuning.u_max[1]);
  problem.SetSample(u_base, bias, r, nominal_, w.corrections);
  problem.GetBounds(&w.xl, &w.xu, &w.cl, &w.cu);

  const auto fallback = [&](SqpStatus status, const std::string& why) {
    s.status = status;
    s.message = why + "; holding the last input (safe fallback)";
    s.fallback = true;
    s.time_ms = MsSince(t0);
    w.z_prev.setZero();
    w.last_fallback = true;
    w.u_prev = IntoBox(w.u_prev, o.tuning, w.u_prev);
    return w.u_prev;
  };
  // Evaluates every model at moves z (into w.ev and the problem's predictions).
  const auto evaluate = [&](const Eigen::VectorXd& z, double* cost, double* violation,
                            double* violation_sum, bool with_derivatives) {
    if (!problem.Evaluate(z, with_derivatives, &w.ev)) return false;
    *cost = w.ev.f;
    *violation = problem.max_violation();
    *violation_sum = problem.violation_sum();
    return true;
  };
  const auto finish = [&](const Eigen::VectorXd& z_out, double cost, double viol) {
    s.cost = cost;
    s.max_violation = viol;
    w.z_prev = z_out;
    w.last_fallback = false;
    const Eigen::Vector2d u_next = (u_base + z_out.head<2>()).cwiseMax(u_min).cwiseMin(u_max);
    w.next = problem.prediction(nominal_).Y.row(0).transpose() + problem.cost_offset();
    w.u_prev = IntoBox({u_next[0], u_next[1]}, o.tuning, w.u_prev);
    s.time_ms = MsSince(t0);
    return w.u_prev;
  };

  // 2. Initial guess: the last solution shifted by one sample, projected onto the move limits.
  Eigen::VectorXd z = problem.ShiftedGuess(w.z_prev);
  double cost = 0, viol = 0, viol_sum = 0;
  if (!evaluate(z, &cost, &viol, &viol_sum, true)) {
    z.setZero();
    if (!evaluate(z, &cost, &viol, &viol_sum, true)) {
      w.z0 = z;
      return fallback(SqpStatus::kPredictionFailed, "a model could not be evaluated");
    }
  }
  w.z0 = z;

  if (o.solver == NlpSolver::kIpopt) {
    // The peer backend on the identical NLP, from the same start point.
    IpoptBackend::Summary is;
    w.ipopt.Solve(&problem, &z, &is);
    s.iterations = is.iterations;
    if (is.status == IpoptBackend::Status::kUnavailable || is.status == IpoptBackend::Status::kFailed ||
        is.status == IpoptBackend::Status::kNotRun) {
      return fallback(SqpStatus::kQpFailed, "IPOPT failed: " + is.message);
    }
    if (!evaluate(z, &cost, &viol, &viol_sum, false)) {
      return fallback(SqpStatus::kPredictionFailed, "a model could not be evaluated at IPOPT's point");
    }
    const bool feasible = viol <= o.sqp.feasibility_tolerance;
    switch (is.status) {
      case IpoptBackend::Status::kSolved:
      case IpoptBackend::Status::kAcceptable:
        s.status = feasible ? SqpStatus::kConverged : SqpStatus::kInfeasible;
        break;
      case IpoptBackend::Status::kIterationLimit: s.status = SqpStatus::kIterationLimit; break;
      case IpoptBackend::Status::kTimeLimit: s.status = SqpStatus::kTimeLimit; break;
      default: s.status = SqpStatus::kInfeasible; break;
    }
    s.message = is.message;
    return finish(z, cost, viol);
  }

  double mu = o.sqp.penalty_initial;
  Eigen::VectorXd z_best = z;
  double best_cost = cost, best_viol = viol;
  const auto better = [&](double c, double v) {
    const bool feas = v <= o.sqp.feasibility_tolerance;
    const bool best_feas = best_viol <= o.sqp.feasibility_tolerance;
    if (feas != best_feas) return feas;
    return feas ? c < best_cost : v < best_viol;
  };
  s.status = SqpStatus::kIterationLimit;
  s.message = "iteration limit";
  const double time_limit_ms = 1000.0 * o.tuning.time_limit_s;

  for (int it = 0; it < o.sqp.max_iterations; ++it) {
    const auto ti = Clock::now();
    if (MsSince(t0) > time_limit_ms) {
      s.status = SqpStatus::kTimeLimit;
      s.message = "time limit";
      break;
    }
    // 3. Gauss-Newton QP in the step d. The QP is half the cost's quadratic model:
    // P = G'Wy G + Wu, q = grad / 2; rows: the rate limits on z + d, then the NLP's rows
    // (input bounds, the envelope band of every model at every step) linearised at z.
    problem.Hessian(z, 0.5, Eigen::VectorXd(), &w.P);
    w.q = 0.5 * w.ev.grad;
    w.A.bottomRows(w.m - w.n) = w.ev.jac;
    w.l.head(w.n) = w.xl - z;
    w.u.head(w.n) = w.xu - z;
    w.l.tail(w.m - w.n) = w.cl - w.ev.c;
    w.u.tail(w.m - w.n) = w.cu - w.ev.c;
    SqpIteration info;
    qp::Solver* solver = &w.hard;
    if (!w.hard_ready) {
      w.hard.Setup(w.P, w.q, w.A, w.l, w.u, o.sqp.qp);
      w.hard_ready = true;
    } else {
      w.hard.Update(w.P, w.A);
      w.hard.Update(w.q, w.l, w.u);
    }
    qp::Status st = w.hard.Solve();
    info.qp_iterations = w.hard.info().iterations;
    if (st == qp::Status::kPrimalInfeasible) {
      // Elastic mode: the envelope rows become soft with an exact L1 price.
      if (!w.elastic_ready) {
        std::vector<int> soft(w.m_env);
        for (int i = 0; i < w.m_env; ++i) soft[i] = w.m - w.m_env + i;
        qp::Settings es = o.sqp.qp;
        es.elastic_weight = o.sqp.elastic_weight;
        w.elastic.Setup(w.P, w.q, w.A, w.l, w.u, es, soft);
        w.elastic_ready = true;
      } else {
        w.elastic.Update(w.P, w.A);
        w.elastic.Update(w.q, w.l, w.u);
      }
      solver = &w.elastic;
      st = w.elastic.Solve();
      info.qp_iterations += w.elastic.info().iterations;
      info.elastic = true;
    }
    s.qp_iterations += info.qp_iterations;
    if (!qp::IsSolutionUsable(st)) {
      if (it == 0) {
        return fallback(SqpStatus::kQpFailed,
                        std::string("QP subproblem failed: ") + qp::StatusName(st));
      }
      s.status = SqpStatus::kQpFailed;
      s.message = std::string("QP subproblem failed at iteration ") + std::to_string(it + 1) +
                  ": " + qp::StatusName(st) + "; best iterate kept";
      break;
    }
    const Eigen::VectorXd d = solver->solution().x;
    const Eigen::VectorXd& lambda = solver->solution().y;
    info.step_norm = (d.array() / o.u_scale.replicate(w.n / 2, 1).array()).abs().maxCoeff();
    if (info.step_norm <= o.sqp.step_tolerance) {
      // Already at a stationary point of the model: no need to evaluate a trial.
      info.cost = cost;
      info.max_violation = viol;
      info.time_ms = MsSince(ti);
      s.per_iteration.push_back(info);
      ++s.iterations;
      s.status = viol <= o.sqp.feasibility_tolerance ? SqpStatus::kConverged : SqpStatus::kInfeasible;
      s.message = "converged";
      break;
    }

    // 4. l1 merit line search. The QP is half the cost's quadratic model, so its multipliers
    // are half the cost's: the penalty must exceed twice them.
    if (w.m_env > 0) {
      mu = std::max(mu, 2.2 * lambda.tail(w.m_env).cwiseAbs().maxCoeff());
    }
    const double merit0 = cost + mu * viol_sum;
    double D = 2 * w.q.dot(d) - mu * viol_sum;  // directional derivative of the merit
    if (D >= 0) D = -std::abs(d.dot(w.P * d));
    double alpha = 1.0, new_cost = cost, new_viol = viol, new_sum = viol_sum;
    bool accepted = false, derivatives_at_trial = false;
    Eigen::VectorXd z_try(w.n);
    for (int ls = 0; ls < o.sqp.max_line_search; ++ls, alpha *= o.sqp.backtrack) {
      z_try = z + alpha * d;
      // The full step is usually accepted: evaluate it with derivatives so that the next QP
      // needs no extra integration; backtracked trials only need values.
      derivatives_at_trial = ls == 0;
      if (!evaluate(z_try, &new_cost, &new_viol, &new_sum, derivatives_at_trial)) continue;
      if (new_cost + mu * new_sum <= merit0 + o.sqp.armijo * alpha * D) {
        accepted = true;
        break;
      }
    }
    if (!accepted) {
      evaluate(z, &cost, &viol, &viol_sum, true);  // restore the predictions at z
      s.status = SqpStatus::kLineSearchFailed;
      s.message = "no step decreased the merit function";
      info.alpha = 0;
      info.cost = cost;
      info.max_violation = viol;
      info.time_ms = MsSince(ti);
      s.per_iteration.push_back(info);
      ++s.iterations;
      break;
    }
    const double merit_change = merit0 - (new_cost + mu * new_sum);
    z = z_try;
    cost = new_cost;
    viol = new_viol;
    viol_sum = new_sum;
    if (better(cost, viol)) {
      z_best = z;
      best_cost = cost;
      best_viol = viol;
    }
    info.alpha = alpha;
    info.cost = cost;
    info.max_violation = viol;
    info.time_ms = MsSince(ti);
    s.per_iteration.push_back(info);
    ++s.iterations;
    if (alpha * info.step_norm <= o.sqp.step_tolerance ||
        std::abs(merit_change) <= o.sqp.merit_tolerance * std::max(1.0, std::abs(merit0))) {
      s.status = SqpStatus::kConverged;
      s.message = "converged";
      break;
    }
    // The next QP needs the derivatives at the accepted iterate.
    if (it + 1 < o.sqp.max_iterations && !derivatives_at_trial &&
        !evaluate(z, &cost, &viol, &viol_sum, true)) {
      s.status = SqpStatus::kPredictionFailed;
      s.message = "a model could not be differentiated at the accepted iterate";
      break;
    }
  }
  // 5. Return the best iterate found (re-evaluated so that the predictions match it).
  if (z_best != z) evaluate(z_best, &cost, &viol, &viol_sum, false);
  if (viol > o.sqp.feasibility_tolerance && s.status == SqpStatus::kConverged) {
    s.status = SqpStatus::kInfeasible;
    s.message = "converged to an iterate that violates the predicted envelope (least violation)";
  }
  return finish(z_best, cost, viol);
}

}  // namespace srmpc::rnmpc
