// The paper's three-step validation protocol of a NARX model on a data set's test split
// (section "Implementation of the control strategy"):
//   (1) test-set MSE and MAE of the model on the test rows (measured regressors);
//   (2) one-step-ahead prediction with the measured regressors realigned at each sample, run
//       through NarxPredictor exactly as the controller does (PredictOneStep, then Push of the
//       applied input and the measurement) — for consecutive rows it equals (1);
//   (3) free-run simulation over the whole test segment: the model's own predictions are fed
//       back as its output lags, the inputs come from the data.
// Errors are computed on z-scored data (the dataset's scaler), as in the paper:
//   MSE = mean(((yhat - y) / s_y)^2), MAE = mean(|yhat - y| / s_y),
// and the free-run NRMSE in percent of the measured range over the test rows:
//   NRMSE = 100 * sqrt(mean((yhat_free - y)^2)) / (max(y) - min(y))   (scale-free).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "srmpc/narx/dataset_io.h"
#include "srmpc/narx/model.h"

namespace srmpc::narx {

// The split a validation runs on: "test" or "validation" (else false, with the message).
bool IsValidSplit(const std::string& split, std::string* error);

struct ValidationOptions {
  // Which split to run on: "test" (the protocol) or "validation".
  std::string split = "test";
  bool IsValid(std::string* error) const;
};

enum class ValidationStatus {
  kNotRun,
  kSuccess,
  kNonFinite,  // the model is not finite on some measured row (MSEs are +inf)
  kDiverged,   // the free run became non-finite (NRMSE is +inf); steps (1)-(2) are valid
};
const char* ToString(ValidationStatus status);

struct ValidationRow {
  long t = 0;           // sample index of the series (first_target_sample + row offset)
  double measured = 0;  // physical units
  double one_step = 0;  // step (2), physical
  double free_run = 0;  // step (3), physical (NaN after a divergence)
};

struct ValidationSummary {
  ValidationStatus status = ValidationStatus::kNotRun;
  std::string message = "ValidateModel was not called";
  std::string split;
  int rows = 0;
  long first_sample = 0;
  double test_mse = 0, test_mae = 0;          // (1), z-scored
  double one_step_mse = 0, one_step_mae = 0;  // (2), z-scored
  // "predictor" (NarxPredictor, as the controller) or "model" (a model with regressors of
  // another output, which a single-output predictor cannot feed: evaluated on measured rows).
  std::string one_step_method;
  double free_run_mse = 0, free_run_mae = 0;  // (3), z-scored
  double free_run_rmse = 0;                   // (3), physical units of the output
  double free_run_nrmse = 0;                  // (3), percent of measured_range
  double measured_range = 0;                  // max - min of the measured output, physical
  int diverged_at_row = -1;
  std::vector<ValidationRow> series;

  // All three steps are finite (kDiverged keeps steps (1)-(2) but is not usable as a whole).
  bool IsSolutionUsable() const { return status == ValidationStatus::kSuccess; }
  // One line for logs: status, message and the main counts.
  std::string BriefReport() const;
};

// Runs the protocol. Throws srmpc::Error (naming the data set's files) when the split is not
// chronological, the split is empty, or a regressor column is missing.
ValidationSummary ValidateModel(const NarxModel& model, const LoadedDataset& data,
                                const ValidationOptions& options = {});

// validation.json (schema "srmpc.validation" v1; non-finite numbers as null) and
// validation.csv (t,measured,one_step,free_run).
nlohmann::json ValidationJson(const ValidationSummary& summary, const NarxModel& model);
std::string ValidationCsv(const ValidationSummary& summary);

}  // namespace srmpc::narx
