#include "srmpc/rnmpc/nmpc.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "srmpc/common/error.h"
#include "srmpc/qp/solver.h"

namespace srmpc::rnmpc {
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

bool Fail(std::string* error, const std::string& m) {
  if (error) *error = m;
  return false;
}

}  // namespace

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
  return tuning.IsValid(error) && envelope.IsValid(error) && sqp.IsValid(error);
}

// Everything sized by the horizons lives here, allocated once in the constructor.
struct MultiModelNmpc::Impl {
  NmpcOptions o;
  esp::Envelope envelope;
  int np, nc, n;       // horizons; n = 2 nc decision variables
  int rows_per_step;   // envelope rows per model and step (2, or 3 with a head cap)
  int m_env, m;        // envelope rows, all rows
  Eigen::MatrixXd M;   // (2 np x n): U (flattened) = u_base + M z
  Eigen::VectorXd wy, wu;  // diagonal weights of the cost
  std::vector<OffsetFreeFilter> filters;
  std::vector<Prediction> pred;  // per model
  std::vector<Eigen::MatrixXd> G;  // per model: dY/dz = dYdU M
  esp::Inputs u_prev;  // last commanded input
  Eigen::VectorXd z_prev;  // last solution (shifted for the warm start)
  qp::Solver hard, elastic;
  bool hard_ready = false, elastic_ready = false;
  Eigen::MatrixXd P, A;
  Eigen::VectorXd q, l, u;
  Eigen::Vector2d one_step = Eigen::Vector2d::Zero(), next = Eigen::Vector2d::Zero();
  Eigen::MatrixXd U;    // (np x 2) inputs of the current evaluation
  Eigen::VectorXd res;  // (2 np) nominal residuals y + e - r of the current evaluation

