#include "srmpc/esp_model/sampled.h"

namespace srmpc::esp {

SampledRunSummary SimulateSampled(Simulator* sim, State* x, const Outputs& y0, int n,
                                  const SampleCallback& on_sample) {
  SampledRunSummary r;
  if (n < 1) {
    r.ok = true;
    return r;
  }
  SampleInterval held = on_sample(0, y0);
  for (int k = 1; k < n; ++k) {
    StepSummary step;
    if (!sim->Advance(x, held.u, held.d, held.duration_s, &step)) {
      r.failed_sample = k;
      r.failed_step = step;
      return r;
    }
    r.integrator_steps += step.steps;
    r.rhs_evaluations += step.rhs_evaluations;
    r.jacobian_evaluations += step.jacobian_evaluations;
    held = on_sample(k, sim->model().Evaluate(*x, held.u, held.d));
  }
  r.ok = true;
  return r;
}

}  // namespace srmpc::esp
