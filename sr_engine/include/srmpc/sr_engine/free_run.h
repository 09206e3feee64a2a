// Multi-step (free-run) loss of NARX models (option loss_horizon, docs/sr_engine.md).
//
// A NARX row predicts y(t) from lagged outputs y(t-1), y(t-2), ... (features "<y>_t1",
// "<y>_t2", ... for the target "<y>_t0") and inputs. The k-step loss of a model started at row r
// runs it k steps on consecutive rows r, r+1, ..., r+k-1, feeding back its own predictions as the
// lagged outputs (the inputs, and lags that reach back before r, come from the data), and
// averages the squared errors of all steps. Rows must be consecutive samples of one series (the
// chronological split of a time series).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "srmpc/sr_engine/expression.h"
#include "srmpc/sr_engine/interpreter.h"

namespace srmpc::sr {

// Feature indices of the lagged target: for the target "<y>_t0", result[j] = index of the feature
// "<y>_t<j+1>", for j = 0, 1, ... up to the first lag that is missing. Empty when the target does
// not end in "_t0" or there is no "<y>_t1".
std::vector<int> NarxFeedbackFeatures(const std::vector<std::string>& features,
                                      const std::string& target);

struct FreeRunScratch {
  BatchScratch<double> batch;
  std::vector<double> xs;     // features x runs, the inputs of one step
  std::vector<double> preds;  // horizon x runs
};

// Mean over runs and steps of (prediction - y)^2 for `horizon`-step free runs started at the rows
// `starts[0..nstarts)` (each start r needs r + horizon <= x.rows), or at every row r in
// [0, x.rows - horizon] when starts is null. lags[j] = the feature holding y(t-1-j). +infinity
// when a prediction is non-finite. horizon = 1 is the one-step MSE (MeanSquaredError).
double FreeRunMse(const Expression& e, const DataView& x, const double* y,
                  const std::vector<int>& lags, int horizon, const std::int64_t* starts,
                  std::int64_t nstarts, FreeRunScratch* s);

}  // namespace srmpc::sr
