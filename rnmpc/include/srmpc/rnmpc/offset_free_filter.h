// The offset-free error filter of the paper (eqs. DeltaFiltro-EtakPrior, after Plucenio et al.):
// a per-output correction eta that is added to the model's predictions so that the closed loop
// has no steady-state offset. With omega = 0 and K = 1 (the paper's and docs/scenarios.md's choice)
// eta[k] equals the latest one-step prediction error y_m[k] - y_model[k|k-1]: an integrating
// output-disturbance correction.
#pragma once

#include <string>

#include <Eigen/Core>

namespace srmpc::rnmpc {

struct OffsetFreeFilterOptions {
  // Weight of the previous increment, [0, 1). 0 = no smoothing of the correction.
  double omega = 0.0;
  // Integrator gain, in (0, 2 (1 + omega) / (1 - omega)): the Jury conditions for the poles of
  // z^2 - (omega + 1 - K (1 - omega)) z + omega to lie inside the unit circle. 1 = full
  // correction each sample.
  double K = 1.0;
  bool IsValid(std::string* error) const;
};

class OffsetFreeFilter {
 public:
  // Throws srmpc::Error for invalid options.
  explicit OffsetFreeFilter(int num_outputs, const OffsetFreeFilterOptions& options = {});

  // One sample: y_measured is the plant's y_m[k], y_model the model's one-step prediction
  // y_rm[k|k-1] (without the correction). Updates and returns eta[k].
  const Eigen::VectorXd& Update(const Eigen::VectorXd& y_measured, const Eigen::VectorXd& y_model);

  // The correction e_j added to the nominal predictions in the cost.
  const Eigen::VectorXd& correction() const { return eta_; }
  // The a priori error of the last update: y_m[k] - (y_model[k|k-1] + eta[k-1]).
  const Eigen::VectorXd& prior_error() const { return e_pri_; }
  void Reset();

 private:
  OffsetFreeFilterOptions options_;
  Eigen::VectorXd eta_, delta_eta_, e_pri_;
};

}  // namespace srmpc::rnmpc
