// NarxPredictor: recursive multi-step prediction with forward-mode sensitivities.
//
// For output o at horizon step j (y(k+j+1)) every regressor is either a known value (measured
// history, or an input of the past) or a quantity of the horizon: a future input U(m, i) with
// m = j - lag, or an earlier prediction Y(m - 1, var) with m = j + 1 - lag >= 1. The chain rule
// then gives row (j, o) of dY/dU as the model's gradient times those rows/unit vectors:
//   dY(j,o)/dU = sum_inputs g_r e_(m, i) + sum_outputs g_r dY(m - 1, var)/dU,
// which is exact (no finite differences) and only reads rows computed earlier in the horizon.
#include "srmpc/narx/predictor.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "srmpc/common/error.h"

namespace srmpc::narx {
namespace {

int IndexOf(const std::vector<std::string>& names, const std::string& name) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

}  // namespace

NarxPredictor::NarxPredictor(std::vector<NarxModel> models, std::vector<std::string> output_names,
                             std::vector<std::string> input_names)
    : models_(std::move(models)),
      output_names_(std::move(output_names)),
      input_names_(std::move(input_names)) {
  if (models_.empty()) throw Error("NarxPredictor: no models");
  if (models_.size() != output_names_.size()) {
    throw Error("NarxPredictor: " + std::to_string(models_.size()) + " models for " +
                std::to_string(output_names_.size()) + " output names");
  }
  if (input_names_.empty()) throw Error("NarxPredictor: no inputs");
  output_history_ = 1;
  input_history_ = 1;
  for (std::size_t o = 0; o < models_.size(); ++o) {
    const NarxModel& m = models_[o];
    if (m.output() != output_names_[o]) {
      throw Error("NarxPredictor: model " + m.source() + " predicts '" + m.output() +
                  "', but output " + std::to_string(o) + " is '" + output_names_[o] + "'");
    }
    std::vector<Ref> refs;
    for (const NarxRegressor& r : m.regressors()) {
      const int var =
          r.is_output ? IndexOf(output_names_, r.variable) : IndexOf(input_names_, r.variable);
      if (var < 0) {
        throw Error("NarxPredictor: model " + m.source() + ": regressor '" + r.name + "' names " +
                    (r.is_output ? "output" : "input") + " '" + r.variable +
                    "', which is not one of the predictor's " +
                    (r.is_output ? "outputs" : "inputs"));
      }
      refs.push_back({r.is_output, var, r.lag});
      if (r.is_output) {
        output_history_ = std::max(output_history_, r.lag);
      } else {
        input_history_ = std::max(input_history_, r.lag);
      }
    }
    refs_.push_back(std::move(refs));
  }
  y_hist_ = Eigen::MatrixXd::Zero(output_history_, num_outputs());
  u_hist_ = Eigen::MatrixXd::Zero(input_history_, num_inputs());
  int max_regressors = 0;
  for (const NarxModel& m : models_) max_regressors = std::max(max_regressors, m.num_regressors());
  x_.assign(std::max(1, max_regressors), 0.0);
  grad_.assign(std::max(1, max_regressors), 0.0);
}

void NarxPredictor::Reserve(int Np) {
  // The regressor buffers are sized by the constructor and the model evaluations use stack
  // arrays; Y and dY/dU belong to the caller and are resized only when their shape changes.
  // So nothing depends on Np: the function is kept so that callers can state their horizon.
  (void)Np;
}

void NarxPredictor::ResetSteady(const Eigen::VectorXd& u, const Eigen::VectorXd& y) {
  if (u.size() != num_inputs() || y.size() != num_outputs()) {
    throw Error("NarxPredictor::ResetSteady: expected " + std::to_string(num_inputs()) +
                " inputs and " + std::to_string(num_outputs()) + " outputs");
  }
  for (int l = 0; l < output_history_; ++l) y_hist_.row(l) = y.transpose();
  for (int l = 0; l < input_history_; ++l) u_hist_.row(l) = u.transpose();
}

void NarxPredictor::SetHistory(const Eigen::MatrixXd& y_past, const Eigen::MatrixXd& u_past) {
  if (y_past.rows() != output_history_ || y_past.cols() != num_outputs() ||
      u_past.rows() != input_history_ || u_past.cols() != num_inputs()) {
    throw Error("NarxPredictor::SetHistory: expected " + std::to_string(output_history_) + " x " +
                std::to_string(num_outputs()) + " past outputs and " +
                std::to_string(input_history_) + " x " + std::to_string(num_inputs()) +
                " past inputs");
  }
  y_hist_ = y_past;
  u_hist_ = u_past;
}

void NarxPredictor::Push(const Eigen::VectorXd& applied, const Eigen::VectorXd& measured) {
  // Shift down (oldest row falls off), newest at row 0. Row by row from the bottom so the
  // block copy never aliases.
  for (int l = output_history_ - 1; l > 0; --l) y_hist_.row(l) = y_hist_.row(l - 1);
  for (int l = input_history_ - 1; l > 0; --l) u_hist_.row(l) = u_hist_.row(l - 1);
  y_hist_.row(0) = measured.transpose();
  u_hist_.row(0) = applied.transpose();
}

void NarxPredictor::ReplaceLatestOutput(const Eigen::VectorXd& y) {
  if (y.size() != num_outputs()) {
    throw Error("NarxPredictor::ReplaceLatestOutput: expected " + std::to_string(num_outputs()) +
                " outputs");
  }
  if (output_history_ > 0) y_hist_.row(0) = y.transpose();
}

bool NarxPredictor::PredictOneStep(const Eigen::VectorXd& u, Eigen::VectorXd* y) const {
  if (y->size() != num_outputs()) y->resize(num_outputs());
  bool ok = true;
  // x_ is scratch owned by the predictor; a const call must not share it, so use the stack.
  std::array<double, kMaxRegressors> x;
  for (int o = 0; o < num_outputs(); ++o) {
    const auto& refs = refs_[o];
    for (std::size_t r = 0; r < refs.size(); ++r) {
      const Ref& ref = refs[r];
      // j = 0: outputs y(k+1-lag) = y_hist_(lag-1); inputs u(k-lag) = U(0) for lag 0.
      x[r] = ref.is_output ? y_hist_(ref.lag - 1, ref.var)
                           : (ref.lag == 0 ? u(ref.var) : u_hist_(ref.lag - 1, ref.var));
    }
    (*y)(o) = models_[o].Evaluate(x.data());
    ok = ok && std::isfinite((*y)(o));
  }
  return ok;
}

bool NarxPredictor::Predict(const Eigen::MatrixXd& U, Eigen::MatrixXd* Y, Eigen::MatrixXd* dYdU) {
  const int Np = static_cast<int>(U.rows());
  const int no = num_outputs(), ni = num_inputs();
  if (U.cols() != ni) {
    throw Error("NarxPredictor::Predict: U has " + std::to_string(U.cols()) +
                " columns, expected " + std::to_string(ni));
  }
  if (Y->rows() != Np || Y->cols() != no) Y->resize(Np, no);
  if (dYdU) {
    if (dYdU->rows() != Np * no || dYdU->cols() != Np * ni) dYdU->resize(Np * no, Np * ni);
    dYdU->setZero();
  }
  bool ok = true;
  double* x = x_.data();
  double* g = grad_.data();
  for (int j = 0; j < Np; ++j) {
    for (int o = 0; o < no; ++o) {
      const auto& refs = refs_[o];
      const int nr = static_cast<int>(refs.size());
      for (int r = 0; r < nr; ++r) {
        const Ref& ref = refs[r];
        if (ref.is_output) {
          const int m = j + 1 - ref.lag;  // y(k+m); m >= 1 is a prediction Y(m-1)
          x[r] = m >= 1 ? (*Y)(m - 1, ref.var) : y_hist_(-m, ref.var);
        } else {
          const int m = j - ref.lag;  // u(k+m); m >= 0 is a decision U(m)
          x[r] = m >= 0 ? U(m, ref.var) : u_hist_(-m - 1, ref.var);
        }
      }
      const NarxModel& model = models_[o];
      if (!dYdU) {
        const double v = model.Evaluate(x);
        (*Y)(j, o) = v;
        ok = ok && std::isfinite(v);
        continue;
      }
      const double v = model.ValueAndGradient(x, g);
      (*Y)(j, o) = v;
      ok = ok && std::isfinite(v);
      const int row = j * no + o;
      for (int r = 0; r < nr; ++r) {
        const Ref& ref = refs[r];
        if (ref.is_output) {
          const int m = j + 1 - ref.lag;
          if (m < 1) continue;
          const int src = (m - 1) * no + ref.var;
          const int src_live = m * ni;  // row src depends on inputs 0..m-1 only
          for (int c = 0; c < src_live; ++c) (*dYdU)(row, c) += g[r] * (*dYdU)(src, c);
        } else {
          const int m = j - ref.lag;
          if (m < 0) continue;
          (*dYdU)(row, m * ni + ref.var) += g[r];
        }
      }
    }
  }
  return ok;
}

}  // namespace srmpc::narx
