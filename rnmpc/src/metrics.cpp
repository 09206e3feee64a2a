#include "srmpc/rnmpc/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <utility>

#include "srmpc/common/error.h"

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
    if (!unique_starts.empty() && unique_starts.back().first == st.first)
      continue;  // set-point wins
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

RunSummary MakeRunSummary(const ScenarioSpec& spec, const std::string& controller,
                          const std::string& solver, const std::vector<int>& ensemble,
                          const RunMetrics& metrics) {
  RunSummary s;
  s.scenario = spec.id;
  s.controller = controller;
  s.solver = solver;
  s.ensemble = ensemble;
  s.noise = spec.noise_sigma_H_m > 0 || spec.noise_sigma_qc_m3h > 0;
  s.samples = spec.samples;
  s.constraint_correction = ToString(spec.constraint_correction);
  s.envelope_backoff_m = spec.envelope_backoff_m;
  s.metrics = metrics;
  return s;
}

nlohmann::json RunSummaryToJson(const RunSummary& s) {
  const RunMetrics& m = s.metrics;
  nlohmann::json segments = nlohmann::json::array();
  for (const auto& g : m.segments) {
    segments.push_back({{"start_k", g.start_k},
                        {"event", g.event},
                        {"end_k", g.end_k},
                        {"setpoint", {g.setpoint[0], g.setpoint[1]}},
                        {"iae", {g.iae[0], g.iae[1]}},
                        {"settling_samples", {g.settling_samples[0], g.settling_samples[1]}},
                        {"final_offset", {g.final_offset[0], g.final_offset[1]}}});
  }
  return {{"schema", kRunSummarySchema},
          {"version", kRunSummaryVersion},
          {"scenario", s.scenario},
          {"controller", s.controller},
          {"solver", s.solver},
          {"ensemble", s.ensemble},
          {"noise", s.noise},
          {"samples", s.samples},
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
          {"constraint_correction", s.constraint_correction},
          {"envelope_backoff_m", s.envelope_backoff_m}};
}

nlohmann::json SummaryJson(const ScenarioSpec& spec, const std::string& controller,
                           const std::string& solver, const std::vector<int>& ensemble,
                           const RunMetrics& metrics) {
  return RunSummaryToJson(MakeRunSummary(spec, controller, solver, ensemble, metrics));
}

namespace {

// Typed access with the field's path in every error.
class SummaryReader {
 public:
  explicit SummaryReader(std::string source) : source_(std::move(source)) {}

  const nlohmann::json& Field(const nlohmann::json& j, const std::string& key,
                              const std::string& path) const {
    if (!j.is_object() || !j.contains(key)) Fail(path, "is missing");
    return j.at(key);
  }
  // A number; null reads as NaN because nlohmann::json writes non-finite doubles as null.
  double Number(const nlohmann::json& v, const std::string& path) const {
    if (v.is_null()) return std::numeric_limits<double>::quiet_NaN();
    if (!v.is_number()) Fail(path, "is not a number");
    return v.get<double>();
  }
  double NumberField(const nlohmann::json& j, const std::string& key,
                     const std::string& prefix = "") const {
    return Number(Field(j, key, prefix + key), prefix + key);
  }
  int Int(const nlohmann::json& v, const std::string& path) const {
    if (!v.is_number_integer() || v.get<long long>() < std::numeric_limits<int>::min() ||
        v.get<long long>() > std::numeric_limits<int>::max()) {
      Fail(path, "is not an integer");
    }
    return v.get<int>();
  }
  int IntField(const nlohmann::json& j, const std::string& key,
               const std::string& prefix = "") const {
    return Int(Field(j, key, prefix + key), prefix + key);
  }
  std::string StringField(const nlohmann::json& j, const std::string& key) const {
    const nlohmann::json& v = Field(j, key, key);
    if (!v.is_string()) Fail(key, "is not a string");
    return v.get<std::string>();
  }
  // [H, q_c]
  void Pair(const nlohmann::json& seg, const std::string& key, const std::string& prefix,
            double out[2]) const {
    const nlohmann::json& v = Field(seg, key, prefix + key);
    if (!v.is_array() || v.size() != 2) Fail(prefix + key, "is not a pair [H, q_c]");
    for (int i = 0; i < 2; ++i) out[i] = Number(v[i], prefix + key + "[" + std::to_string(i) + "]");
  }
  [[noreturn]] void Fail(const std::string& path, const std::string& what) const {
    throw Error(source_ + ": field '" + path + "' " + what);
  }
  const std::string& source() const { return source_; }

