// Closed-loop metrics of one run (docs/scenarios.md "Metrics") and its summary.json.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "srmpc/esp_model/model.h"
#include "srmpc/rnmpc/scenario.h"

namespace srmpc::rnmpc {

// What happened at one sample k of a closed-loop run. At sample k the plant outputs y_k are
// measured (produced by the input of the previous interval), the controller computes u_k, and
// u_k (plus any implementation bias) acts over [t_k, t_k+1).
struct SampleRecord {
  int k = 0;
  double t_s = 0;
  double setpoint[2] = {0, 0};                // (H [m], q_c [m3/h]) in force at k
  esp::Inputs commanded;                      // u_k
  esp::Inputs applied;                        // u_k + bias
  double y_plant[2] = {0, 0};                 // noise-free plant outputs y_k
  double y_measured[2] = {0, 0};              // what the controller saw (with noise)
  double y_nominal[2] = {0, 0};               // the nominal model's one-step prediction of y_k
  double band_lower_m = 0, band_upper_m = 0;  // envelope band at the plant's q_c
  double margin_m = 0;       // signed distance of H to the band (negative: violation)
  double solve_time_ms = 0;  // wall time of the controller iteration
  int sqp_iterations = 0;
  int qp_iterations = 0;
  std::string status;     // the controller's status string
  bool fallback = false;  // the safe fallback (hold the last input) was applied
  double stage_cost = 0;  // ||y - r||_Q^2 + ||du||_R^2 on scaled variables
  // Constraint traces, one entry per constraint model (ClosedLoopResult::trace_models): the
  // output y_k that model's envelope rows assumed at sample k - 1 (its prediction plus its
  // constraint offset); NaN at k = 0 and after a fallback.
  std::vector<double> trace_H_m, trace_qc_m3h;
};

// A segment runs from one event (set-point change, input-bias step or disturbance step) to the
// sample before the next one.
struct SegmentMetrics {
  int start_k = 0, end_k = 0;
  std::string event = "setpoint";  // what starts it: "setpoint", "bias" or "disturbance"
  double setpoint[2] = {0, 0};
  // Sum over the segment's samples of |r - y_plant| [output units x samples].
  double iae[2] = {0, 0};
  // Samples from start_k until |r - y| <= 2 % of |r| for the rest of the segment; -1 if the
  // output is outside the band at the segment's last sample (never settled).
  int settling_samples[2] = {-1, -1};
  // r - y_plant at the segment's last sample [output units].
  double final_offset[2] = {0, 0};
};

struct RunMetrics {
  double solve_time_mean_ms = 0, solve_time_median_ms = 0, solve_time_p99_ms = 0,
         solve_time_max_ms = 0;
  double sqp_iterations_mean = 0, qp_iterations_mean = 0;
  int fallbacks = 0;
  int violation_samples = 0;     // samples whose plant outputs are outside the band
  double worst_violation_m = 0;  // largest distance outside the band [m], 0 if none
  double min_margin_m = 0;       // smallest signed margin over the run [m]
  std::vector<SegmentMetrics> segments;
  double total_cost = 0;
};

// Metrics of a run; `settle_band` is the relative settling band (docs/scenarios.md: 2 %).
RunMetrics ComputeMetrics(const ScenarioSpec& spec, const std::vector<SampleRecord>& records,
                          double settle_band = 0.02);

// p-th percentile (0 < p <= 100) by the nearest-rank method; 0 for an empty sample.
double Percentile(std::vector<double> values, double p);

// One run's summary.json (schema "srmpc.run_summary", version 1; docs/formats.md): what ran
// and its metrics. RunSummaryToJson is the one writer and RunSummaryFromJson the one reader.
inline constexpr const char* kRunSummarySchema = "srmpc.run_summary";
inline constexpr int kRunSummaryVersion = 1;

struct RunSummary {
  std::string scenario;       // "1", "1n", "2", "3", "3t" or a user's id
  std::string controller;     // "NMPC_MM", ...
  std::string solver;         // "sqp" or "ipopt"
  std::vector<int> ensemble;  // RNMPC_MZ's constraint zones (empty otherwise)
  bool noise = false;         // measurement noise was on
  int samples = 0;
  // The run's constraint form and back-off; "" when read from a summary that predates them.
  std::string constraint_correction;
  double envelope_backoff_m = 0.0;
  RunMetrics metrics;  // a null number (non-finite when written) reads back as NaN
};

RunSummary MakeRunSummary(const ScenarioSpec& spec, const std::string& controller,
                          const std::string& solver, const std::vector<int>& ensemble,
                          const RunMetrics& metrics);
nlohmann::json RunSummaryToJson(const RunSummary& summary);
// Throws srmpc::Error naming `source` and the field for a missing or mistyped field, a foreign
// schema or a newer version. Summaries written before the schema key (no "schema") still load;
// unknown keys are ignored, and a segment without "event" reads as "".
RunSummary RunSummaryFromJson(const nlohmann::json& j, const std::string& source);

// RunSummaryToJson(MakeRunSummary(...)): the summary.json of a run.
nlohmann::json SummaryJson(const ScenarioSpec& spec, const std::string& controller,
                           const std::string& solver, const std::vector<int>& ensemble,
                           const RunMetrics& metrics);

}  // namespace srmpc::rnmpc
