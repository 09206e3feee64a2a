#include "srmpc/esp_model/sampled.h"

namespace srmpc::esp {

SampledRunSummary SimulateSampled(Simulator* sim, State* x, const Outputs& y0, int n,
                                  const SampleCallback& on_sample,
                                  const SampledRunOptions& options) {
  SampledRunSummary r;
  if (n < 1) {
    r.ok = true;
    return r;
  }
  SampleInterval held = on_sample(0, y0);
  r.samples = 1;
  for (int k = 1; k < n; ++k) {
    StepSummary step;
    // Advance leaves *x unchanged on failure, which is the state a continuing run goes on from.
    if (!sim->Advance(held.u, held.d, held.duration_s, x, &step)) {
      if (r.failed_intervals++ == 0) {
        r.failed_sample = k;
        r.failed_step = step;
      }
      if (!options.continue_after_failure) return r;
    }
    r.integrator_steps += step.steps;
    r.rhs_evaluations += step.rhs_evaluations;
    r.jacobian_evaluations += step.jacobian_evaluations;
    held = on_sample(k, sim->model().Evaluate(*x, held.u, held.d));
    ++r.samples;
  }
  r.ok = r.failed_intervals == 0;
  return r;
}

}  // namespace srmpc::esp
