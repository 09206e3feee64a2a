// The recursive multi-step NARX predictor: a set of models, one per output (the pair H, q_c for
// the ESP), run over a horizon for a given input sequence, feeding back its own predictions as
// the output lags, with the exact sensitivities dY/dU of the predicted outputs to the inputs.
//
// Timing (the dataset convention of narx_builder.h): at sample k the predictor holds the
// measured outputs y(k), y(k-1), ... and the inputs applied over the past intervals
// u(k-1), u(k-2), ... (u(i) = the input held over [t_i, t_{i+1})). Predict(U) takes the future
// inputs U(j, :) = u(k+j), j = 0..Np-1, and returns Y(j, :) = y(k+j+1). For the model of
// y(t) with t = k+j+1, regressor "<u>_t<l>" is u(k+j-l) and "<y>_t<l>" is y(k+j+1-l).
//
// No heap allocation per call: the regressor buffers are sized by the constructor, the models
// evaluate on the stack, and Y / dYdU (the caller's) are resized only when their shape changes.
// Predict writes the predictor's scratch buffers: use one predictor per thread.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "srmpc/narx/model.h"

namespace srmpc::narx {

class NarxPredictor {
 public:
  // `models[i]` predicts output `output_names[i]`; `input_names` are the inputs in the column
  // order of U ("f", "zc"). Every regressor of every model must name one of the outputs or
  // inputs. Throws srmpc::Error naming the model and the regressor otherwise.
  NarxPredictor(std::vector<NarxModel> models, std::vector<std::string> output_names,
                std::vector<std::string> input_names);

  int num_outputs() const { return static_cast<int>(models_.size()); }
  int num_inputs() const { return static_cast<int>(input_names_.size()); }
  const std::vector<NarxModel>& models() const { return models_; }
  const std::vector<std::string>& output_names() const { return output_names_; }
  const std::vector<std::string>& input_names() const { return input_names_; }
  // Number of past outputs / inputs the models need (the longest lags).
  int output_history() const { return output_history_; }
  int input_history() const { return input_history_; }

  // Kept for callers that state their horizon; no buffer depends on Np (see the file comment).
  void Reserve(int Np);

  // Fills the whole history with one steady operating point.
  void ResetSteady(const Eigen::VectorXd& u, const Eigen::VectorXd& y);
  // Sets the whole history at once: y_past(l, o) = y(k-l) for l < output_history(),
  // u_past(l, i) = u(k-1-l) for l < input_history() (e.g. from one row of a data set).
  void SetHistory(const Eigen::MatrixXd& y_past, const Eigen::MatrixXd& u_past);
  // Shifts the history by one sample: `applied` acted over [t_k, t_{k+1}), `measured` = y(k+1).
  void Push(const Eigen::VectorXd& applied, const Eigen::VectorXd& measured);
  // Overwrites the newest output of the history (y(k+1) of the last Push), e.g. by a filtered
  // estimate of it.
  void ReplaceLatestOutput(const Eigen::VectorXd& y);

  // One-step prediction of the next output for the input `u` (no state change).
  // Returns false when a model evaluates to a non-finite value.
  bool PredictOneStep(const Eigen::VectorXd& u, Eigen::VectorXd* y) const;

  // Y (Np x num_outputs) for U (Np x num_inputs). When dYdU is not null it receives the
  // (Np*num_outputs) x (Np*num_inputs) matrix, flattened row by row as rnmpc::Prediction
  // (row 2j + output, column 2i + input for two of each), lower block-triangular.
  // Returns false when a model evaluates to a non-finite value somewhere on the horizon.
  bool Predict(const Eigen::MatrixXd& U, Eigen::MatrixXd* Y, Eigen::MatrixXd* dYdU);

 private:
  std::vector<NarxModel> models_;
  std::vector<std::string> output_names_, input_names_;
  int output_history_ = 1, input_history_ = 1;
  // History, most recent first: y_hist_(l, o) = y(k-l), u_hist_(l, i) = u(k-1-l).
  Eigen::MatrixXd y_hist_, u_hist_;
  // Per model: for each regressor, (is_output, variable index, lag).
  struct Ref {
    bool is_output;
    int var;
    int lag;
  };
  std::vector<std::vector<Ref>> refs_;
  // Work buffers: one regressor vector and its gradient (sized for the largest model).
  std::vector<double> x_, grad_;
};

}  // namespace srmpc::narx
