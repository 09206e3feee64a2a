// The predictor of the symbolic-regression controllers (NMPC_SRM, RNMPC_SZ, RNMPC_MZ): a NARX
// model pair (H, q_c) from Pareto fronts, run recursively over the horizon by
// narx::NarxPredictor with exact dY/dU. It is driven by the MEASURED outputs and the applied
// inputs (series-parallel / one-step-ahead form, as the models were identified), so its lags
// are realigned with the plant at every sample; the offset-free filter removes what is left.
#pragma once

#include <string>

#include <Eigen/Core>

#include "srmpc/narx/predictor.h"
#include "srmpc/rnmpc/predictor.h"

namespace srmpc::rnmpc {

class SrPredictor : public Predictor {
 public:
  // `pair` must predict the outputs ("H", "qc") from the inputs ("f", "zc"), in that order.
  // Throws srmpc::Error otherwise.
  SrPredictor(narx::NarxPredictor pair, std::string name);

  std::string name() const override { return name_; }
  void Reset(const esp::Inputs& u, const Eigen::Vector2d& y) override;
  Eigen::Vector2d Advance(const esp::Inputs& applied, const Eigen::Vector2d& measured) override;
  void ReplaceLatestOutput(const Eigen::Vector2d& estimate) override;
  bool Predict(const Eigen::MatrixXd& U, Prediction* out, bool with_derivatives = true) override;

  const narx::NarxPredictor& pair() const { return pair_; }

 private:
  narx::NarxPredictor pair_;
  std::string name_;
  Eigen::VectorXd u_, y_, y_pred_;  // kept to avoid allocating in Advance
};

}  // namespace srmpc::rnmpc
