// What the controller needs from a model of the plant: predictions of the controlled outputs
// (H [m], q_c [m3/h]) over the horizon for a sequence of future inputs, with their derivatives.
// The mechanistic model (NMPC_MM) and the symbolic-regression NARX pairs (NMPC_SRM, RNMPC_*)
// implement the same interface, so the multi-model problem treats them alike.
#pragma once

#include <string>

#include <Eigen/Core>

#include "srmpc/esp_model/model.h"

namespace srmpc::rnmpc {

inline constexpr int kNumOutputs = 2;  // H [m], q_c [m3/h]
inline constexpr int kNumInputs = 2;   // f [Hz], Zc [-]

struct Prediction {
  // Y(j, :) = predicted outputs at sample k + j + 1, j = 0..Np-1, produced by the input U(j, :)
  // held over [t_{k+j}, t_{k+j+1}).
  Eigen::MatrixXd Y;
  // dY/dU with Y and U flattened row by row (index 2 j + output, 2 i + input): block (j, i) is
  // d y_{k+j+1} / d u_{k+i}, zero for i > j (causality).
  Eigen::MatrixXd dYdU;
};

class Predictor {
 public:
  virtual ~Predictor() = default;
  virtual std::string name() const = 0;

  // Starts the predictor at a steady operating point (inputs u held, outputs y measured).
  virtual void Reset(const esp::Inputs& u, const Eigen::Vector2d& y) = 0;
  // One sample later: `applied` acted over the last interval and `measured` is the new output
  // measurement. Returns the model's own prediction of that measurement made before seeing it
  // (y_model[k|k-1], without any offset correction), for the offset-free filter.
  virtual Eigen::Vector2d Advance(const esp::Inputs& applied, const Eigen::Vector2d& measured) = 0;
  // Replaces the output the last Advance stored in the model's history by an estimate (the
  // Kalman disturbance estimator's filtered output). A model without an output history (the
  // mechanistic one) ignores it.
  virtual void ReplaceLatestOutput(const Eigen::Vector2d& /*estimate*/) {}
  // Predicts Np = U.rows() samples ahead for the input sequence U (Np x 2, absolute inputs),
  // with dY/dU when `with_derivatives` (line-search trials skip them). Returns false (and
  // leaves *out unspecified) if the model cannot be evaluated there.
  virtual bool Predict(const Eigen::MatrixXd& U, Prediction* out, bool with_derivatives = true) = 0;
};

}  // namespace srmpc::rnmpc
