#include "srmpc/rnmpc/sr_predictor.h"

#include <limits>
#include <utility>

#include "srmpc/common/error.h"

namespace srmpc::rnmpc {

SrPredictor::SrPredictor(narx::NarxPredictor pair, std::string name)
    : pair_(std::move(pair)),
      name_(std::move(name)),
      u_(kNumInputs),
      y_(kNumOutputs),
      y_pred_(kNumOutputs) {
  const std::vector<std::string> outputs = {"H", "qc"}, inputs = {"f", "zc"};
  if (pair_.output_names() != outputs || pair_.input_names() != inputs) {
    throw Error("SR predictor '" + name_ +
                "': the model pair must predict outputs (H, qc) from inputs (f, zc)");
  }
}

void SrPredictor::Reset(const esp::Inputs& u, const Eigen::Vector2d& y) {
  u_ << u.f_Hz, u.zc;
  y_ = y;
  pair_.ResetSteady(u_, y_);
}

Eigen::Vector2d SrPredictor::Advance(const esp::Inputs& applied, const Eigen::Vector2d& measured) {
  u_ << applied.f_Hz, applied.zc;
  Eigen::Vector2d prediction = measured;  // a model that cannot be evaluated predicts no change
  if (pair_.PredictOneStep(u_, &y_pred_)) prediction = y_pred_;
  y_ = measured;
  pair_.Push(u_, y_);
  return prediction;
}

void SrPredictor::ReplaceLatestOutput(const Eigen::Vector2d& estimate) {
  y_ = estimate;
  pair_.ReplaceLatestOutput(y_);
}

bool SrPredictor::Predict(const Eigen::MatrixXd& U, Prediction* out, bool with_derivatives) {
  return pair_.Predict(U, &out->Y, with_derivatives ? &out->dYdU : nullptr);
}

}  // namespace srmpc::rnmpc
