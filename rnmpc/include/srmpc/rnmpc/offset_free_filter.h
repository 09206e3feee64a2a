// The offset-free error filter of the paper (eqs. DeltaFiltro-EtakPrior, after Plucenio et al.):
// a per-output correction eta that is added to the model's predictions so that the closed loop
// has no steady-state offset. With omega = 0 and K = 1 (the paper's and docs/scenarios.md's choice)
// eta[k] equals the latest one-step prediction error y_m[k] - y_model[k|k-1]: an integrating
// output-disturbance correction.
//
// The alternative, `offset_filter: kalman`, is a steady-state Kalman filter on an output-
// disturbance model, per output i and model:
//   d[k] = d[k-1] + w[k],  w ~ N(0, sigma_w_i^2)    (the unmodelled part: a random walk)
//   y_m[k] = m[k] + d[k] + v[k],  v ~ N(0, sigma_v_i^2)  (m: the model's one-step prediction)
// with the stationary gain L_i = P / (P + R), P = (Q + sqrt(Q^2 + 4 Q R)) / 2 the a priori
// variance that solves the scalar Riccati equation (Q = sigma_w^2, R = sigma_v^2). The update is
// d[k] = d[k-1] + L (y_m[k] - m[k] - d[k-1]), and the model's output history receives the
// filtered output m[k] + d[k] instead of the raw measurement, so noise enters the predictions
// once and attenuated (the paper's filter passes it in twice: through the history and through
// eta). sigma_v = 0 gives L = 1 and exactly the paper's filter (eta = y_m - m, history = y_m).
#pragma once

#include <array>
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

// Which correction the controllers use (ControllerTuning::offset_filter).
enum class OffsetFilterKind {
  kPaper,   // "paper": the filter above with omega, K (the paper's dead-beat by default)
  kKalman,  // "kalman": the steady-state Kalman filter on the output-disturbance model
};
const char* ToString(OffsetFilterKind kind);  // "paper", "kalman"
// "paper" / "kalman" -> *out; false (and *out untouched) for anything else.
bool Parse(const std::string& text, OffsetFilterKind* out);

struct KalmanFilterOptions {
  // Measurement noise standard deviation per output (H [m], q_c [m3/h]), finite, >= 0. The
  // defaults are the sensors' noise of docs/scenarios.md (scenario 1n); 0 = a noise-free sensor.
  std::array<double, 2> sigma_v = {0.3, 0.02};
  // Standard deviation of the disturbance's change per sample (H [m], q_c [m3/h]), finite, > 0.
  // The defaults are what `srmpc calibrate` estimated for the shipped models (400 perturbed-plant
  // episodes, seed 1001: the dead-beat filter's prior errors without noise; docs/robustness.md).
  std::array<double, 2> sigma_w = {0.28, 0.0056};
  bool IsValid(std::string* error) const;
};

// The stationary Kalman gain of the scalar random-walk-plus-noise model above (Q = sigma_w^2 > 0,
// R = sigma_v^2 >= 0): in (0, 1], 1 when R = 0.
double StationaryKalmanGain(double sigma_w, double sigma_v);

class OffsetFreeFilter {
 public:
  // Throws srmpc::Error for invalid options.
  explicit OffsetFreeFilter(int num_outputs, const OffsetFreeFilterOptions& options = {});
  // The Kalman form (two outputs): the same recursion with omega = 0 and one stationary gain
  // per output. Throws srmpc::Error for invalid options.
  explicit OffsetFreeFilter(const KalmanFilterOptions& options);

  // One sample: y_measured is the plant's y_m[k], y_model the model's one-step prediction
  // y_rm[k|k-1] (without the correction). Updates and returns eta[k].
  const Eigen::VectorXd& Update(const Eigen::VectorXd& y_measured, const Eigen::VectorXd& y_model);

  // The correction e_j added to the nominal predictions in the cost.
  const Eigen::VectorXd& correction() const { return eta_; }
  // The a priori error of the last update: y_m[k] - (y_model[k|k-1] + eta[k-1]).
  const Eigen::VectorXd& prior_error() const { return e_pri_; }
  // The output estimate y_model + eta of the last update. With the Kalman form it is what the
  // model's history should hold (history_estimate() true); the paper's form keeps the raw
  // measurement there.
  const Eigen::VectorXd& output_estimate() const { return y_hat_; }
  bool history_estimate() const { return kalman_; }
  // The gain applied to the prior error, per output.
  const Eigen::VectorXd& gain() const { return gain_; }
  void Reset();

 private:
  OffsetFreeFilterOptions options_;
  bool kalman_ = false;
  Eigen::VectorXd gain_;  // K per output (the paper's K, or the stationary Kalman gains)
  Eigen::VectorXd eta_, delta_eta_, e_pri_, y_hat_;
};

}  // namespace srmpc::rnmpc
