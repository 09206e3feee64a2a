// The multi-model MPC problem of one controller iteration as an NlpProblem: the single place
// where the ensemble's predictions become cost, constraint values and their derivatives. Both
// MultiModelNmpc's specialised SQP and the general solvers (SqpSolver, IpoptBackend) evaluate
// it, so every backend solves the identical NLP.
//
// Variables z (n = 2 Nc): the moves dz_j = u_{k+j} - u_{k+j-1} of (f [Hz], Zc), j < Nc; the
// inputs are held after Nc (move blocking: U = u_base + bias + M z with M lower block
// triangular of identities, rows j >= Nc repeating row Nc - 1).
// Bounds: |dz_j| <= du_max (the rate limits).
// Constraints, in this row order:
//   rows [0, n): the commanded inputs u_base + sum_{i<=j} dz_i within [u_min, u_max];
//   then for every model p, every predicted step j and kind c (in that nesting order) the
//   envelope band on the model's prediction plus its constraint offset (the paper's form: no
//   offset; see ConstraintCorrection), each row g >= 0 with
//     c = 0: H - k_ut q^2 - b,  c = 1: k_dt q^2 - H - b,  c = 2 (only with a finite H_max):
//     H_max - H - b,  b = envelope_backoff_m + backoff_table.At(c, j) (backoff.h).
// Objective: sum_j |(y_nom,j + e_nom - r)|^2_Wy + |z|^2_Wu with Wy = Q / y_scale^2 and
// Wu = R / u_scale^2 (the paper's robust_cost_narx on the nominal model). Its Gauss-Newton
// Hessian 2 (G'Wy G + Wu), G = dY_nom/dz, is offered as NlpHessian::kGaussNewton.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "srmpc/esp_model/envelope.h"
#include "srmpc/nlp/nlp.h"
#include "srmpc/rnmpc/nmpc.h"
#include "srmpc/rnmpc/predictor.h"

namespace srmpc::rnmpc {

class NmpcProblem : public nlp::NlpProblem {
 public:
  // `models` are not owned and must outlive the problem. Throws srmpc::Error for invalid
  // options or an empty ensemble.
  NmpcProblem(const esp::Model& plant_model, const NmpcOptions& options,
              std::vector<Predictor*> models);

  // The data of one controller iteration: the last commanded input, the measured
  // implementation error carried into the predictions, the set-point, the nominal model and
  // each model's offset-free correction. The cost adds the nominal's correction to its
  // predictions; the envelope rows of model p add constraint_offset(p), which
  // options.constraint_correction picks (none: 0, own: its correction, nominal: the nominal's).
  void SetSample(const Eigen::Vector2d& u_base, const Eigen::Vector2d& bias,
                 const Eigen::Vector2d& r, int nominal,
                 const std::vector<Eigen::Vector2d>& corrections);

  // Which models are constraint models (default: all). A model that is not is predicted only
  // while it is the nominal one (for the cost); its envelope rows stay in the layout with
  // bounds (-inf, +inf) and zero Jacobian, and it does not count towards max_violation. This is
  // RNMPC_MZ's case: the scheduled nominal of a zone outside the constraint ensemble. Throws
  // srmpc::Error for a wrong size or no constraint model at all.
  void SetConstrained(const std::vector<bool>& constrained);
  bool constrained(int p) const { return constrained_[p] != 0; }

  // The last solution shifted by one sample (the last move repeated as zero), projected onto
  // the rate limits and the input bounds: the warm start of the next iteration.
  Eigen::VectorXd ShiftedGuess(const Eigen::VectorXd& z_prev) const;

  // Layout.
  int num_models() const { return static_cast<int>(models_.size()); }
  int num_moves() const { return n_; }
  int horizon() const { return np_; }
  int control_horizon() const { return nc_; }
  int rows_per_step() const { return rows_per_step_; }
  int num_envelope_rows() const { return m_env_; }
  int first_envelope_row() const { return n_; }
  // Row of model p, step j, kind c in c(x).
  int envelope_row(int p, int j, int c) const { return n_ + (p * np_ + j) * rows_per_step_ + c; }
  const Eigen::MatrixXd& blocking() const { return M_; }  // M (2 Np x n)
  // The back-off of limit c at predicted step j [m] (the b above).
  double backoff(int c, int j) const { return backoff_(c, j); }
  int nominal() const { return nominal_; }

  // NlpProblem.
  int num_variables() const override { return n_; }
  int num_constraints() const override { return n_ + m_env_; }
  // Only the envelope rows may be violated (softened in elastic mode, priced in the merit);
  // the input rows are linear and hold at every iterate.
  std::vector<int> elastic_rows() const override;
  void GetBounds(Eigen::VectorXd* x_lower, Eigen::VectorXd* x_upper, Eigen::VectorXd* c_lower,
                 Eigen::VectorXd* c_upper) const override;
  bool Evaluate(const Eigen::VectorXd& z, bool with_derivatives, nlp::NlpEvaluation* out) override;
  nlp::NlpHessian hessian_kind() const override { return nlp::NlpHessian::kGaussNewton; }
  bool Hessian(const Eigen::VectorXd& z, double sigma, const Eigen::VectorXd& y,
               Eigen::MatrixXd* H) override;

  // State of the last Evaluate: each model's own (uncorrected) predictions, dY/dz per model
  // (when it had derivatives), the inputs, the nominal residuals and the envelope violation
  // [m]. The cost's trajectory is prediction(nominal()).Y plus cost_offset() on every row; the
  // constraint rows of model p act on prediction(p).Y plus constraint_offset(p).
  const Prediction& prediction(int p) const { return pred_[p]; }
  Eigen::Vector2d cost_offset() const { return corrections_[nominal_]; }
  Eigen::Vector2d constraint_offset(int p) const;
  const Eigen::MatrixXd& dYdz(int p) const { return G_[p]; }
  const Eigen::MatrixXd& inputs() const { return U_; }
  double max_violation() const { return max_violation_; }
  double violation_sum() const { return violation_sum_; }
  int evaluations() const { return evaluations_; }

 private:
  NmpcOptions o_;
  esp::Envelope envelope_;
  std::vector<Predictor*> models_;
  int np_, nc_, n_, rows_per_step_, m_env_;
  Eigen::MatrixXd M_;
  Eigen::MatrixXd backoff_;  // rows_per_step x Np
  Eigen::VectorXd wy_, wu_;
  Eigen::Vector2d u_base_ = Eigen::Vector2d::Zero(), bias_ = Eigen::Vector2d::Zero(),
                  r_ = Eigen::Vector2d::Zero();
  int nominal_ = 0;
  std::vector<Eigen::Vector2d> corrections_;
  std::vector<char> constrained_;
  std::vector<Prediction> pred_;
  std::vector<Eigen::MatrixXd> G_;
  Eigen::MatrixXd U_;
  Eigen::VectorXd res_;
  double max_violation_ = 0, violation_sum_ = 0;
  int evaluations_ = 0;
};

}  // namespace srmpc::rnmpc
