#include "srmpc/rnmpc/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <utility>

#include "srmpc/common/error.h"
#include "srmpc/common/json_reader.h"

namespace srmpc::rnmpc {

double Percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const size_t rank = static_cast<size_t>(std::ceil(p / 100.0 * values.size()));
  return values[std::clamp<size_t>(rank, 1, values.size()) - 1];
}

namespace {

// The per-sample statistics: solve times, iteration means, fallbacks, cost and margins.
void AddSampleStatistics(const std::vector<SampleRecord>& records, RunMetrics* m) {
  std::vector<double> times;
  times.reserve(records.size());
  double sqp = 0, qp = 0;
  m->min_margin_m = records.front().margin_m;
  for (const auto& r : records) {
    times.push_back(r.solve_time_ms);
    sqp += r.sqp_iterations;
    qp += r.qp_iterations;
    m->fallbacks += r.fallback ? 1 : 0;
    m->total_cost += r.stage_cost;
    m->min_margin_m = std::min(m->min_margin_m, r.margin_m);
    if (r.margin_m < 0) {
      ++m->violation_samples;
      m->worst_violation_m = std::max(m->worst_violation_m, -r.margin_m);
    }
  }
  const double n = static_cast<double>(records.size());
  m->solve_time_mean_ms = std::accumulate(times.begin(), times.end(), 0.0) / n;
  m->solve_time_median_ms = Percentile(times, 50);
  m->solve_time_p99_ms = Percentile(times, 99);
  m->solve_time_max_ms = *std::max_element(times.begin(), times.end());
  m->sqp_iterations_mean = sqp / n;
  m->qp_iterations_mean = qp / n;
}

using SegmentStart = std::pair<int, const char*>;  // (sample k, event name)

// Segments start at every event: a set-point change, an implementation-error (bias) step or
// an unmeasured disturbance step, so that scenario 1's offset is judged before each new event.
// Events after last_k are dropped; of events at the same k the first kept (a set-point wins).
std::vector<SegmentStart> SegmentStarts(const ScenarioSpec& spec, int last_k) {
  std::vector<SegmentStart> starts;
  for (const auto& sp : spec.setpoints) starts.emplace_back(sp.k, "setpoint");
  for (const auto& b : spec.bias_steps) starts.emplace_back(b.k, "bias");
  for (const auto& d : spec.disturbance_steps) starts.emplace_back(d.k, "disturbance");
  std::stable_sort(starts.begin(), starts.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<SegmentStart> unique_starts;
  for (const auto& st : starts) {
    if (st.first > last_k) continue;
    if (!unique_starts.empty() && unique_starts.back().first == st.first) continue;
    unique_starts.push_back(st);
  }
  return unique_starts;
}

// IAE, settling and final offset of output i over the segment's samples [start_k, end_k].
void MeasureSegmentOutput(const std::vector<SampleRecord>& records, int i, double settle_band,
                          SegmentMetrics* seg) {
  int last_outside = -1;
  for (const auto& r : records) {
    if (r.k < seg->start_k || r.k > seg->end_k) continue;
    const double e = seg->setpoint[i] - r.y_plant[i];
    seg->iae[i] += std::abs(e);
    if (std::abs(e) > settle_band * std::abs(seg->setpoint[i])) last_outside = r.k;
    if (r.k == seg->end_k) seg->final_offset[i] = e;
  }
  seg->settling_samples[i] = last_outside == seg->end_k ? -1
                             : last_outside < 0         ? 0
                                                        : last_outside + 1 - seg->start_k;
}

}  // namespace

RunMetrics ComputeMetrics(const ScenarioSpec& spec, const std::vector<SampleRecord>& records,
                          double settle_band) {
  RunMetrics m;
  if (records.empty()) return m;
  AddSampleStatistics(records, &m);
  const int last_k = records.back().k;
  const std::vector<SegmentStart> starts = SegmentStarts(spec, last_k);
  for (size_t s = 0; s < starts.size(); ++s) {
    SegmentMetrics seg;
    seg.start_k = starts[s].first;
    seg.event = starts[s].second;
    seg.end_k = s + 1 < starts.size() ? starts[s + 1].first - 1 : last_k;
    const SetpointChange& sp = spec.SetpointAt(seg.start_k);
    seg.setpoint[0] = sp.H_m;
    seg.setpoint[1] = sp.qc_m3h;
    for (int i = 0; i < 2; ++i) MeasureSegmentOutput(records, i, settle_band, &seg);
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

// A number where nlohmann::json wrote a non-finite double as null: null reads as NaN.
double NumberOrNull(const JsonReader& v) {
  return v.json().is_null() ? std::numeric_limits<double>::quiet_NaN() : v.AsNumber();
}

// [H, q_c]
void ReadPair(const JsonReader& j, const std::string& key, double out[2]) {
  const JsonReader a = j.Array(key);
  if (a.size() != 2) a.Fail("is not a pair [H, q_c]");
  for (int i = 0; i < 2; ++i) out[i] = NumberOrNull(a[i]);
}

SegmentMetrics ReadSegment(const JsonReader& s) {
  SegmentMetrics seg;
  seg.start_k = s.Int("start_k");
  seg.end_k = s.Int("end_k");
  // "event" came with the disturbance and bias segments; older summaries lack it.
  seg.event = s.String("event", "");
  ReadPair(s, "setpoint", seg.setpoint);
  ReadPair(s, "iae", seg.iae);
  const JsonReader settling = s.Array("settling_samples");
  if (settling.size() != 2) settling.Fail("is not a pair [H, q_c]");
  for (int o = 0; o < 2; ++o) {
    seg.settling_samples[o] = static_cast<int>(
        settling[o].AsInteger(std::numeric_limits<int>::min(), std::numeric_limits<int>::max()));
  }
  ReadPair(s, "final_offset", seg.final_offset);
  return seg;
}

RunMetrics ReadMetrics(const JsonReader& j) {
  RunMetrics m;
  const JsonReader t = j.Object("solve_time_ms");
  m.solve_time_mean_ms = t.NumberOrNull("mean");
  m.solve_time_median_ms = t.NumberOrNull("median");
  m.solve_time_p99_ms = t.NumberOrNull("p99");
  m.solve_time_max_ms = t.NumberOrNull("max");
  m.sqp_iterations_mean = j.NumberOrNull("sqp_iterations_mean");
  m.qp_iterations_mean = j.NumberOrNull("qp_iterations_mean");
  m.fallbacks = j.Int("fallbacks");
  m.violation_samples = j.Int("violation_samples");
  m.worst_violation_m = j.NumberOrNull("worst_violation_m");
  m.min_margin_m = j.NumberOrNull("min_margin_m");
  m.total_cost = j.NumberOrNull("total_cost");
  for (const JsonReader& s : j.Array("segments").Elements()) m.segments.push_back(ReadSegment(s));
  return m;
}

// The header fields of a run summary: who ran which scenario how.
void ReadRunHeader(const JsonReader& j, RunSummary* s) {
  // The scenario id is a string ("1n"); accept a bare number too.
  const JsonReader scenario = j.At("scenario");
  s->scenario = scenario.json().is_number_integer() ? std::to_string(scenario.AsInteger())
                                                    : scenario.AsString();
  s->controller = j.String("controller");
  s->solver = j.String("solver");
  for (const JsonReader& e : j.Array("ensemble").Elements()) {
    s->ensemble.push_back(static_cast<int>(
        e.AsInteger(std::numeric_limits<int>::min(), std::numeric_limits<int>::max())));
  }
  s->noise = j.Bool("noise");
  s->samples = j.Int("samples");
  s->constraint_correction = j.String("constraint_correction", s->constraint_correction);
  if (j.Has("envelope_backoff_m")) s->envelope_backoff_m = j.NumberOrNull("envelope_backoff_m");
}

}  // namespace

RunSummary RunSummaryFromJson(const nlohmann::json& j, const std::string& source) {
  if (!j.is_object()) throw Error(source + ": not a JSON object");
  const JsonReader in(j, source);
  if (in.Has("schema")) {
    if (j["schema"] != kRunSummarySchema) {
      in.Fail("schema", std::string("is not \"") + kRunSummarySchema + "\"");
    }
    in.Int("version", 1, kRunSummaryVersion);
  }
  RunSummary s;
  ReadRunHeader(in, &s);
  s.metrics = ReadMetrics(in);
  return s;
}

}  // namespace srmpc::rnmpc
