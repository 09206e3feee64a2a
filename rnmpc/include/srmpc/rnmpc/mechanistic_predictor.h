// The predictor of NMPC_MM: the mechanistic ESP model of docs/plant.md, run as an internal model in
// parallel with the plant (driven by the measured applied inputs, nominal disturbances), with
// exact discrete-time derivatives from CVODES forward sensitivities:
//   d y_{j+1}/d u_i = C_{j+1} A_j ... A_{i+1} B_i  (+ D_{j+1} for i = j),
// where A = d x(T)/d x(0), B = d x(T)/d u over one interval and C, D the output Jacobians.
#pragma once

#include <vector>

#include "srmpc/esp_model/simulator.h"
#include "srmpc/rnmpc/predictor.h"

namespace srmpc::rnmpc {

class MechanisticPredictor : public Predictor {
 public:
  MechanisticPredictor(const esp::Model& model, const esp::SimulatorOptions& options = {},
                       double sample_time_s = 30.0,
                       const esp::Disturbances& assumed = esp::Disturbances());

  std::string name() const override { return "mechanistic"; }
  // Starts at the steady state of u (y is not needed: the model's own steady state is used).
  void Reset(const esp::Inputs& u, const Eigen::Vector2d& y) override;
  Eigen::Vector2d Advance(const esp::Inputs& applied, const Eigen::Vector2d& measured) override;
  bool Predict(const Eigen::MatrixXd& U, Prediction* out, bool with_derivatives = true) override;

  const esp::State& state() const { return x_; }

 private:
  esp::Model model_;
  esp::Simulator sim_;
  double ts_;
  esp::Disturbances d_;
  esp::State x_ = esp::State::Zero();
  // Per-step sensitivities of the last Predict (kept to avoid reallocating).
  std::vector<esp::StepSensitivity> steps_;
  std::vector<esp::State> states_;
};

}  // namespace srmpc::rnmpc
