// Training data for the search: a feature-major matrix X, a target y and the names.
//
// Two sources: any CSV file with a header row (`LoadCsvSplits`), and a dataset folder written
// by srmpc's narx module (`LoadDatasetDir`, layout documented in docs/sr_engine.md):
//   DIR/dataset.json  {"schema": "srmpc.dataset", "splits": {"train": "train.csv",
//                      "validation": "validation.csv", "test": "test.csv"},
//                      "outputs": ["H", "qc"], "scaler": {...}, "variables": ...}
//   DIR/train.csv ... with regressor columns (H_t1, f_t0, ...) and target columns (H_t0, ...).
// When fitting target T from a folder, the features are every column except the "<output>_t0"
// columns of all outputs (the current-time targets).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "srmpc/common/csv.h"
#include "srmpc/sr_engine/interpreter.h"

namespace srmpc::sr {

struct Dataset {
  std::string source;  // file name, for messages
  std::vector<std::string> feature_names;
  std::string target_name;
  std::int64_t rows = 0;
  std::vector<double> x;  // feature-major: x[f * rows + i]
  std::vector<double> y;

  int features() const { return static_cast<int>(feature_names.size()); }
  DataView view() const { return DataView{x.data(), rows, features(), rows}; }
  // Row i as a contiguous vector (for single-row evaluation).
  std::vector<double> Row(std::int64_t i) const;
};

// Builds a dataset from a CSV table. `features` empty = every column except the target.
// Throws srmpc::Error for an unknown target or feature, or a non-finite value (naming file,
// line and column).
Dataset DatasetFromTable(const CsvTable& table, const std::string& target,
                         const std::vector<std::string>& features);
// Builds a dataset from columns already in memory (tests, benchmarks).
Dataset MakeDataset(const std::vector<std::vector<double>>& columns, const std::vector<double>& y,
                    std::vector<std::string> names = {});

struct DatasetBundle {
  Dataset train;
  std::optional<Dataset> validation;
  nlohmann::json metadata = nlohmann::json::object();  // written into the front's "dataset"
};

// Reads train (and optionally validation) CSV files.
DatasetBundle LoadCsvSplits(const std::filesystem::path& train,
                            const std::optional<std::filesystem::path>& validation,
                            const std::string& target, const std::vector<std::string>& features);
// Reads a dataset folder (see above); the validation split is used when listed and present.
DatasetBundle LoadDatasetDir(const std::filesystem::path& dir, const std::string& target);

}  // namespace srmpc::sr
