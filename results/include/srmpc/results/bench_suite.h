// The paper's result tables reproduced in one run on one machine (`srmpc bench`):
//  * per-iteration solve times for scenarios 1, 1n and 2, every controller, our SQP and the
//    IPOPT peer backend on the same NLP, with speed-ups against NMPC_MM;
//  * the paper's comparison: scenarios 1, 1n, 2, 3, 3t x controller (x ensemble for RNMPC_MZ)
//    x constraint form, with violations, margins, tracking, total cost and solve times;
//  * solve time against ensemble size for RNMPC_MZ (1, 2, 3, 4 zone pairs, then 8 and 16 models
//    made of further Pareto members of the zone fronts);
//  * the SR fits behind the shipped models (per output and zone: complexity, losses, budget).
// Every run also writes its run folder, so `srmpc report` can render the same runs.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "srmpc/esp_model/model.h"
#include "srmpc/narx/manifest.h"
#include "srmpc/rnmpc/controllers.h"
#include "srmpc/rnmpc/metrics.h"
#include "srmpc/rnmpc/nmpc.h"

namespace srmpc::results {

struct BenchSuiteOptions {
  std::vector<std::string> scenarios = {"1", "1n", "2"};  // timing table scenarios
  std::vector<rnmpc::ControllerKind> controllers = {
      rnmpc::ControllerKind::kNmpcMm, rnmpc::ControllerKind::kNmpcSrm,
      rnmpc::ControllerKind::kRnmpcSz, rnmpc::ControllerKind::kRnmpcMz};
  std::vector<rnmpc::NlpSolver> solvers = {rnmpc::NlpSolver::kSqp, rnmpc::NlpSolver::kIpopt};
  std::string ensemble_scenario = "3";                    // the ensemble-size sweep runs this one
  std::vector<int> ensemble_sizes = {1, 2, 3, 4, 8, 16};  // RNMPC_MZ constraint models
  // The paper's comparison, side by side: every comparison scenario x controller x constraint
  // form (our SQP), RNMPC_MZ once per ensemble of `comparison_ensembles` in the scenarios of
  // `ensemble_sweep_scenarios` (full ensemble elsewhere). Empty scenarios: no comparison table.
  std::vector<std::string> comparison_scenarios = {"1", "1n", "2", "3", "3t"};
  std::vector<rnmpc::ConstraintCorrection> constraint_forms = {rnmpc::ConstraintCorrection::kNone,
                                                               rnmpc::ConstraintCorrection::kOwn};
  std::vector<std::string> ensemble_sweep_scenarios = {"3", "3t"};
  std::vector<std::vector<int>> comparison_ensembles = {{1}, {1, 2}, {1, 2, 3}, {1, 2, 3, 4}};
  std::filesystem::path runs_dir;  // each run's files go to runs_dir/<name>/ (empty: not written)
  // A calibrated manifest (srmpc calibrate) whose RNMPC_MZ runs in every comparison scenario
  // as RNMPC_MZ_CAL, beside the paper's controllers (empty: none).
  std::filesystem::path calibrated_models;
  std::function<void(const std::string&)> progress;  // one line per finished run

  bool IsValid(std::string* error) const;
};

struct BenchRun {
  std::string name;  // "s2_RNMPC_MZ_sqp", also the run folder's name
  std::string scenario, controller, solver;
  std::string constraint_correction = "none";
  std::vector<int> ensemble;
  int num_models = 0;  // constraint models (RNMPC_MZ's cost-only scheduled zones not counted)
  rnmpc::RunMetrics metrics;
  std::string error;  // non-empty when the run could not be made (metrics then empty)
};

struct FitRow {
  std::string pair, output, front;  // manifest pair, output, front file as in the manifest
  int zone = 0;
  int complexity = 0;
  double loss = 0, validation_loss = 0;  // z-scored MSE of the selected member
  std::string equation;                  // infix on the dataset's feature names
  std::string status;                    // the search's status (e.g. "timeout")
  long long evaluations = 0;
  int iterations = 0;
  double time_budget_s = 0;  // timeout_in_seconds of the fit (0: none)
};

struct BenchReport {
  std::vector<BenchRun> timing;      // scenarios x controllers x solvers
  std::vector<BenchRun> comparison;  // scenarios x controllers (x ensembles) x constraint forms
  std::vector<BenchRun> ensemble;    // ensemble-size sweep (sqp)
  std::vector<FitRow> fits;
  double wall_s = 0;
  double load_average_start = 0, load_average_end = 0;  // 1-minute load (-1 if unknown)
};

// Throws srmpc::Error for invalid options or a manifest that lacks what the suite needs. Runs
// that fail (e.g. IPOPT not built in) are recorded with their error; the suite goes on.
BenchReport RunBenchSuite(const esp::Model& plant_model, const narx::ModelsManifest& manifest,
                          const BenchSuiteOptions& options);

nlohmann::json BenchJson(const BenchReport& report);   // bench.json
std::string BenchMarkdown(const BenchReport& report);  // bench.md: the tables

}  // namespace srmpc::results
