#include "srmpc/rnmpc/metrics.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace srmpc::rnmpc {

double Percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const size_t rank = static_cast<size_t>(std::ceil(p / 100.0 * values.size()));
  return values[std::clamp<size_t>(rank, 1, values.size()) - 1];
}

RunMetrics ComputeMetrics(const ScenarioSpec& spec, const std::vector<SampleRecord>& records,
                          double settle_band) {
  RunMetrics m;
  if (records.empty()) return m;
  std::vector<double> times;
  times.reserve(records.size());
  double sqp = 0, qp = 0;
  m.min_margin_m = records.front().margin_m;
  for (const auto& r : records) {
    times.push_back(r.solve_time_ms);
    sqp += r.sqp_iterations;
    qp += r.qp_iterations;
    m.fallbacks += r.fallback ? 1 : 0;
    m.total_cost += r.stage_cost;
    m.min_margin_m = std::min(m.min_margin_m, r.margin_m);
    if (r.margin_m < 0) {
      ++m.violation_samples;
      m.worst_violation_m = std::max(m.worst_violation_m, -r.margin_m);
    }
  }
  const double n = static_cast<double>(records.size());
  m.solve_time_mean_ms = std::accumulate(times.begin(), times.end(), 0.0) / n;
  m.solve_time_median_ms = Percentile(times, 50);
  m.solve_time_p99_ms = Percentile(times, 99);
  m.solve_time_max_ms = *std::max_element(times.begin(), times.end());
  m.sqp_iterations_mean = sqp / n;
  m.qp_iterations_mean = qp / n;

  // Segments start at every event: a set-point change, an implementation-error (bias) step or
  // an unmeasured disturbance step, so that scenario 1's offset is judged before each new event.
  const int last_k = records.back().k;
  std::vector<std::pair<int, const char*>> starts;
  for (const auto& sp : spec.setpoints) starts.emplace_back(sp.k, "setpoint");
  for (const auto& b : spec.bias_steps) starts.emplace_back(b.k, "bias");
  for (const auto& d : spec.disturbance_steps) starts.emplace_back(d.k, "disturbance");
  std::stable_sort(starts.begin(), starts.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::pair<int, const char*>> unique_starts;
  for (const auto& st : starts) {
    if (st.first > last_k) continue;
    if (!unique_starts.empty() && unique_starts.back().first == st.first) continue;  // set-point wins
    unique_starts.push_back(st);
  }
  for (size_t s = 0; s < unique_starts.size(); ++s) {
    SegmentMetrics seg;
    seg.start_k = unique_starts[s].first;
    seg.event = unique_starts[s].second;
    seg.end_k = s + 1 < unique_starts.size() ? unique_starts[s + 1].first - 1 : last_k;
    const SetpointChange& sp = spec.SetpointAt(seg.start_k);
    seg.setpoint[0] = sp.H_m;
    seg.setpoint[1] = sp.qc_m3h;
    for (int i = 0; i < 2; ++i) {
      int last_outside = -1;
      for (const auto& r : records) {
        if (r.k < seg.start_k || r.k > seg.end_k) continue;
        const double e = seg.setpoint[i] - r.y_plant[i];
        seg.iae[i] += std::abs(e);
        if (std::abs(e) > settle_band * std::abs(seg.setpoint[i])) last_outside = r.k;
        if (r.k == seg.end_k) seg.final_offset[i] = e;
      }
      seg.settling_samples[i] = last_outside == seg.end_k ? -1
                                : last_outside < 0        ? 0
                                                          : last_outside + 1 - seg.start_k;
    }
    m.segments.push_back(seg);
  }
  return m;
}

nlohmann::json SummaryJson(const ScenarioSpec& spec, const std::string& controller,
                           const std::string& solver, const std::vector<int>& ensemble,
                           const RunMetrics& m) {
  nlohmann::json segments = nlohmann::json::array();
  for (const auto& s : m.segments) {
    segments.push_back({{"start_k", s.start_k},
                        {"event", s.event},
                        {"end_k", s.end_k},
                        {"setpoint", {s.setpoint[0], s.setpoint[1]}},
                        {"iae", {s.iae[0], s.iae[1]}},
                        {"settling_samples", {s.settling_samples[0], s.settling_samples[1]}},
                        {"final_offset", {s.final_offset[0], s.final_offset[1]}}});
  }
  return {{"scenario", spec.id},
          {"controller", controller},
          {"solver", solver},
          {"ensemble", ensemble},
          {"noise", spec.noise_sigma_H_m > 0 || spec.noise_sigma_qc_m3h > 0},
          {"samples", spec.samples},
          {"solve_time_ms",
           {{"mean", m.solve_time_mean_ms},
            {"median", m.solve_time_median_ms},
            {"p99", m.solve_time_p99_ms},
            {"max", m.solve_time_max_ms}}},
          {"sqp_iterations_mean", m.sqp_iterations_mean},
          {"qp_iterations_mean", m.qp_iterations_mean},
          {"fallbacks", m.fallbacks},
          {"violation_samples", m.violation_samples},
          {"worst_violation_m", m.worst_violation_m},
          {"min_margin_m", m.min_margin_m},
          {"segments", segments},
          {"total_cost", m.total_cost},
          {"constraint_correction", ToString(spec.constraint_correction)},
          {"envelope_backoff_m", spec.envelope_backoff_m}};
}

}  // namespace srmpc::rnmpc
