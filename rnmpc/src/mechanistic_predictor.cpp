#include "srmpc/rnmpc/mechanistic_predictor.h"

#include "srmpc/common/error.h"
#include "srmpc/esp_model/steady_state.h"

namespace srmpc::rnmpc {

MechanisticPredictor::MechanisticPredictor(const esp::Model& model,
                                           const esp::SimulatorOptions& options,
                                           double sample_time_s, const esp::Disturbances& assumed)
    : model_(model), sim_(model, options), ts_(sample_time_s), d_(assumed) {}

void MechanisticPredictor::Reset(const esp::Inputs& u, const Eigen::Vector2d&) {
  const esp::SteadyState ss = esp::SolveSteadyState(model_, u, d_);
  if (!ss.IsSolutionUsable())
    throw Error("mechanistic predictor: no steady state at the start: " + ss.message);
  x_ = ss.x;
}

Eigen::Vector2d MechanisticPredictor::Advance(const esp::Inputs& applied, const Eigen::Vector2d&) {
  esp::State x = x_;
  if (sim_.Advance(applied, d_, ts_, &x)) x_ = x;  // on failure keep the last good state
  const esp::Outputs y = model_.Evaluate(x_, applied, d_);
  return Eigen::Vector2d(y.H_m, y.qc_m3h);
}

bool MechanisticPredictor::Predict(const Eigen::MatrixXd& U, Prediction* out,
                                   bool with_derivatives) {
  const int np = static_cast<int>(U.rows());
  out->Y.resize(np, kNumOutputs);
  if (with_derivatives) out->dYdU.setZero(kNumOutputs * np, kNumInputs * np);
  steps_.resize(np);
  states_.resize(np + 1);
  states_[0] = x_;
  for (int j = 0; j < np; ++j) {
    const esp::Inputs u{U(j, 0), U(j, 1)};
    states_[j + 1] = states_[j];
    const bool ok = with_derivatives
                        ? sim_.AdvanceWithSensitivities(u, d_, ts_, &states_[j + 1], &steps_[j])
                        : sim_.Advance(u, d_, ts_, &states_[j + 1]);
    if (!ok) return false;
    const esp::Outputs y = model_.Evaluate(states_[j + 1], u, d_);
    out->Y(j, 0) = y.H_m;
    out->Y(j, 1) = y.qc_m3h;
    if (!with_derivatives) continue;
    const auto C = model_.OutputJacobianState(states_[j + 1], u, d_);
    // Propagate backwards: S = C A_j ... A_{i+1}, block (j, i) = S B_i.
    Eigen::Matrix<double, kNumOutputs, esp::kNumStates> S = C;
    for (int i = j; i >= 0; --i) {
      out->dYdU.block<kNumOutputs, kNumInputs>(kNumOutputs * j, kNumInputs * i) =
          S * steps_[i].dx_du;
      S = S * steps_[i].dx_dx0;
    }
    out->dYdU.block<kNumOutputs, kNumInputs>(kNumOutputs * j, kNumInputs * j) +=
        model_.OutputJacobianInput(states_[j + 1], u, d_);
  }
  return true;
}

}  // namespace srmpc::rnmpc