  Impl(const esp::Model& model, const NmpcOptions& options, int num_models)
      : o(options), envelope(model, options.envelope) {
    np = o.tuning.Np;
    nc = o.tuning.Nc;
    n = kNumInputs * nc;
    rows_per_step = std::isfinite(o.envelope.H_max_m) ? 3 : 2;
    m_env = num_models * np * rows_per_step;
    m = 2 * n + m_env;
    M.setZero(kNumInputs * np, n);
    for (int j = 0; j < np; ++j) {
      for (int i = 0; i <= std::min(j, nc - 1); ++i) {
        M.block<kNumInputs, kNumInputs>(kNumInputs * j, kNumInputs * i).setIdentity();
      }
    }
    wy.resize(kNumOutputs * np);
    for (int j = 0; j < np; ++j) {
      for (int i = 0; i < kNumOutputs; ++i) {
        wy[kNumOutputs * j + i] = o.tuning.Q[i] / (o.y_scale[i] * o.y_scale[i]);
      }
    }
    wu.resize(n);
    for (int j = 0; j < nc; ++j) {
      for (int i = 0; i < kNumInputs; ++i) {
        wu[kNumInputs * j + i] = o.tuning.R[i] / (o.u_scale[i] * o.u_scale[i]);
      }
    }
    for (int p = 0; p < num_models; ++p) filters.emplace_back(kNumOutputs, o.tuning.filter);
    pred.resize(num_models);
    G.resize(num_models);
    z_prev.setZero(n);
    U.setZero(np, kNumInputs);
    res.setZero(kNumOutputs * np);
    P.setZero(n, n);
    A.setZero(m, n);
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
  impl_ = std::make_unique<Impl>(plant_model, options, static_cast<int>(models_.size()));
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

  // 1. Models and their offset-free corrections see the new measurement.
  for (int p = 0; p < num_models; ++p) {
    const Eigen::Vector2d y_model = models_[p]->Advance(applied, y);
    if (p == nominal_) w.one_step = y_model;
    w.filters[p].Update(y, y_model);
  }
  // The implementation error (applied - commanded) is measured; future inputs carry it too.
  const Eigen::Vector2d bias(applied.f_Hz - w.u_prev.f_Hz, applied.zc - w.u_prev.zc);
  const Eigen::Vector2d u_base(w.u_prev.f_Hz, w.u_prev.zc);
  const Eigen::Vector2d du_max(o.tuning.du_max[0], o.tuning.du_max[1]);
  const Eigen::Vector2d u_min(o.tuning.u_min[0], o.tuning.u_min[1]);
  const Eigen::Vector2d u_max(o.tuning.u_max[0], o.tuning.u_max[1]);
  const double k_ut = w.envelope.k_ut(), k_dt = w.envelope.k_dt(), H_max = o.envelope.H_max_m;
  const double backoff = o.envelope_backoff_m;

  const auto fallback = [&](SqpStatus status, const std::string& why) {
    s.status = status;
    s.message = why + "; holding the last input (safe fallback)";
    s.fallback = true;
    s.time_ms = MsSince(t0);
    w.z_prev.setZero();
    return w.u_prev;
  };

  // Evaluates every model at moves z; fills predictions, cost and the worst violation.
  Eigen::MatrixXd& U = w.U;
  Eigen::VectorXd& res = w.res;
  const auto evaluate = [&](const Eigen::VectorXd& z, double* cost, double* violation,
                            double* violation_sum, bool with_derivatives) {
    const Eigen::VectorXd flat = w.M * z;
    for (int j = 0; j < w.np; ++j) {
      for (int i = 0; i < kNumInputs; ++i) U(j, i) = u_base[i] + flat[kNumInputs * j + i] + bias[i];
    }
    *violation = 0;
    *violation_sum = 0;
    for (int p = 0; p < num_models; ++p) {
      if (!models_[p]->Predict(U, &w.pred[p], with_derivatives) || !w.pred[p].Y.allFinite() ||
          (with_derivatives && !w.pred[p].dYdU.allFinite())) {
        return false;
      }
      const bool corrected = p == nominal_ || o.correct_constraint_models;
      const Eigen::Vector2d e = corrected ? w.filters[p].correction() : Eigen::Vector2d::Zero();
      for (int j = 0; j < w.np; ++j) {
        w.pred[p].Y(j, 0) += e[0];
        w.pred[p].Y(j, 1) += e[1];
        const double H = w.pred[p].Y(j, 0), qc = w.pred[p].Y(j, 1);
        const double g[3] = {H - k_ut * qc * qc - backoff, k_dt * qc * qc - H - backoff,
                             H_max - H - backoff};
        for (int c = 0; c < w.rows_per_step; ++c) {
          *violation = std::max(*violation, -g[c]);
          *violation_sum += std::max(0.0, -g[c]);
        }
      }
    }
    const auto& Yn = w.pred[nominal_].Y;
    for (int j = 0; j < w.np; ++j) {
      for (int i = 0; i < kNumOutputs; ++i) res[kNumOutputs * j + i] = Yn(j, i) - r[i];
    }
    *cost = res.dot(w.wy.cwiseProduct(res)) + z.dot(w.wu.cwiseProduct(z));
    return true;
  };

  // 2. Initial guess: the last solution shifted by one sample, projected onto the move limits.
  Eigen::VectorXd z = Eigen::VectorXd::Zero(w.n);
  for (int j = 0; j + 1 < w.nc; ++j) z.segment<2>(2 * j) = w.z_prev.segment<2>(2 * j + 2);
  Eigen::Vector2d u_run = u_base;
  for (int j = 0; j < w.nc; ++j) {
    Eigen::Vector2d dz = z.segment<2>(2 * j).cwiseMax(-du_max).cwiseMin(du_max);
    dz = (u_run + dz).cwiseMax(u_min).cwiseMin(u_max) - u_run;
    z.segment<2>(2 * j) = dz;
    u_run += dz;
  }

  double cost = 0, viol = 0, viol_sum = 0;
  if (!evaluate(z, &cost, &viol, &viol_sum, true)) {
    z.setZero();
    if (!evaluate(z, &cost, &viol, &viol_sum, true)) {
      return fallback(SqpStatus::kPredictionFailed, "a model could not be evaluated");
    }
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
    // 3. Gauss-Newton QP in the step d, on dY/dz = dY/dU M of every model.
    for (int p = 0; p < num_models; ++p) w.G[p].noalias() = w.pred[p].dYdU * w.M;
    const Eigen::MatrixXd& Gn = w.G[nominal_];
    w.P.noalias() = Gn.transpose() * w.wy.asDiagonal() * Gn;
    w.P.diagonal() += w.wu;
    w.q.noalias() = Gn.transpose() * w.wy.cwiseProduct(w.res);
    w.q += w.wu.cwiseProduct(z);
    w.A.setZero();
    // rate limits on the moves
    w.A.topRows(w.n).setIdentity();
    for (int j = 0; j < w.nc; ++j) {
      for (int i = 0; i < 2; ++i) {
        w.l[2 * j + i] = -du_max[i] - z[2 * j + i];
        w.u[2 * j + i] = du_max[i] - z[2 * j + i];
      }
    }
    // input bounds over the control horizon (the inputs are constant after it)
    const Eigen::VectorXd flat = w.M * z;
    for (int j = 0; j < w.nc; ++j) {
      for (int i = 0; i < 2; ++i) {
        const int row = w.n + 2 * j + i;
        w.A.row(row) = w.M.row(2 * j + i);
        w.l[row] = u_min[i] - u_base[i] - flat[2 * j + i];
        w.u[row] = u_max[i] - u_base[i] - flat[2 * j + i];
      }
    }
    // the envelope band for every model at every predicted step
    int row = 2 * w.n;
    for (int p = 0; p < num_models; ++p) {
      for (int j = 0; j < w.np; ++j) {
        const double H = w.pred[p].Y(j, 0), qc = w.pred[p].Y(j, 1);
        const auto gH = w.G[p].row(2 * j), gq = w.G[p].row(2 * j + 1);
        w.A.row(row) = gH - 2 * k_ut * qc * gq;
        w.l[row] = -(H - k_ut * qc * qc - backoff);
        w.u[row++] = qp::Settings().infinity;
        w.A.row(row) = 2 * k_dt * qc * gq - gH;
        w.l[row] = -(k_dt * qc * qc - H - backoff);
        w.u[row++] = qp::Settings().infinity;
        if (w.rows_per_step == 3) {
          w.A.row(row) = -gH;
          w.l[row] = -(H_max - H - backoff);
          w.u[row++] = qp::Settings().infinity;
        }
      }
    }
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
        for (int i = 0; i < w.m_env; ++i) soft[i] = 2 * w.n + i;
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
    info.step_norm = (d.array() / o.u_scale.replicate(w.nc, 1).array()).abs().maxCoeff();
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
  s.cost = cost;
  s.max_violation = viol;
  w.z_prev = z_best;
  Eigen::Vector2d u_next = (u_base + z_best.head<2>()).cwiseMax(u_min).cwiseMin(u_max);
  w.next = w.pred[nominal_].Y.row(0).transpose();
  w.u_prev = {u_next[0], u_next[1]};
  s.time_ms = MsSince(t0);
  return w.u_prev;
}

}  // namespace srmpc::rnmpc
