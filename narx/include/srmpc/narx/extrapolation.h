// How a zone model behaves where the multi-zone controller uses it: everywhere.
//
// RNMPC_MZ evaluates every zone model of its ensemble as a constraint model over the whole
// predicted trajectory, wherever the plant is, and the scheduled nominal zone model as the cost
// model; a zone model fitted on its own zone's box is therefore also used outside it. The
// in-zone errors (ValidateModel) do not see that. This file measures it and ranks the members of
// a zone front by it (docs/narx.md, "Extrapolation criterion"):
//
//  * HorizonPredictionError: the mean squared error of `horizon`-step predictions (the
//    controller's prediction horizon Np = 8 by default) started at every row of a data set's
//    split, the model's own predictions fed back as its output lags and the inputs from the
//    data (sr::FreeRunMse, the engine's multi-step loss), on ANY data set of the same outputs:
//    the regressors are converted to physical units with the data set's scaler and into the
//    model's scaling with the model's, so a zone model can be run on the whole-envelope
//    (single-zone campaign) data. The MSE is reported on the data set's z-score.
//  * SelectExtrapolatingMember: the rule that picks a member from per-member in-zone and
//    whole-envelope figures.
#pragma once

#include <string>
#include <vector>

#include "srmpc/narx/dataset_io.h"
#include "srmpc/narx/model.h"

namespace srmpc::narx {

struct HorizonErrorOptions {
  // Steps of each prediction: the controllers' prediction horizon Np (docs/rnmpc.md).
  int horizon = 8;
  // "validation" (default: choosing a member must not look at the test split) or "test".
  std::string split = "validation";
  bool IsValid(std::string* error) const;
};

enum class HorizonErrorStatus { kNotRun, kSuccess, kNonFinite };
const char* ToString(HorizonErrorStatus status);

struct HorizonErrorSummary {
  HorizonErrorStatus status = HorizonErrorStatus::kNotRun;
  std::string message = "HorizonPredictionError was not called";
  int horizon = 0;
  long starts = 0;   // predictions started (rows - horizon + 1)
  double mse = 0;    // mean over starts and steps of ((yhat - y) / s_y)^2, s_y the data set's scale
  double rmse = 0;   // the same in physical units of the output
  double nrmse = 0;  // 100 * rmse / (max y - min y) over the split [%]
  double range = 0;  // max y - min y, physical

  bool IsSolutionUsable() const { return status == HorizonErrorStatus::kSuccess; }
  // One line for logs: status, message and the main counts.
  std::string BriefReport() const;
};

// Throws srmpc::Error (naming the data set's files) for a split that is not chronological or
// too short for one prediction, a regressor column the data set lacks, or a target column that
// is not the model's output. Non-finite predictions give kNonFinite with infinite errors.
HorizonErrorSummary HorizonPredictionError(const NarxModel& model, const LoadedDataset& data,
                                           const HorizonErrorOptions& options = {});

// One member of a zone front, as the rule sees it.
struct ZoneMemberFigures {
  int complexity = 0;
  double in_zone_loss = 0;            // one-step MSE on the zone's validation split
  double in_zone_free_run_nrmse = 0;  // free-run NRMSE on the zone's validation split [%]
  double envelope_error = 0;          // HorizonPredictionError(...).mse on the whole-envelope data
};

// The figures of one member: its one-step MSE and free-run NRMSE on the zone data set's
// validation split (ValidateModel) and its HorizonPredictionError on the envelope data set's
// validation split. `envelope_nrmse` (optional) receives that error's NRMSE [%].
ZoneMemberFigures MeasureZoneMember(const NarxModel& model, const LoadedDataset& zone,
                                    const LoadedDataset& envelope, int horizon,
                                    double* envelope_nrmse = nullptr);

struct ExtrapolationRule {
  // Members whose in-zone loss is within this factor of the lowest in-zone loss are eligible
  // (wider than the identification's 1.5: a few times the lowest in-zone error is still far
  // below the accuracy targets, while the extrapolation differs by orders of magnitude).
  double loss_window = 3.0;
  // ... and whose in-zone free run stays within this NRMSE [%] (the identification's bar).
  double max_free_run_nrmse = 5.0;
  // Eligible members whose envelope_error is within (1 + this) x the lowest count as equally
  // good there; of those the rule takes the lowest complexity.
  double envelope_tie_tolerance = 0.05;
  bool IsValid(std::string* error) const;
};

// Eligible: in_zone_loss <= loss_window x the lowest finite in_zone_loss of all members,
// in_zone_free_run_nrmse <= max_free_run_nrmse, and every figure finite. Of the eligible members
// whose envelope_error is within (1 + envelope_tie_tolerance) x the lowest eligible one, the rule
// returns the index of the lowest complexity (then the lower in-zone loss, then the first);
// -1 when no member is eligible. Throws srmpc::Error for an invalid rule.
int SelectExtrapolatingMember(const std::vector<ZoneMemberFigures>& members,
                              const ExtrapolationRule& rule = {});

}  // namespace srmpc::narx
