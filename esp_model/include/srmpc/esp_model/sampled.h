// The sampled-simulation loop shared by `SimulateSeries` (srmpc simulate, step responses) and
// the data campaigns (narx): "hold an input over an interval, integrate the plant over it,
// evaluate the outputs at its end, record". It follows the reporting convention of
// docs/plant.md section 5: sample k holds y_k, the output at t_k evaluated with the input held
// during [t_{k-1}, t_k), i.e. what is measured just before the input of sample k is applied.
// (The closed loop steps the plant one sample at a time through Plant::Step, plant.h, because
// its input is decided from each measurement.)
#pragma once

#include <functional>
#include <string>

#include "srmpc/esp_model/simulator.h"

namespace srmpc::esp {

// What acts on the plant over [t_k, t_{k+1}).
struct SampleInterval {
  Inputs u;
  Disturbances d;
  double duration_s = 0;  // t_{k+1} - t_k [s], > 0 (ignored after the last sample)
};

// Called once per sample k = 0, 1, ..., n-1 in order with y_k: records it and returns the
// interval that follows sample k.
using SampleCallback = std::function<SampleInterval(int k, const Outputs& y)>;

struct SampledRunSummary {
  bool ok = false;          // all n samples were produced
  int failed_sample = -1;   // the sample whose interval (ending at it) failed to integrate
  StepSummary failed_step;  // that interval's integration summary
  long integrator_steps = 0, rhs_evaluations = 0, jacobian_evaluations = 0;  // over all intervals
};

// Runs n >= 1 samples from the state *x whose sample-0 outputs are y0: on_sample(0, y0), then for
// k >= 1 integrates the interval returned for sample k-1 and calls on_sample(k, y_k). Stops at the
// first integration failure (then *x is the state at the start of that interval). Never throws.
SampledRunSummary SimulateSampled(Simulator* sim, State* x, const Outputs& y0, int n,
                                  const SampleCallback& on_sample);

}  // namespace srmpc::esp
