// The risk–performance curve of calibrated back-offs (`srmpc risk-curve`, docs/robustness.md):
// on a fresh evaluation campaign (its own seed), the paper-form controller (the manifest without
// controller_options: the paper's filter, no back-off), the same controller with the disturbance
// estimator alone, and the calibrated controller at each risk EPS (back-offs from the
// calibration's scores, BackoffAtRisk), all on the same episodes. Per variant: the robustness
// aggregates (violation-episode rate with its Wilson interval, violation samples per 1000, worst
// violation, mean IAE, solve times, the cause split); paired against the paper form: the exact
// McNemar p (Holm-corrected over the risks), the paired IAE ratio; and whether the measured rate
// is within the risk asked (its Wilson interval reaches EPS). A risk the calibration cannot
// certify (too few scores for it) is listed in
// `not_certified` with the reason instead of being run.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "srmpc/esp_model/model.h"
#include "srmpc/narx/manifest.h"
#include "srmpc/rnmpc/robustness.h"
#include "srmpc/selection/calibration.h"

namespace srmpc::selection {

inline constexpr const char* kRiskCurveSchema = "srmpc.risk_curve";
inline constexpr int kRiskCurveSchemaVersion = 1;

struct RiskCurveOptions {
  std::vector<double> risks = {0.2, 0.1, 0.05, 0.02, 0.01};  // each in (0, 1)
  int episodes = 200;                                        // evaluation episodes, >= 1
  std::uint64_t seed = 9001;  // evaluation seed; must differ from the calibration's
  rnmpc::CampaignConfig config;
  int threads = 1;  // worker threads, 0: all cores (the result does not depend on it)
  bool IsValid(std::string* error) const;
};

struct RiskCurveResult {
  nlohmann::json report;                // srmpc.risk_curve (see the file comment)
  std::vector<rnmpc::EpisodeRow> rows;  // every variant's rows, episode-major
};

// `manifest` is the calibrated manifest (its controller_options.calibration gives the
// controller, the estimator and the scores). Throws srmpc::Error for invalid options, a seed
// equal to the calibration's, or a risk the scores cannot certify.
RiskCurveResult RunRiskCurve(const esp::Model& nominal, const narx::ModelsManifest& manifest,
                             const RiskCurveOptions& options);

// The curve as Markdown tables.
std::string RiskCurveMarkdown(const nlohmann::json& report);

}  // namespace srmpc::selection
