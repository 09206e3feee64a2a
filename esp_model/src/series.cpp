#include "srmpc/esp_model/series.h"

#include <cmath>

#include "srmpc/esp_model/sampled.h"
#include "srmpc/esp_model/steady_state.h"

namespace srmpc::esp {

SeriesResult SimulateSeries(const Model& model, const SimulatorOptions& options,
                            const std::vector<SeriesInput>& inputs,
                            const std::optional<State>& x0) {
  SeriesResult r;
  if (inputs.empty()) {
    r.message = "the input series is empty";
    return r;
  }
  std::string error;
  for (size_t k = 0; k < inputs.size(); ++k) {
    if (!ValidateInputs(inputs[k].u, inputs[k].d, &error)) {
      r.message = "row " + std::to_string(k) + ": " + error;
      return r;
    }
    if (!std::isfinite(inputs[k].t_s) || (k > 0 && !(inputs[k].t_s > inputs[k - 1].t_s))) {
      r.message = "row " + std::to_string(k) + ": time must be finite and strictly increasing";
      return r;
    }
  }
  State x;
  if (x0) {
    if (!ValidateState(model.params(), *x0, &error)) {
      r.message = "initial state: " + error;
      return r;
    }
    x = *x0;
  } else {
    const SteadyState ss = SolveSteadyState(model, inputs[0].u, inputs[0].d);
    if (!ss.IsSolutionUsable()) {
      r.message = "row 0: no steady state to start from: " + ss.message;
      return r;
    }
    x = ss.x;
  }
  Simulator sim(model, options);
  const int n = static_cast<int>(inputs.size());
  r.rows.reserve(inputs.size());
  const SampledRunSummary run = SimulateSampled(
      &sim, &x, model.Evaluate(x, inputs[0].u, inputs[0].d), n, [&](int k, const Outputs& y) {
        const SeriesInput& in = inputs[k];
        r.rows.push_back({in.t_s, in.u, in.d, y});
        return SampleInterval{in.u, in.d, k + 1 < n ? inputs[k + 1].t_s - in.t_s : 0.0};
      });
  r.integrator_steps = run.integrator_steps;
  if (!run.ok) {
    const int k = run.failed_sample;
    r.message = "row " + std::to_string(k) + ": integration over [" +
                std::to_string(inputs[k - 1].t_s) + ", " + std::to_string(inputs[k].t_s) +
                "] s failed: " + run.failed_step.message;
    return r;
  }
  r.ok = true;
  r.message = "ok";
  return r;
}

}  // namespace srmpc::esp
