#include "srmpc/esp_model/step_response.h"

#include <algorithm>
#include <cmath>

namespace srmpc::esp {
namespace {

// Samples after the step until the series stays within `band` (relative to the size of the
// change, or to the final value when the change is tiny) of `target`.
template <typename Get>
int SettlingSamples(const SeriesResult& s, int step_at, double start, double target, double band,
                    const Get& get) {
  // y_k reflects the input of the previous interval: the step shows from step_at + 1 on.
  const int first = step_at + 1;
  const double tol = band * std::max(std::abs(target - start), 1e-3 * std::abs(target));
  int last_outside = -1;
  for (int k = first; k < static_cast<int>(s.rows.size()); ++k) {
    if (std::abs(get(s.rows[k].y) - target) > tol) last_outside = k;
  }
  if (last_outside == static_cast<int>(s.rows.size()) - 1) return -1;
  return std::max(last_outside + 1, first) - step_at;
}

}  // namespace

StepResponseResult RunStepResponse(const Model& model, const SimulatorOptions& options,
                                   const StepResponseSpec& spec) {
  StepResponseResult r;
  r.spec = spec;
  r.before = SolveSteadyState(model, spec.u0, spec.d);
  r.after = SolveSteadyState(model, spec.u1, spec.d);
  if (spec.samples < spec.step_at + 2 || spec.step_at < 1) {
    r.series.message = "need step_at >= 1 and samples >= step_at + 2";
    return r;
  }
  std::vector<SeriesInput> inputs(spec.samples);
  for (int k = 0; k < spec.samples; ++k) {
    inputs[k] = {k * spec.sample_time_s, k < spec.step_at ? spec.u0 : spec.u1, spec.d};
  }
  r.series = SimulateSeries(model, options, inputs);
  if (!r.IsSolutionUsable()) return r;
  const int first = spec.step_at;
  r.settling_samples_H = SettlingSamples(r.series, first, r.before.y.H_m, r.after.y.H_m,
                                         spec.settle_band, [](const Outputs& y) { return y.H_m; });
  r.settling_samples_qc =
      SettlingSamples(r.series, first, r.before.y.qc_m3h, r.after.y.qc_m3h, spec.settle_band,
                      [](const Outputs& y) { return y.qc_m3h; });
  const Outputs& last = r.series.rows.back().y;
  r.final_error_H = (last.H_m - r.after.y.H_m) / r.after.y.H_m;
  r.final_error_qc = (last.qc_m3h - r.after.y.qc_m3h) / r.after.y.qc_m3h;
  return r;
}

}  // namespace srmpc::esp
