#include "srmpc/rnmpc/nmpc.h"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <limits>

#include "srmpc/common/error.h"
#include "srmpc/common/summary.h"
#include "srmpc/common/timing.h"
#include "srmpc/common/validation.h"
#include "srmpc/nlp/ipopt_backend.h"
#include "srmpc/nlp/sqp_solver.h"
#include "srmpc/rnmpc/nmpc_problem.h"

namespace srmpc::rnmpc {
namespace {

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
  assert(u.f_Hz >= t.u_min[0] && u.f_Hz <= t.u_max[0] && u.zc >= t.u_min[1] && u.zc <= t.u_max[1]);
  return u;
}
}  // namespace

const char* ToString(NlpSolver solver) {
  switch (solver) {
    case NlpSolver::kSqp:
      return "sqp";
    case NlpSolver::kIpopt:
      return "ipopt";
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

std::string SqpSummary::BriefReport() const {
  return BriefReportLine(ToString(status), message,
                         {{"iterations", double(iterations)},
                          {"qp_iterations", double(qp_iterations)},
                          {"max_violation_m", max_violation},
                          {"time_ms", time_ms}});
}

const char* ToString(SqpStatus status) {
  switch (status) {
    case SqpStatus::kNotRun:
      return "not_run";
    case SqpStatus::kConverged:
      return "converged";
    case SqpStatus::kIterationLimit:
      return "iteration_limit";
    case SqpStatus::kTimeLimit:
      return "time_limit";
    case SqpStatus::kInfeasible:
      return "infeasible";
    case SqpStatus::kLineSearchFailed:
      return "line_search_failed";
    case SqpStatus::kQpFailed:
      return "qp_failed";
    case SqpStatus::kPredictionFailed:
      return "prediction_failed";
  }
  return "unknown";
}

bool SqpOptions::IsValid(std::string* error) const {
  if (max_iterations < 1) return Fail(error, "sqp.max_iterations: must be >= 1");
  if (!(step_tolerance > 0 && step_tolerance < 1))
    return Fail(error, "sqp.step_tolerance: must be in (0, 1)");
  if (!(merit_tolerance > 0 && merit_tolerance < 1))
    return Fail(error, "sqp.merit_tolerance: must be in (0, 1)");
  if (!(armijo > 0 && armijo < 0.5)) return Fail(error, "sqp.armijo: must be in (0, 0.5)");
  if (!(backtrack > 0 && backtrack < 1)) return Fail(error, "sqp.backtrack: must be in (0, 1)");
  if (max_line_search < 1) return Fail(error, "sqp.max_line_search: must be >= 1");
  if (!(penalty_initial > 0)) return Fail(error, "sqp.penalty_initial: must be > 0");
  if (!(elastic_weight > 0)) return Fail(error, "sqp.elastic_weight: must be > 0");
  if (!(feasibility_tolerance > 0)) return Fail(error, "sqp.feasibility_tolerance: must be > 0");
  return qp.IsValid(error);
}

bool NmpcOptions::IsValid(std::string* error) const {
  if (!(envelope_backoff_m >= 0 && std::isfinite(envelope_backoff_m))) {
    return Fail(error, "nmpc.envelope_backoff_m: must be finite and >= 0");
  }
  if (!(y_scale.minCoeff() > 0 && u_scale.minCoeff() > 0 && y_scale.allFinite() &&
        u_scale.allFinite())) {
    return Fail(error, "nmpc.y_scale, u_scale: must be finite and > 0");
  }
  if (!(ipopt_tolerance > 0 && ipopt_tolerance < 1)) {
    return Fail(error, "nmpc.ipopt_tolerance: must be in (0, 1)");
  }
  return tuning.IsValid(error) && envelope.IsValid(error) && backoff_table.IsValid(error) &&
         sqp.IsValid(error);
}

// Everything sized by the horizons lives here, allocated once in the constructor. The problem
// (values, derivatives, layout) is NmpcProblem's; the solvers are srmpc::nlp's.
struct MultiModelNmpc::Impl {
  NmpcOptions o;
  NmpcProblem problem;
  std::vector<OffsetFreeFilter> filters;
  std::vector<Eigen::Vector2d> corrections;
  esp::Inputs u_prev;                   // last commanded input
  Eigen::VectorXd z_prev;               // last solution (shifted for the warm start)
  Eigen::VectorXd z0;                   // start point of the last Step
  bool last_fallback = true;            // the last Step held the input (no predictions to show)
  nlp::SqpSolver sqp;                   // keeps its QP working sets across samples
  nlp::SqpSolver::Summary sqp_summary;  // reused: no allocation per sample
  nlp::IpoptBackend ipopt;
  Eigen::Vector2d one_step = Eigen::Vector2d::Zero(), next = Eigen::Vector2d::Zero();

  // The general SQP set up as the controller's: Gauss-Newton QPs that are half the cost's
  // quadratic model (objective_scale 0.5, where the QP solver's tolerances were tuned), stop
  // on the scaled move step or the merit change, the best feasible iterate returned, no
  // second-order correction, and the penalty 10 % above the envelope rows' multipliers.
  static nlp::SqpSolver::Options SqpSolverOptions(const NmpcOptions& o, int num_moves) {
    nlp::SqpSolver::Options so;
    so.termination = nlp::SqpSolver::Termination::kStepOrMerit;
    so.max_iterations = o.sqp.max_iterations;
    so.step_tolerance = o.sqp.step_tolerance;
    so.merit_tolerance = o.sqp.merit_tolerance;
    so.step_scale = o.u_scale.replicate(num_moves / 2, 1);
    so.feasibility_tolerance = o.sqp.feasibility_tolerance;
    so.hessian = nlp::SqpSolver::HessianMode::kGaussNewton;
    so.objective_scale = 0.5;
    so.convexify = false;  // G'WyG + Wu with Wu > 0: positive definite
    so.return_best_iterate = true;
    so.project_onto_bounds = false;  // ShiftedGuess projects the start; the QP keeps the rest
    so.armijo = o.sqp.armijo;
    so.backtrack = o.sqp.backtrack;
    so.max_line_search = o.sqp.max_line_search;
    so.penalty_initial = o.sqp.penalty_initial;
    so.penalty_margin = 1.1;
    so.elastic_weight = o.sqp.elastic_weight;
    so.second_order_correction = false;
    so.derivatives_at_full_step = true;
    so.warm_start = true;
    so.time_limit_s = o.tuning.time_limit_s;
    so.qp = o.sqp.qp;
    return so;
  }

  static nlp::IpoptBackend::Options IpoptOptions(const NmpcOptions& o) {
    nlp::IpoptBackend::Options io;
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
      : o(options),
        problem(model, options, models),
        sqp(SqpSolverOptions(options, problem.num_moves())),
        ipopt(IpoptOptions(options)) {
    const int num_models = static_cast<int>(models.size());
    for (int p = 0; p < num_models; ++p) {
      if (o.tuning.offset_filter == OffsetFilterKind::kKalman) {
        filters.emplace_back(o.tuning.kalman);
      } else {
        filters.emplace_back(kNumOutputs, o.tuning.filter);
      }
    }
    corrections.assign(num_models, Eigen::Vector2d::Zero());
    z_prev.setZero(problem.num_moves());
    z0.setZero(problem.num_moves());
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
const NmpcProblem& MultiModelNmpc::problem() const { return impl_->problem; }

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

namespace {

SqpStatus FromSqpSolver(nlp::SqpSolver::Status status) {
  using S = nlp::SqpSolver::Status;
  switch (status) {
    case S::kConverged:
      return SqpStatus::kConverged;
    case S::kIterationLimit:
      return SqpStatus::kIterationLimit;
    case S::kTimeLimit:
      return SqpStatus::kTimeLimit;
    case S::kInfeasible:
      return SqpStatus::kInfeasible;
    case S::kLineSearchFailed:
      return SqpStatus::kLineSearchFailed;
    case S::kEvaluationFailed:
      return SqpStatus::kPredictionFailed;
    case S::kNotRun:
    case S::kQpFailed:
    case S::kInvalidProblem:
      break;
  }
  return SqpStatus::kQpFailed;
}

SqpStatus FromIpopt(nlp::IpoptBackend::Status status, bool feasible) {
  using S = nlp::IpoptBackend::Status;
  switch (status) {
    case S::kSolved:
    case S::kAcceptable:
      return feasible ? SqpStatus::kConverged : SqpStatus::kInfeasible;
    case S::kIterationLimit:
      return SqpStatus::kIterationLimit;
    case S::kTimeLimit:
      return SqpStatus::kTimeLimit;
    default:
      return SqpStatus::kInfeasible;
  }
}

}  // namespace

esp::Inputs MultiModelNmpc::Step(const esp::Inputs& applied, const Eigen::Vector2d& y,
                                 const Eigen::Vector2d& r, SqpSummary* summary) {
  const auto t0 = Clock::now();
  Impl& w = *impl_;
  SqpSummary local;
  SqpSummary& s = summary ? *summary : local;
  s = SqpSummary();

  // 1. Models and their offset-free corrections see the new measurement.
  for (int p = 0; p < num_models(); ++p) {
    const Eigen::Vector2d y_model = models_[p]->Advance(applied, y);
    if (p == nominal_) w.one_step = y_model;
    w.filters[p].Update(y, y_model);
    w.corrections[p] = w.filters[p].correction();
    // The Kalman form keeps the filtered output, not the noisy measurement, in the history.
    if (w.filters[p].history_estimate()) {
      models_[p]->ReplaceLatestOutput(w.filters[p].output_estimate());
    }
  }
  // The implementation error (applied - commanded) is measured; future inputs carry it too.
  const Eigen::Vector2d bias(applied.f_Hz - w.u_prev.f_Hz, applied.zc - w.u_prev.zc);
  const Eigen::Vector2d u_base(w.u_prev.f_Hz, w.u_prev.zc);
  w.problem.SetSample(u_base, bias, r, nominal_, w.corrections);

  // 2. Initial guess: the last solution shifted by one sample, projected onto the move limits.
  Eigen::VectorXd z = w.problem.ShiftedGuess(w.z_prev);
  const bool solved =
      w.o.solver == NlpSolver::kIpopt ? SolveWithIpopt(&z, &s) : SolveWithSqp(&z, &s);
  if (!solved) {
    s.message += "; holding the last input (safe fallback)";
    s.fallback = true;
    s.time_ms = MsSince(t0);
    w.z_prev.setZero();
    w.last_fallback = true;
    w.u_prev = IntoBox(w.u_prev, w.o.tuning, w.u_prev);
    return w.u_prev;
  }
  // 3. The first move of the returned solution (the problem was last evaluated at z).
  const Eigen::Vector2d u_min(w.o.tuning.u_min[0], w.o.tuning.u_min[1]);
  const Eigen::Vector2d u_max(w.o.tuning.u_max[0], w.o.tuning.u_max[1]);
  s.max_violation = w.problem.max_violation();
  w.z_prev = z;
  w.last_fallback = false;
  const Eigen::Vector2d u_next = (u_base + z.head<2>()).cwiseMax(u_min).cwiseMin(u_max);
  w.next = w.problem.prediction(nominal_).Y.row(0).transpose() + w.problem.cost_offset();
  w.u_prev = IntoBox({u_next[0], u_next[1]}, w.o.tuning, w.u_prev);
  s.time_ms = MsSince(t0);
  return w.u_prev;
}

// Our SQP from z (or from zero moves when a model cannot be evaluated at z). False: fall back
// (no model evaluation, or the first QP failed), with the reason in s.
bool MultiModelNmpc::SolveWithSqp(Eigen::VectorXd* z, SqpSummary* s) {
  Impl& w = *impl_;
  nlp::SqpSolver::Summary& ss = w.sqp_summary;
  w.z0 = *z;
  w.sqp.Solve(&w.problem, z, &ss);
  if (ss.status == nlp::SqpSolver::Status::kEvaluationFailed && ss.iterations == 0) {
    z->setZero();
    w.z0 = *z;
    w.sqp.Solve(&w.problem, z, &ss);
  }
  s->iterations = ss.iterations;
  s->qp_iterations = ss.qp_iterations;
  s->status = FromSqpSolver(ss.status);
  s->message = ss.message;
  for (const auto& it : ss.per_iteration) {
    s->per_iteration.push_back(
        {it.f, it.max_violation, it.step_norm, it.alpha, it.qp_iterations, it.elastic, it.time_ms});
  }
  if (ss.status == nlp::SqpSolver::Status::kEvaluationFailed && ss.iterations == 0) {
    s->message = "a model could not be evaluated";
    return false;
  }
  if (ss.status == nlp::SqpSolver::Status::kQpFailed && ss.iterations <= 1) return false;
  if (ss.status == nlp::SqpSolver::Status::kQpFailed) s->message += "; best iterate kept";
  s->cost = ss.f;
  return true;
}

// The IPOPT peer backend on the identical NLP, from the same start point.
bool MultiModelNmpc::SolveWithIpopt(Eigen::VectorXd* z, SqpSummary* s) {
  Impl& w = *impl_;
  nlp::NlpEvaluation ev;
  if (!w.problem.Evaluate(*z, false, &ev)) {
    z->setZero();
    if (!w.problem.Evaluate(*z, false, &ev)) {
      w.z0 = *z;
      s->status = SqpStatus::kPredictionFailed;
      s->message = "a model could not be evaluated";
      return false;
    }
  }
  w.z0 = *z;
  nlp::IpoptBackend::Summary is;
  w.ipopt.Solve(&w.problem, z, &is);
  s->iterations = is.iterations;
  if (is.status == nlp::IpoptBackend::Status::kUnavailable ||
      is.status == nlp::IpoptBackend::Status::kFailed ||
      is.status == nlp::IpoptBackend::Status::kNotRun) {
    s->status = SqpStatus::kQpFailed;
    s->message = "IPOPT failed: " + is.message;
    return false;
  }
  if (!w.problem.Evaluate(*z, false, &ev)) {
    s->status = SqpStatus::kPredictionFailed;
    s->message = "a model could not be evaluated at IPOPT's point";
    return false;
  }
  s->status = FromIpopt(is.status, w.problem.max_violation() <= w.o.sqp.feasibility_tolerance);
  s->message = is.message;
  s->cost = ev.f;
  return true;
}

}  // namespace srmpc::rnmpc
