// The files of one closed-loop run: the per-sample CSV and summary.json (docs/scenarios.md keys),
// written atomically into the run's output folder.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "srmpc/rnmpc/closed_loop.h"

namespace srmpc::rnmpc {

// Column names of samples.csv, in order.
const std::vector<std::string>& SampleCsvColumns();

// Writes DIR/samples.csv, DIR/summary.json and DIR/scenario.json (the scenario as run).
// Creates DIR if needed. Throws srmpc::Error naming the file on failure; every file is
// written to a temporary name first, so a failure never leaves a half-written one.
void WriteRunFiles(const std::filesystem::path& dir, const ScenarioSpec& spec,
                   const std::string& controller, const std::string& solver,
                   const std::vector<int>& ensemble, const ClosedLoopResult& result);

}  // namespace srmpc::rnmpc
