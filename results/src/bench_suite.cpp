#include "srmpc/results/bench_suite.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "srmpc/common/error.h"
#include "srmpc/common/json_reader.h"
#include "srmpc/common/validation.h"
#include "srmpc/common/version.h"
#include "srmpc/rnmpc/closed_loop.h"
#include "srmpc/rnmpc/run_files.h"
#include "srmpc/selection/select_nominal.h"
#include "srmpc/sr_engine/expression.h"
#include "srmpc/sr_engine/pareto.h"

namespace srmpc::results {

// The results are made of the controllers' types (run summaries, metrics, bench runs).
using namespace srmpc::rnmpc;  // NOLINT(google-build-using-namespace): .cpp only
namespace {

double LoadAverage() {
  std::ifstream in("/proc/loadavg");
  double l = -1;
  if (!(in >> l)) return -1;
  return l;
}

nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

BenchRun RunOne(const esp::Model& plant, const narx::ModelsManifest& manifest,
                const std::string& name, const std::string& scenario,
                const ControllerConfig& config, NlpSolver solver, const BenchSuiteOptions& o,
                const narx::ModelsManifest* extended = nullptr,
                ConstraintCorrection form = ConstraintCorrection::kNone,
                const std::string& label = "") {
  BenchRun r;
  r.name = name;
  r.scenario = scenario;
  r.controller = label.empty() ? ToString(config.kind) : label;
  r.solver = ToString(solver);
  r.constraint_correction = ToString(form);
  try {
    ScenarioSpec spec = ScenarioSpec::Builtin(scenario);
    spec.constraint_correction = form;
    NmpcOptions base;
    base.solver = solver;
    Controller c = MakeController(plant, spec, config, extended ? extended : &manifest, base);
    r.ensemble = c.ensemble;
    r.num_models = static_cast<int>(std::count(c.constrained.begin(), c.constrained.end(), true));
    ClosedLoopCallbacks cb;
    cb.schedule_nominal = c.schedule_nominal;
    const ClosedLoopResult run = RunClosedLoop(plant, spec, c.nmpc.get(), cb);
    r.metrics = run.metrics;
    if (!o.runs_dir.empty()) {
      WriteRunFiles(o.runs_dir / name, spec, r.controller, r.solver, c.ensemble, run);
    }
  } catch (const std::exception& e) {
    r.error = e.what();
  }
  if (o.progress) {
    char line[256];
    if (r.error.empty()) {
      std::snprintf(line, sizeof line,
                    "%-26s %2d models  mean %8.3f ms  p99 %8.3f ms  max %8.3f ms  violations %d",
                    name.c_str(), r.num_models, r.metrics.solve_time_mean_ms,
                    r.metrics.solve_time_p99_ms, r.metrics.solve_time_max_ms,
                    r.metrics.violation_samples);
    } else {
      std::snprintf(line, sizeof line, "%-26s error: %.200s", name.c_str(), r.error.c_str());
    }
    o.progress(line);
  }
  return r;
}

// A manifest with `per_zone - 1` further pairs per zone ("zone<z>_alt<i>"), made of the zone
// fronts' next-best members (by validation loss), for ensembles beyond one pair per zone.
narx::ModelsManifest WithAlternatives(const narx::ModelsManifest& manifest, int per_zone,
                                      std::vector<std::string>* extra) {
  narx::ModelsManifest m = manifest;
  const auto& zones = manifest.controllers.at("RNMPC_MZ").zones;
  selection::SelectNominalOptions rank;
  rank.min_complexity = 3;
  rank.max_loss_ratio = 1e6;  // rank by loss only; the ensemble wants different structures
  for (const auto& [zone, pair_name] : zones) {
    const narx::ManifestPair& pair = manifest.pairs.at(pair_name);
    std::map<std::string, std::vector<int>> options;
    for (const auto& [out, model] : pair.models) {
      const sr::ParetoFront front = sr::ReadFront(manifest.ResolveFront(model.front));
      const int chosen =
          front.members[sr::SelectMember(front, model.select, model.front)].complexity;
      for (int c :
           selection::RankedComplexities(front, rank, static_cast<int>(front.members.size()))) {
        if (c != chosen) options[out].push_back(c);
      }
      if (static_cast<int>(options[out].size()) < per_zone - 1) {
        throw Error(manifest.source + ": front " + model.front + " has too few members for " +
                    std::to_string(per_zone) + " models per zone");
      }
    }
    for (int i = 0; i < per_zone - 1; ++i) {
      narx::ManifestPair alt = pair;
      for (auto& [out, model] : alt.models)
        model.select = sr::MemberSelection::Complexity(options[out][i]);
      const std::string name = "zone" + std::to_string(zone) + "_alt" + std::to_string(i + 1);
      m.pairs[name] = alt;
      extra->push_back(name);
    }
  }
  return m;
}

std::string Fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string EnsembleName(const std::vector<int>& zones) {
  std::string s;
  for (int z : zones) s += (s.empty() ? "" : ",") + std::to_string(z);
  return s;
}

bool IsBuiltin(const std::string& id) {
  const auto& ids = BuiltinScenarioIds();
  return std::find(ids.begin(), ids.end(), id) != ids.end();
}

// Sums and extremes over a run's segments for the comparison table.
struct Tracking {
  double iae[2] = {0, 0};
  int settling[2] = {0, 0};   // worst settling over set-point segments; -1: one never settled
  double offset[2] = {0, 0};  // largest |final offset| over segments
};

Tracking TrackingOf(const RunMetrics& m) {
  Tracking t;
  for (const auto& seg : m.segments) {
    for (int i = 0; i < 2; ++i) {
      t.iae[i] += seg.iae[i];
      t.offset[i] = std::max(t.offset[i], std::abs(seg.final_offset[i]));
      if (seg.event != "setpoint" || t.settling[i] < 0) continue;
      t.settling[i] =
          seg.settling_samples[i] < 0 ? -1 : std::max(t.settling[i], seg.settling_samples[i]);
    }
  }
  return t;
}

nlohmann::json RunJson(const BenchRun& r) {
  nlohmann::json j = {{"name", r.name},
                      {"scenario", r.scenario},
                      {"controller", r.controller},
                      {"solver", r.solver},
                      {"ensemble", r.ensemble},
                      {"num_models", r.num_models},
                      {"constraint_correction", r.constraint_correction}};
  if (!r.error.empty()) {
    j["error"] = r.error;
    return j;
  }
  const auto& m = r.metrics;
  j["solve_time_ms"] = {{"mean", m.solve_time_mean_ms},
                        {"median", m.solve_time_median_ms},
                        {"p99", m.solve_time_p99_ms},
                        {"max", m.solve_time_max_ms}};
  j["sqp_iterations_mean"] = m.sqp_iterations_mean;
  j["qp_iterations_mean"] = m.qp_iterations_mean;
  j["fallbacks"] = m.fallbacks;
  j["violation_samples"] = m.violation_samples;
  j["worst_violation_m"] = m.worst_violation_m;
  j["min_margin_m"] = m.min_margin_m;
  j["total_cost"] = m.total_cost;
  const Tracking t = TrackingOf(m);
  j["iae"] = {t.iae[0], t.iae[1]};
  j["settling_samples_max"] = {t.settling[0], t.settling[1]};
  j["final_offset_max_abs"] = {t.offset[0], t.offset[1]};
  return j;
}

}  // namespace

bool BenchSuiteOptions::IsValid(std::string* error) const {
  for (const auto& s : scenarios) {
    if (!IsBuiltin(s))
      return Fail(error, "bench.scenarios: must be built-in scenarios (got '" + s + "')");
  }
  for (const auto& s : comparison_scenarios) {
    if (!IsBuiltin(s))
      return Fail(error,
                  "bench.comparison_scenarios: must be built-in scenarios (got '" + s + "')");
  }
  if (!IsBuiltin(ensemble_scenario)) {
    return Fail(error, "bench.ensemble_scenario: must be a built-in scenario (got '" +
                           ensemble_scenario + "')");
  }
  for (const auto& e : comparison_ensembles) {
    if (e.empty())
      return Fail(error, "bench.comparison_ensembles: must not hold an empty ensemble");
    for (int z : e) {
      if (z < 1 || z > 4)
        return Fail(error, "bench.comparison_ensembles: zones must be 1..4 (got " +
                               std::to_string(z) + ")");
    }
  }
  if (!comparison_scenarios.empty() && constraint_forms.empty()) {
    return Fail(error,
                "bench.constraint_forms: must not be empty when comparison_scenarios is not");
  }
  for (int n : ensemble_sizes) {
    if (!(n >= 1 && (n <= 4 || n % 4 == 0))) {
      return Fail(error, "bench.ensemble_sizes: must be 1..4 or a multiple of 4 (got " +
                             std::to_string(n) + ")");
    }
  }
  return true;
}

namespace {

// The timing table: every scenario x controller x solver.
void RunTimingTable(const esp::Model& plant, const narx::ModelsManifest& manifest,
                    const BenchSuiteOptions& o, BenchReport* report) {
  for (const auto& s : o.scenarios) {
    for (ControllerKind kind : o.controllers) {
      for (NlpSolver solver : o.solvers) {
        ControllerConfig cfg;
        cfg.kind = kind;
        const std::string name = "s" + s + "_" + ToString(kind) + "_" + ToString(solver);
        report->timing.push_back(RunOne(plant, manifest, name, s, cfg, solver, o));
      }
    }
  }
}

// "cmp_s<scenario>_<controller>[_z<zones>]_<form>", the run's folder name.
std::string ComparisonRunName(const std::string& scenario, ControllerKind kind,
                              const std::vector<int>& ensemble, ConstraintCorrection form) {
  std::string name = "cmp_s" + scenario + "_" + ToString(kind);
  if (kind == ControllerKind::kRnmpcMz) {
    name += "_z";
    for (int z : ensemble) name += std::to_string(z);
  }
  return name + "_" + ToString(form);
}

// The paper's comparison: every comparison scenario x controller x constraint form (our SQP),
// RNMPC_MZ once per comparison ensemble in the sweep scenarios (the full ensemble elsewhere).
void RunComparison(const esp::Model& plant, const narx::ModelsManifest& manifest,
                   const BenchSuiteOptions& o, BenchReport* report) {
  std::optional<narx::ModelsManifest> calibrated;
  if (!o.calibrated_models.empty()) calibrated = narx::ReadManifest(o.calibrated_models);
  for (const auto& s : o.comparison_scenarios) {
    if (calibrated) {
      // The calibrated RNMPC_MZ (its manifest's back-offs and estimator) beside the paper's four.
      ControllerConfig cfg;
      cfg.kind = ControllerKind::kRnmpcMz;
      report->comparison.push_back(RunOne(plant, manifest, "s" + s + "_RNMPC_MZ_CAL", s, cfg,
                                          NlpSolver::kSqp, o, &*calibrated,
                                          ConstraintCorrection::kNone, "RNMPC_MZ_CAL"));
    }
    const bool sweep =
        std::find(o.ensemble_sweep_scenarios.begin(), o.ensemble_sweep_scenarios.end(), s) !=
        o.ensemble_sweep_scenarios.end();
    for (ControllerKind kind : o.controllers) {
      std::vector<std::vector<int>> ensembles = {{1, 2, 3, 4}};
      if (kind == ControllerKind::kRnmpcMz && sweep) ensembles = o.comparison_ensembles;
      for (const auto& ensemble : ensembles) {
        for (ConstraintCorrection form : o.constraint_forms) {
          ControllerConfig cfg;
          cfg.kind = kind;
          cfg.ensemble = ensemble;
          report->comparison.push_back(RunOne(plant, manifest,
                                              ComparisonRunName(s, kind, ensemble, form), s, cfg,
                                              NlpSolver::kSqp, o, nullptr, form));
        }
      }
    }
  }
}

// RNMPC_MZ against the ensemble size; sizes above 4 add alternative members of the zone fronts
// (a size that cannot be made is reported with its error, not dropped).
void RunEnsembleSweep(const esp::Model& plant, const narx::ModelsManifest& manifest,
                      const BenchSuiteOptions& o, BenchReport* report) {
  for (int n : o.ensemble_sizes) {
    ControllerConfig cfg;
    cfg.kind = ControllerKind::kRnmpcMz;
    cfg.ensemble.clear();
    for (int z = 1; z <= std::min(n, 4); ++z) cfg.ensemble.push_back(z);
    const std::string name = "ens" + std::to_string(n) + "_RNMPC_MZ_sqp";
    if (n <= 4) {
      report->ensemble.push_back(
          RunOne(plant, manifest, name, o.ensemble_scenario, cfg, NlpSolver::kSqp, o));
      continue;
    }
    try {
      const narx::ModelsManifest extended =
          WithAlternatives(manifest, n / 4, &cfg.constraint_pairs);
      report->ensemble.push_back(
          RunOne(plant, manifest, name, o.ensemble_scenario, cfg, NlpSolver::kSqp, o, &extended));
    } catch (const std::exception& e) {
      BenchRun r;
      r.name = name;
      r.scenario = o.ensemble_scenario;
      r.controller = "RNMPC_MZ";
      r.solver = "sqp";
      r.error = e.what();
      report->ensemble.push_back(r);
    }
  }
}

// One row per manifest model: the selected member of its front and how the search ended.
void CollectFits(const narx::ModelsManifest& manifest, BenchReport* report) {
  for (const auto& [pair_name, pair] : manifest.pairs) {
    for (const auto& [out, model] : pair.models) {
      FitRow row;
      row.pair = pair_name;
      row.output = out;
      row.front = model.front;
      row.zone = pair.zone;
      const sr::ParetoFront front = sr::ReadFront(manifest.ResolveFront(model.front));
      const auto& m = front.members[sr::SelectMember(front, model.select, model.front)];
      row.complexity = m.complexity;
      row.loss = m.loss;
      row.validation_loss = m.validation_loss;
      row.equation = sr::ToInfix(m.expr, front.features);
      const std::string file = manifest.ResolveFront(model.front).string();
      const JsonReader search(front.search, file, "search");
      row.status = search.String("status", "");
      row.evaluations = search.Integer("evaluations", 0, 0, std::numeric_limits<long long>::max());
      row.iterations = search.Int("iterations", 0, 0, std::numeric_limits<int>::max());
      row.time_budget_s = JsonReader(front.options, file, "options")
                              .Number("timeout_in_seconds", row.time_budget_s);
      report->fits.push_back(row);
    }
  }
}

}  // namespace

BenchReport RunBenchSuite(const esp::Model& plant, const narx::ModelsManifest& manifest,
                          const BenchSuiteOptions& o) {
  std::string error;
  if (!o.IsValid(&error)) throw Error(error);
  const auto t0 = std::chrono::steady_clock::now();
  BenchReport report;
  report.load_average_start = LoadAverage();
  RunTimingTable(plant, manifest, o, &report);
  RunComparison(plant, manifest, o, &report);
  RunEnsembleSweep(plant, manifest, o, &report);
  CollectFits(manifest, &report);
  report.load_average_end = LoadAverage();
  report.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

nlohmann::json BenchJson(const BenchReport& r) {
  nlohmann::json j = {
      {"schema", "srmpc.bench"},
      {"schema_version", 1},
      {"producer", kProducer},
      {"wall_s", r.wall_s},
      {"load_average", {{"start", r.load_average_start}, {"end", r.load_average_end}}},
      {"timing", nlohmann::json::array()},
      {"comparison", nlohmann::json::array()},
      {"ensemble", nlohmann::json::array()},
      {"fits", nlohmann::json::array()}};
  for (const auto& run : r.timing) j["timing"].push_back(RunJson(run));
  for (const auto& run : r.comparison) j["comparison"].push_back(RunJson(run));
  for (const auto& run : r.ensemble) j["ensemble"].push_back(RunJson(run));
  for (const auto& f : r.fits) {
    j["fits"].push_back({{"pair", f.pair},
                         {"output", f.output},
                         {"front", f.front},
                         {"zone", f.zone},
                         {"complexity", f.complexity},
                         {"loss", Num(f.loss)},
                         {"validation_loss", Num(f.validation_loss)},
                         {"equation", f.equation},
                         {"status", f.status},
                         {"evaluations", f.evaluations},
                         {"iterations", f.iterations},
                         {"time_budget_s", f.time_budget_s}});
  }
  return j;
}

namespace {

void TimingTable(const BenchReport& r, std::ostream& md) {
  md << "## Solve time per controller iteration\n\n"
     << "Scenario, controller and solver as in docs/scenarios.md; times are wall-clock per "
        "controller "
        "iteration; speed-up = NMPC_MM (same scenario, sqp) mean / this mean.\n\n"
     << "| scenario | controller | solver | models | mean ms | median ms | p99 ms | max ms | "
        "speed-up vs NMPC_MM | SQP it. | QP it. | violations | fallbacks |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  std::map<std::string, double> mm_mean;
  for (const auto& run : r.timing) {
    if (run.error.empty() && run.controller == "NMPC_MM" && run.solver == "sqp") {
      mm_mean[run.scenario] = run.metrics.solve_time_mean_ms;
    }
  }
  for (const auto& run : r.timing) {
    md << "| " << run.scenario << " | " << run.controller << " | " << run.solver << " | ";
    if (!run.error.empty()) {
      md << "- | error: " << run.error.substr(0, 120) << " | | | | | | | | |\n";
      continue;
    }
    const auto& m = run.metrics;
    const auto it = mm_mean.find(run.scenario);
    const std::string speedup = it != mm_mean.end() && m.solve_time_mean_ms > 0
                                    ? Fmt("%.1f x", it->second / m.solve_time_mean_ms)
                                    : "-";
    md << run.num_models << " | " << Fmt("%.3f", m.solve_time_mean_ms) << " | "
       << Fmt("%.3f", m.solve_time_median_ms) << " | " << Fmt("%.3f", m.solve_time_p99_ms) << " | "
       << Fmt("%.3f", m.solve_time_max_ms) << " | " << speedup << " | "
       << Fmt("%.2f", m.sqp_iterations_mean) << " | " << Fmt("%.1f", m.qp_iterations_mean) << " | "
       << m.violation_samples << " | " << m.fallbacks << " |\n";
  }
}

void ComparisonTable(const BenchReport& r, std::ostream& md) {
  md << "\n## The paper's comparison: scenario x controller x constraint form\n\n"
     << "Our SQP. Constraint form `none`: each constraint model's own prediction (the paper's); "
        "`own`: each model corrected by its own offset filter. Violations, worst violation and "
        "min margin are the plant's (in H, against the envelope in force). IAE summed over the "
        "run's segments [m x samples, m3/h x samples]; settling: worst 2 % settling over the "
        "set-point segments (n.s. = one never settled); offset: largest |final offset| over "
        "segments. Total cost on the one cost scaling every controller shares. RNMPC_MZ_CAL: "
        "RNMPC_MZ {1,2,3,4} with a calibrated manifest's back-offs and disturbance estimator "
        "(`srmpc calibrate`).\n\n"
     << "| scenario | controller | ensemble | form | violations | worst m | min margin m | IAE H "
        "| "
        "IAE q_c | settling H/q_c | offset H m | offset q_c m3/h | total cost | mean ms | p99 ms "
        "| fallbacks |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  const auto settle = [](int n) { return n < 0 ? std::string("n.s.") : std::to_string(n); };
  // A violation far below a millimetre (an exact model riding the limit) must not print as 0.
  const auto small = [](double v) {
    return v == 0 || std::abs(v) >= 1e-3 ? Fmt("%.3f", v) : Fmt("%.1e", v);
  };
  for (const auto& run : r.comparison) {
    const std::string ens = run.controller == "RNMPC_MZ" ? EnsembleName(run.ensemble) : "-";
    md << "| " << run.scenario << " | " << run.controller << " | " << ens << " | "
       << run.constraint_correction << " | ";
    if (!run.error.empty()) {
      md << "error: " << run.error.substr(0, 120) << " | | | | | | | | | | | |\n";
      continue;
    }
    const auto& m = run.metrics;
    const Tracking t = TrackingOf(m);
    md << m.violation_samples << " | " << small(m.worst_violation_m) << " | "
       << small(m.min_margin_m) << " | " << Fmt("%.1f", t.iae[0]) << " | " << Fmt("%.2f", t.iae[1])
       << " | " << settle(t.settling[0]) << "/" << settle(t.settling[1]) << " | "
       << Fmt("%.3f", t.offset[0]) << " | " << Fmt("%.4f", t.offset[1]) << " | "
       << Fmt("%.1f", m.total_cost) << " | " << Fmt("%.3f", m.solve_time_mean_ms) << " | "
       << Fmt("%.3f", m.solve_time_p99_ms) << " | " << m.fallbacks << " |\n";
  }
}

void EnsembleTable(const BenchReport& r, std::ostream& md) {
  md << "\n## RNMPC_MZ solve time against ensemble size\n\n"
     << "| models | zones | mean ms | p99 ms | max ms | violations | min margin m |\n"
     << "|---|---|---|---|---|---|---|\n";
  for (const auto& run : r.ensemble) {
    std::string zones;
    for (int z : run.ensemble) zones += (zones.empty() ? "" : ",") + std::to_string(z);
    if (!run.error.empty()) {
      md << "| " << run.name << " | " << zones << " | error: " << run.error.substr(0, 120)
         << " | | | | |\n";
      continue;
    }
    const auto& m = run.metrics;
    md << "| " << run.num_models << " | " << zones << " | " << Fmt("%.3f", m.solve_time_mean_ms)
       << " | " << Fmt("%.3f", m.solve_time_p99_ms) << " | " << Fmt("%.3f", m.solve_time_max_ms)
       << " | " << m.violation_samples << " | " << Fmt("%.3f", m.min_margin_m) << " |\n";
  }
}

void FitsTable(const BenchReport& r, std::ostream& md) {
  md << "\n## SR models (selected members of the shipped fronts)\n\n"
     << "| pair | output | zone | complexity | train MSE | validation MSE | search | budget s | "
        "equation |\n"
     << "|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& f : r.fits) {
    md << "| " << f.pair << " | " << f.output << " | " << f.zone << " | " << f.complexity << " | "
       << Fmt("%.3g", f.loss) << " | " << Fmt("%.3g", f.validation_loss) << " | " << f.status
       << " | " << Fmt("%.0f", f.time_budget_s) << " | `" << f.equation << "` |\n";
  }
}

}  // namespace

std::string BenchMarkdown(const BenchReport& r) {
  std::ostringstream md;
  TimingTable(r, md);
  if (!r.comparison.empty()) ComparisonTable(r, md);
  EnsembleTable(r, md);
  FitsTable(r, md);
  md << "\nWall time " << Fmt("%.1f", r.wall_s) << " s; 1-minute load average "
     << Fmt("%.2f", r.load_average_start) << " at the start, " << Fmt("%.2f", r.load_average_end)
     << " at the end.\n";
  return md.str();
}

}  // namespace srmpc::results
