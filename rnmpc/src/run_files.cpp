#include "srmpc/rnmpc/run_files.h"

#include <cmath>

#include "srmpc/common/atomic_file.h"
#include "srmpc/common/csv.h"
#include "srmpc/common/error.h"
#include "srmpc/common/json_io.h"
#include "srmpc/common/output_guard.h"

namespace srmpc::rnmpc {

const std::vector<std::string>& SampleCsvColumns() {
  static const std::vector<std::string> columns = {"k",
                                                   "t_s",
                                                   "H_sp_m",
                                                   "qc_sp_m3h",
                                                   "f_cmd_Hz",
                                                   "zc_cmd",
                                                   "f_applied_Hz",
                                                   "zc_applied",
                                                   "H_m",
                                                   "qc_m3h",
                                                   "H_meas_m",
                                                   "qc_meas_m3h",
                                                   "H_nominal_m",
                                                   "qc_nominal_m3h",
                                                   "H_lower_m",
                                                   "H_upper_m",
                                                   "margin_m",
                                                   "solve_time_ms",
                                                   "sqp_iterations",
                                                   "qp_iterations",
                                                   "status",
                                                   "fallback",
                                                   "stage_cost"};
  return columns;
}

void WriteRunFiles(const std::filesystem::path& dir, const ScenarioSpec& spec,
                   const std::string& controller, const std::string& solver,
                   const std::vector<int>& ensemble, const ClosedLoopResult& result) {
  // All three files or none: each is staged beside its target (AtomicFileSet), and a folder
  // created here is removed again when the set cannot be written.
  CheckOutputTarget(dir, OutputKind::kFolder, "output folder");
  std::error_code ec;
  const bool existed = std::filesystem::exists(dir, ec);
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error("cannot create output folder '" + dir.string() + "': " + ec.message());
  CleanupRegistration created_dir;  // an interrupted run removes a folder it made
  if (!existed) created_dir = CleanupRegistration(dir, CleanupKind::kEmptyDir);
  try {
    AtomicFileSet files;
    auto& s = files.Add(dir / "samples.csv");
    const auto& cols = SampleCsvColumns();
    for (size_t i = 0; i < cols.size(); ++i) s << (i ? "," : "") << cols[i];
    for (const auto& name : result.trace_models) s << ",H_pred_" << name << ",qc_pred_" << name;
    s << '\n';
    for (const auto& r : result.records) {
      s << r.k;
      for (double v : {r.t_s, r.setpoint[0], r.setpoint[1], r.commanded.f_Hz, r.commanded.zc,
                       r.applied.f_Hz, r.applied.zc, r.y_plant[0], r.y_plant[1], r.y_measured[0],
                       r.y_measured[1], r.y_nominal[0], r.y_nominal[1], r.band_lower_m,
                       r.band_upper_m, r.margin_m, r.solve_time_ms}) {
        s << ',' << FormatNumber(v);
      }
      s << ',' << r.sqp_iterations << ',' << r.qp_iterations << ',' << r.status << ','
        << (r.fallback ? 1 : 0) << ',' << FormatNumber(r.stage_cost);
      // A trace is empty where the model made no prediction (k = 0, fallback).
      for (size_t i = 0; i < r.trace_H_m.size(); ++i) {
        for (double v : {r.trace_H_m[i], r.trace_qc_m3h[i]}) {
          s << ',' << (std::isfinite(v) ? FormatNumber(v) : std::string());
        }
      }
      s << '\n';
    }
    files.Add(dir / "scenario.json", ScenarioToJson(spec).dump(2) + "\n");
    files.Add(dir / "summary.json",
              SummaryJson(spec, controller, solver, ensemble, result.metrics).dump(2) + "\n");
    files.Commit();
  } catch (...) {
    if (!existed) std::filesystem::remove(dir, ec);  // only when still empty
    throw;
  }
}

}  // namespace srmpc::rnmpc
