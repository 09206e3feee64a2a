// The one sampled-simulation loop of the project: "hold an input over an interval, integrate the
// plant over it, evaluate the outputs at its end, record". `SimulateSeries` (srmpc simulate, step
// responses), the data campaigns (narx) and, through Plant::Run (plant.h), the closed loop and the
// robustness episodes all run on it. It follows the reporting convention of docs/plant.md
// section 5: sample k holds y_k, the output at t_k evaluated with the input held during
// [t_{k-1}, t_k), i.e. what is measured just before the input of sample k is applied. Because the
// callback receives y_k and only then returns the interval that follows, a controller can decide
// its input from each measurement inside it.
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

struct SampledRunOptions {
  // What an interval that fails to integrate does. false (default): the run stops there, so a
  // series or a data record never holds a sample the integrator did not reach. true: the state
  // at the start of the interval is kept, y_k is evaluated there with the interval's input and
  // the run goes on; the closed loop uses this, since a controller on a real plant still gets a
  // measurement every sample and one hard interval should not end the experiment.
  bool continue_after_failure = false;
};

struct SampledRunSummary {
  bool ok = false;           // all n samples were produced and every interval integrated
  int samples = 0;           // samples passed to the callback (n unless the run stopped)
  int failed_intervals = 0;  // intervals that failed to integrate (at most 1 without continuing)
  int failed_sample = -1;    // the first sample whose interval (ending at it) failed to integrate
  StepSummary failed_step;   // that interval's integration summary
  long integrator_steps = 0, rhs_evaluations = 0, jacobian_evaluations = 0;  // over all intervals
};

// Runs n >= 1 samples from the state *x whose sample-0 outputs are y0: on_sample(0, y0), then for
// k >= 1 integrates the interval returned for sample k-1 and calls on_sample(k, y_k). The interval
// returned for the last sample is not integrated. At an integration failure it stops (then *x is
// the state at the start of that interval) or, with options.continue_after_failure, goes on from
// that state. Never throws (unless on_sample does).
SampledRunSummary SimulateSampled(Simulator* sim, State* x, const Outputs& y0, int n,
                                  const SampleCallback& on_sample,
                                  const SampledRunOptions& options = SampledRunOptions());

}  // namespace srmpc::esp
