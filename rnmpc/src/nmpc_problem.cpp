#include "srmpc/rnmpc/nmpc_problem.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "srmpc/common/error.h"

namespace srmpc::rnmpc {

NmpcProblem::NmpcProblem(const esp::Model& plant_model, const NmpcOptions& options,
                         std::vector<Predictor*> models)
    : o_(options), envelope_(plant_model, options.envelope), models_(std::move(models)) {
  std::string error;
  if (!o_.IsValid(&error)) throw Error(error);
  if (models_.empty()) throw Error("nmpc: the ensemble has no model");
  np_ = o_.tuning.Np;
  nc_ = o_.tuning.Nc;
  n_ = kNumInputs * nc_;
  rows_per_step_ = std::isfinite(o_.envelope.H_max_m) ? 3 : 2;
  m_env_ = num_models() * np_ * rows_per_step_;
  M_.setZero(kNumInputs * np_, n_);
  for (int j = 0; j < np_; ++j) {
    for (int i = 0; i <= std::min(j, nc_ - 1); ++i) {
      M_.block<kNumInputs, kNumInputs>(kNumInputs * j, kNumInputs * i).setIdentity();
    }
  }
  backoff_.resize(rows_per_step_, np_);
  for (int c = 0; c < rows_per_step_; ++c) {
    for (int j = 0; j < np_; ++j) {
      backoff_(c, j) = o_.envelope_backoff_m + o_.backoff_table.At(EnvelopeLimit(c), j);
    }
  }
  wy_.resize(kNumOutputs * np_);
  for (int j = 0; j < np_; ++j) {
    for (int i = 0; i < kNumOutputs; ++i) {
      wy_[kNumOutputs * j + i] = o_.tuning.Q[i] / (o_.y_scale[i] * o_.y_scale[i]);
    }
  }
  wu_.resize(n_);
  for (int j = 0; j < nc_; ++j) {
    for (int i = 0; i < kNumInputs; ++i) {
      wu_[kNumInputs * j + i] = o_.tuning.R[i] / (o_.u_scale[i] * o_.u_scale[i]);
    }
  }
  corrections_.assign(num_models(), Eigen::Vector2d::Zero());
  constrained_.assign(num_models(), 1);
  pred_.resize(num_models());
  G_.resize(num_models());
  U_.setZero(np_, kNumInputs);
  res_.setZero(kNumOutputs * np_);
}

void NmpcProblem::SetSample(const Eigen::Vector2d& u_base, const Eigen::Vector2d& bias,
                            const Eigen::Vector2d& r, int nominal,
                            const std::vector<Eigen::Vector2d>& corrections) {
  if (nominal < 0 || nominal >= num_models() ||
      static_cast<int>(corrections.size()) != num_models()) {
    throw Error("nmpc problem: nominal index or number of corrections does not match the ensemble");
  }
  u_base_ = u_base;
  bias_ = bias;
  r_ = r;
  nominal_ = nominal;
  corrections_ = corrections;
}

Eigen::VectorXd NmpcProblem::ShiftedGuess(const Eigen::VectorXd& z_prev) const {
  Eigen::VectorXd z = Eigen::VectorXd::Zero(n_);
  if (z_prev.size() == n_) {
    for (int j = 0; j + 1 < nc_; ++j) z.segment<2>(2 * j) = z_prev.segment<2>(2 * j + 2);
  }
  const Eigen::Vector2d du_max(o_.tuning.du_max[0], o_.tuning.du_max[1]);
  const Eigen::Vector2d u_min(o_.tuning.u_min[0], o_.tuning.u_min[1]);
  const Eigen::Vector2d u_max(o_.tuning.u_max[0], o_.tuning.u_max[1]);
  Eigen::Vector2d u_run = u_base_;
  for (int j = 0; j < nc_; ++j) {
    Eigen::Vector2d dz = z.segment<2>(2 * j).cwiseMax(-du_max).cwiseMin(du_max);
    dz = (u_run + dz).cwiseMax(u_min).cwiseMin(u_max) - u_run;
    z.segment<2>(2 * j) = dz;
    u_run += dz;
  }
  return z;
}

void NmpcProblem::GetBounds(Eigen::VectorXd* x_lower, Eigen::VectorXd* x_upper,
                            Eigen::VectorXd* c_lower, Eigen::VectorXd* c_upper) const {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  x_lower->resize(n_);
  x_upper->resize(n_);
  c_lower->resize(n_ + m_env_);
  c_upper->resize(n_ + m_env_);
  for (int j = 0; j < nc_; ++j) {
    for (int i = 0; i < kNumInputs; ++i) {
      (*x_lower)[2 * j + i] = -o_.tuning.du_max[i];
      (*x_upper)[2 * j + i] = o_.tuning.du_max[i];
      (*c_lower)[2 * j + i] = o_.tuning.u_min[i] - u_base_[i];
      (*c_upper)[2 * j + i] = o_.tuning.u_max[i] - u_base_[i];
    }
  }
  c_lower->tail(m_env_).setZero();
  c_upper->tail(m_env_).setConstant(kInf);
  for (int p = 0; p < num_models(); ++p) {
    if (constrained(p)) continue;
    c_lower->segment(envelope_row(p, 0, 0), np_ * rows_per_step_).setConstant(-kInf);
  }
}

Eigen::Vector2d NmpcProblem::constraint_offset(int p) const {
  switch (o_.constraint_correction) {
    case ConstraintCorrection::kNone:
      return Eigen::Vector2d::Zero();
    case ConstraintCorrection::kOwn:
      return corrections_[p];
    case ConstraintCorrection::kNominal:
      return corrections_[nominal_];
  }
  return Eigen::Vector2d::Zero();
}

void NmpcProblem::SetConstrained(const std::vector<bool>& constrained) {
  if (static_cast<int>(constrained.size()) != num_models()) {
    throw Error("nmpc: SetConstrained needs one flag per model (" + std::to_string(num_models()) +
                "), got " + std::to_string(constrained.size()));
  }
  if (std::none_of(constrained.begin(), constrained.end(), [](bool c) { return c; })) {
    throw Error("nmpc: at least one model must be a constraint model");
  }
  for (int p = 0; p < num_models(); ++p) constrained_[p] = constrained[p] ? 1 : 0;
}

bool NmpcProblem::Evaluate(const Eigen::VectorXd& z, bool with_derivatives,
                           nlp::NlpEvaluation* out) {
  ++evaluations_;
  const double k_ut = envelope_.k_ut(), k_dt = envelope_.k_dt(), H_max = o_.envelope.H_max_m;
  const Eigen::VectorXd flat = M_ * z;
  for (int j = 0; j < np_; ++j) {
    for (int i = 0; i < kNumInputs; ++i) {
      U_(j, i) = u_base_[i] + flat[kNumInputs * j + i] + bias_[i];
    }
  }
  out->c.resize(n_ + m_env_);
  out->c.head(n_) = flat.head(n_);
  if (with_derivatives) {
    out->jac.setZero(n_ + m_env_, n_);
    out->jac.topRows(n_) = M_.topRows(n_);
  }
  max_violation_ = 0;
  violation_sum_ = 0;
  for (int p = 0; p < num_models(); ++p) {
    if (!constrained(p) && p != nominal_) {
      // Neither cost nor constraint: not predicted; its rows are free (see GetBounds).
      out->c.segment(envelope_row(p, 0, 0), np_ * rows_per_step_).setZero();
      continue;
    }
    Prediction& pr = pred_[p];
    if (!models_[p]->Predict(U_, &pr, with_derivatives) || !pr.Y.allFinite() ||
        (with_derivatives && !pr.dYdU.allFinite())) {
      return false;
    }
    const Eigen::Vector2d e = constraint_offset(p);
    if (with_derivatives) G_[p].noalias() = pr.dYdU * M_;
    for (int j = 0; j < np_; ++j) {
      const double H = pr.Y(j, 0) + e[0], qc = pr.Y(j, 1) + e[1];
      const double g[3] = {H - k_ut * qc * qc - backoff_(0, j), k_dt * qc * qc - H - backoff_(1, j),
                           H_max - H - (rows_per_step_ == 3 ? backoff_(2, j) : 0.0)};
      for (int c = 0; c < rows_per_step_; ++c) {
        out->c[envelope_row(p, j, c)] = g[c];
        if (!constrained(p)) continue;
        max_violation_ = std::max(max_violation_, -g[c]);
        violation_sum_ += std::max(0.0, -g[c]);
      }
      if (!with_derivatives || !constrained(p)) continue;
      const auto gH = G_[p].row(2 * j), gq = G_[p].row(2 * j + 1);
      out->jac.row(envelope_row(p, j, 0)) = gH - 2 * k_ut * qc * gq;
      out->jac.row(envelope_row(p, j, 1)) = 2 * k_dt * qc * gq - gH;
      if (rows_per_step_ == 3) out->jac.row(envelope_row(p, j, 2)) = -gH;
    }
  }
  const auto& Yn = pred_[nominal_].Y;
  const Eigen::Vector2d& e_nom = corrections_[nominal_];
  for (int j = 0; j < np_; ++j) {
    for (int i = 0; i < kNumOutputs; ++i) res_[kNumOutputs * j + i] = Yn(j, i) + e_nom[i] - r_[i];
  }
  out->f = res_.dot(wy_.cwiseProduct(res_)) + z.dot(wu_.cwiseProduct(z));
  if (with_derivatives) {
    out->grad.noalias() = G_[nominal_].transpose() * wy_.cwiseProduct(res_);
    out->grad += wu_.cwiseProduct(z);
    out->grad *= 2;
  }
  return true;
}

std::vector<int> NmpcProblem::elastic_rows() const {
  std::vector<int> rows(m_env_);
  for (int i = 0; i < m_env_; ++i) rows[i] = n_ + i;
  return rows;
}

bool NmpcProblem::Hessian(const Eigen::VectorXd&, double sigma, const Eigen::VectorXd&,
                          Eigen::MatrixXd* H) {
  const Eigen::MatrixXd& Gn = G_[nominal_];
  if (Gn.rows() != kNumOutputs * np_ || Gn.cols() != n_) return false;
  H->noalias() = Gn.transpose() * wy_.asDiagonal() * Gn;
  H->diagonal() += wu_;
  *H *= 2 * sigma;
  return true;
}

}  // namespace srmpc::rnmpc
