// Calibrated envelope back-offs (`srmpc calibrate`, docs/robustness.md "Calibrated back-offs").
//
// A calibration runs the controller on robustness episodes (rnmpc/robustness.h) drawn with their
// own seed, and records at every sample k and every predicted step j = 0..Np-1 the error of the
// constraint-relevant prediction: for each envelope limit c (upthrust, downthrust, H_max)
//   e[k][c][j] = (margin to limit c the controller predicted for sample k + j + 1, the least over
//                 its constraint models, without back-off)
//              - (margin the plant realised at sample k + j + 1)
// (positive: the plant came closer to the limit than predicted). An error counts where it can
// matter: where the predicted margin is below relevant_margin_m (M), or where it exceeds the
// predicted margin (the plant left the band). A limit hundreds of metres away (the downthrust
// line at high flow) has large margin errors that no back-off should follow. With every counted
// error at most b[c][j], a predicted margin p kept >= b[c][j] is realised >= 0: for p < M the
// error is counted and bounded by b <= p; for p >= M an error above p would have been counted,
// so it is at most b <= p too. Samples are correlated, so the
// exchangeable unit is the EPISODE: its score is the worst normalised error,
//   s_i = max(0, max over k, c, j of e_i[k][c][j] / sigma[c][j]),
// where the scale profile sigma[c][j] comes from the first half of the episodes (the mean of
// their per-episode worst errors, floored) and the scores from the second half. Split conformal
// prediction (conformal.h) at risk EPS gives q, and the back-off table b[c][j] = q sigma[c][j].
//
// The guarantee: for a fresh episode exchangeable with the calibration episodes (the same draw
// distribution, the same controller with the same models), with probability >= 1 - EPS every
// prediction error of the episode is at most b[c][j]; then every predicted margin that the
// controller kept at or above b[c][j] is realised as a margin >= 0. What it does not cover: the
// controller run WITH the back-offs changes its trajectories (a distribution shift the guarantee
// does not hold across; the evaluation campaign measures the rate that results); samples where
// the controller could not keep its predicted margins (soft rows gave, fallbacks); draws from
// another distribution (wider parameter boxes).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "srmpc/esp_model/model.h"
#include "srmpc/narx/manifest.h"
#include "srmpc/rnmpc/backoff.h"
#include "srmpc/rnmpc/robustness.h"

namespace srmpc::selection {

struct CalibrationOptions {
  double risk = 0.05;         // EPS, in (0, 1)
  int episodes = 200;         // calibration episodes, >= 4 (two halves)
  std::uint64_t seed = 7001;  // their campaign seed; evaluate on another one
  rnmpc::CampaignConfig config;
  // The controller whose predictions are calibrated ("KIND[:ENTRY]", an SR controller), and
  // RNMPC_MZ's constraint ensemble.
  std::string controller = "RNMPC_MZ";
  std::vector<int> ensemble = {1, 2, 3, 4};
  // The disturbance estimator the calibrated controller runs. "kalman": a first pass over the
  // same episodes with the paper's filter estimates its variances (EstimateKalmanVariances),
  // then the residuals are recorded with the Kalman filter on.
  rnmpc::OffsetFilterKind offset_filter = rnmpc::OffsetFilterKind::kKalman;
  double scale_floor_m = 0.05;  // least sigma[c][j] [m], > 0
  // M above [m], > 0: errors of predictions farther than this from a limit count only when they
  // reach the limit.
  double relevant_margin_m = 10.0;
  // Predicted steps whose errors enter the score, 1..Np. The default 1: in a receding horizon
  // the next sample's margin is decided by the first predicted step alone (the controller
  // re-plans at every sample), so bounding its error keeps every kept row's promise; later
  // steps get the back-off of the last scored step (they keep the first row feasible as the
  // horizon recedes) instead of the open-loop plan's much larger errors.
  int scored_steps = 1;
  int threads = 1;  // worker threads, 0: all cores (the result does not depend on it), >= 0

  bool IsValid(std::string* error) const;
};

// One calibration episode: worst[c][j] = the largest error e[k][c][j] over its samples [m]
// (-infinity where the limit never applied, e.g. H_max on the standard envelope).
struct EpisodeResiduals {
  int episode = 0;
  bool finished = false;
  std::string error;
  std::array<std::vector<double>, rnmpc::kNumEnvelopeLimits> worst;
};

struct Calibration {
  CalibrationOptions options;
  int horizon = 0;  // Np
  std::vector<EpisodeResiduals> episodes;
  int n_scale = 0;                                                   // episodes of the first half
  std::array<std::vector<double>, rnmpc::kNumEnvelopeLimits> scale;  // sigma[c][j] [m]
  std::vector<double> scores;                                        // s_i of the second half
  // The Kalman variances used (estimated from the first pass) when offset_filter is kalman.
  rnmpc::KalmanFilterOptions kalman;
};

// Runs the episodes and computes scale and scores. Deterministic for any thread count. Throws
// srmpc::Error for invalid options or a controller that cannot be built from the manifest.
Calibration Calibrate(const esp::Model& nominal, const narx::ModelsManifest& manifest,
                      const CalibrationOptions& options);

// b[c][j] = q sigma[c][j] with q the conformal quantile of the scores at `risk` (floored at 0).
// Throws srmpc::Error when the scores are too few for the risk (no finite quantile).
rnmpc::BackoffTable BackoffAtRisk(const Calibration& calibration, double risk);

// What the Kalman variances are estimated from, per output.
struct FilterSamples {
  // The dead-beat filter's prior errors in closed loop on noise-free episodes.
  std::array<std::vector<double>, 2> prior_error;
  // Steady recordings of the noisy episodes' sensors: the plant held at its start for a while
  // (inputs constant, no events), the measured outputs minus their recording's mean.
  std::array<std::vector<double>, 2> steady_deviation;
};

// sigma_w^2 = the mean square of the prior errors (the one-step model error's change per sample,
// set-point transients included: they are the disturbance the estimator must follow), and
// sigma_v^2 = the mean square of the steady deviations (0 without a noisy recording). The
// sensor noise cannot be read from closed-loop data: there the controller moves the plant with
// the noise it sees. Throws srmpc::Error without prior errors.
rnmpc::KalmanFilterOptions EstimateKalmanVariances(const FilterSamples& samples);

// The estimator part of a manifest's "controller_options": {"offset_filter": ..., "kalman":
// {"sigma_v", "sigma_w"}} (kalman only for the Kalman form).
nlohmann::json EstimatorOptions(rnmpc::OffsetFilterKind kind,
                                const rnmpc::KalmanFilterOptions& kalman);

// The manifest's "controller_options" for a calibration at `risk`: offset_filter, kalman,
// backoff_m and "calibration" (method, risk, seed, episodes, n, rank, q, the scale profile and
// the scores, so that another risk can be derived later without re-running).
nlohmann::json CalibratedControllerOptions(const Calibration& calibration, double risk);

// Reads back the "calibration" block a calibrated manifest stores (its scores and scale) so that
// BackoffAtRisk can be evaluated at another risk. Throws srmpc::Error naming the manifest.
Calibration CalibrationFromManifest(const narx::ModelsManifest& manifest);

// `manifest` with its front paths rewritten relative to `out_path`'s folder and its
// controller_options replaced by `controller_options`.
narx::ModelsManifest RebasedManifest(const narx::ModelsManifest& manifest,
                                     const std::filesystem::path& out_path,
                                     const nlohmann::json& controller_options);

}  // namespace srmpc::selection
