// Constant fitting: Levenberg-Marquardt on the residuals prediction - y, with the Jacobian
// with respect to the constants computed by forward-mode Jets through the batched interpreter.
//
// * FitConstants: ceres::TinySolver (small dense problem, no ceres::Problem) — used on
//   individuals during the search (optimize_probability) with a few iterations and restarts.
// * RefitConstants: a full ceres::Problem with many iterations — used on the final front.
// Non-finite predictions are a failed evaluation (the step is rejected), never a number.
#pragma once

#include <string>

#include "srmpc/common/random.h"
#include "srmpc/sr_engine/expression.h"
#include "srmpc/sr_engine/interpreter.h"

namespace srmpc::sr {

// Options of FitConstants (the search's quick fits).
struct ConstantFitOptions {
  int max_iterations = 8;  // LM iterations per start (PySR optimizer_iterations), >= 1
  int restarts = 2;        // extra starts from constants * (1 + 0.5 N(0,1)) (optimizer_nrestarts)
  // Stop when the relative step is below this (TinySolver parameter_tolerance), >= 0.
  double parameter_tolerance = 1e-12;
  // >= 0: only constants [0, num_fitted) are fitted, the others stay fixed (template expansions
  // with shared constants, template.h); -1 (the default): all of them. >= -1.
  int num_fitted = -1;

  bool IsValid(std::string* error) const;
};

// Options of RefitConstants (the full ceres::Problem refit of the final front).
struct ConstantRefitOptions {
  int max_iterations = 100;  // LM iterations (ceres max_num_iterations), >= 1
  double max_seconds = 0;    // > 0 bounds the solver's wall time; 0 (the default) = no bound
  int num_fitted = -1;       // as ConstantFitOptions::num_fitted, >= -1

  bool IsValid(std::string* error) const;
};

enum class FitStatus {
  kNotRun,       // the fitter was not called
  kNoConstants,  // nothing to fit; constants unchanged
  kImproved,     // constants replaced by better ones
  kNotImproved,  // no start improved the loss; constants unchanged
  kFailed,       // the initial constants give a non-finite prediction and no start recovered
};

// "not_run", "no_constants", "improved", "not_improved", "failed".
const char* ToString(FitStatus status);

struct FitSummary {
  FitStatus status = FitStatus::kNotRun;
  std::string message = "FitConstants was not called.";
  int iterations = 0;        // LM iterations over all starts
  int evaluations = 0;       // residual/Jacobian evaluations over all starts
  double initial_loss = -1;  // mean squared error before
  double final_loss = -1;    // mean squared error after (of the returned constants)

  // The expression holds finite-loss constants (fitted or kept).
  bool IsSolutionUsable() const {
    return status == FitStatus::kNoConstants || status == FitStatus::kImproved ||
           status == FitStatus::kNotImproved;
  }
  // One line for logs: status, message and the main counts.
  std::string BriefReport() const;
};

// Both entry points take the problem (the rows x and the targets y, x.rows of them), then the
// options, then what they update: e, whose constants are the start and, when the loss improved,
// the result (the status says which). They throw srmpc::Error for invalid options only.

// Fits e->constants on (x, y). `rng` drives the restarts (may be null when restarts == 0).
FitSummary FitConstants(const DataView& x, const double* y, const ConstantFitOptions& options,
                        Rng* rng, Expression* e);

// Full ceres::Problem refit (LM, dense QR) of e->constants on (x, y).
FitSummary RefitConstants(const DataView& x, const double* y, const ConstantRefitOptions& options,
                          Expression* e);

}  // namespace srmpc::sr
