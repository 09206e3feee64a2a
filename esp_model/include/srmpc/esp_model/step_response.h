// Step-response experiments on the plant: hold u0 at steady state, step to u1 at sample
// `step_at`, and measure how the sampled outputs settle against the analytic steady state of u1.
#pragma once

#include <string>

#include "srmpc/esp_model/series.h"
#include "srmpc/esp_model/steady_state.h"

namespace srmpc::esp {

struct StepResponseSpec {
  std::string name;
  Inputs u0;  // initial inputs (the plant starts at their steady state)
  Inputs u1;  // inputs after the step
  Disturbances d;
  int samples = 40;  // rows simulated (k = 0 .. samples-1), >= step_at + 2
  int step_at = 2;   // first sample whose input is u1
  double sample_time_s = 30.0;
  double settle_band = 0.02;  // relative band for the settling time (2 %)
};

struct StepResponseResult {
  StepResponseSpec spec;
  SeriesResult series;
  SteadyState before, after;  // analytic steady states of u0 and u1
  // Samples from the step (t = step_at Ts) until H (q_c) is inside the band around the new
  // steady state for good: 1 means already inside at the first sample after the step. -1 if
  // it never settles within the run.
  int settling_samples_H = -1;
  int settling_samples_qc = -1;
  // Relative gap between the last sample and the analytic steady state of u1.
  double final_error_H = 0, final_error_qc = 0;
  bool IsSolutionUsable() const {
    return series.ok && before.IsSolutionUsable() && after.IsSolutionUsable();
  }
};

StepResponseResult RunStepResponse(const Model& model, const SimulatorOptions& options,
                                   const StepResponseSpec& spec);

}  // namespace srmpc::esp