 private:
  std::string source_;
};

SegmentMetrics ReadSegment(const SummaryReader& in, const nlohmann::json& s,
                           const std::string& prefix) {
  SegmentMetrics seg;
  seg.start_k = in.IntField(s, "start_k", prefix);
  seg.end_k = in.IntField(s, "end_k", prefix);
  // "event" came with the disturbance and bias segments; older summaries lack it.
  seg.event.clear();
  if (s.contains("event")) {
    if (!s["event"].is_string()) in.Fail(prefix + "event", "is not a string");
    seg.event = s["event"].get<std::string>();
  }
  in.Pair(s, "setpoint", prefix, seg.setpoint);
  in.Pair(s, "iae", prefix, seg.iae);
  const nlohmann::json& settling = in.Field(s, "settling_samples", prefix + "settling_samples");
  if (!settling.is_array() || settling.size() != 2) {
    in.Fail(prefix + "settling_samples", "is not a pair [H, q_c]");
  }
  for (int o = 0; o < 2; ++o) {
    seg.settling_samples[o] =
        in.Int(settling[o], prefix + "settling_samples[" + std::to_string(o) + "]");
  }
  in.Pair(s, "final_offset", prefix, seg.final_offset);
  return seg;
}

RunMetrics ReadMetrics(const SummaryReader& in, const nlohmann::json& j) {
  RunMetrics m;
  const nlohmann::json& t = in.Field(j, "solve_time_ms", "solve_time_ms");
  m.solve_time_mean_ms = in.NumberField(t, "mean", "solve_time_ms.");
  m.solve_time_median_ms = in.NumberField(t, "median", "solve_time_ms.");
  m.solve_time_p99_ms = in.NumberField(t, "p99", "solve_time_ms.");
  m.solve_time_max_ms = in.NumberField(t, "max", "solve_time_ms.");
  m.sqp_iterations_mean = in.NumberField(j, "sqp_iterations_mean");
  m.qp_iterations_mean = in.NumberField(j, "qp_iterations_mean");
  m.fallbacks = in.IntField(j, "fallbacks");
  m.violation_samples = in.IntField(j, "violation_samples");
  m.worst_violation_m = in.NumberField(j, "worst_violation_m");
  m.min_margin_m = in.NumberField(j, "min_margin_m");
  m.total_cost = in.NumberField(j, "total_cost");
  const nlohmann::json& segments = in.Field(j, "segments", "segments");
  if (!segments.is_array()) in.Fail("segments", "is not an array");
  for (size_t i = 0; i < segments.size(); ++i) {
    m.segments.push_back(ReadSegment(in, segments[i], "segments[" + std::to_string(i) + "]."));
  }
  return m;
}

}  // namespace

RunSummary RunSummaryFromJson(const nlohmann::json& j, const std::string& source) {
  const SummaryReader in(source);
  if (!j.is_object()) throw Error(source + ": not a JSON object");
  if (j.contains("schema")) {
    if (j["schema"] != kRunSummarySchema)
      in.Fail("schema", std::string("is not \"") + kRunSummarySchema + "\"");
    const int version = in.IntField(j, "version");
    if (version < 1 || version > kRunSummaryVersion) {
      in.Fail("version", "is " + std::to_string(version) + "; this program reads 1.." +
                             std::to_string(kRunSummaryVersion));
    }
  }
  RunSummary s;
  // The scenario id is a string ("1n"); accept a bare number too.
  const nlohmann::json& scenario = in.Field(j, "scenario", "scenario");
  if (scenario.is_string()) {
    s.scenario = scenario.get<std::string>();
  } else if (scenario.is_number_integer()) {
    s.scenario = std::to_string(scenario.get<long long>());
  } else {
    in.Fail("scenario", "is not a string");
  }
  s.controller = in.StringField(j, "controller");
  s.solver = in.StringField(j, "solver");
  const nlohmann::json& ensemble = in.Field(j, "ensemble", "ensemble");
  if (!ensemble.is_array()) in.Fail("ensemble", "is not an array");
  for (size_t i = 0; i < ensemble.size(); ++i) {
    s.ensemble.push_back(in.Int(ensemble[i], "ensemble[" + std::to_string(i) + "]"));
  }
  const nlohmann::json& noise = in.Field(j, "noise", "noise");
  if (!noise.is_boolean()) in.Fail("noise", "is not true or false");
  s.noise = noise.get<bool>();
  s.samples = in.IntField(j, "samples");
  if (j.contains("constraint_correction"))
    s.constraint_correction = in.StringField(j, "constraint_correction");
  if (j.contains("envelope_backoff_m"))
    s.envelope_backoff_m = in.NumberField(j, "envelope_backoff_m");
  s.metrics = ReadMetrics(in, j);
  return s;
}

}  // namespace srmpc::rnmpc
