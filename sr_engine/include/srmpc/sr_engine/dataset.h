// Training data for the search: a feature-major matrix X, a target y and the names.
//
// Sources: any CSV file with a header row (`LoadCsvSplits`), or columns in memory
// (`MakeDataset`). Readers of richer data-set formats (folders with metadata, as other srmpc
// libraries write) build a DatasetBundle from their tables with `DatasetFromTable`.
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

}  // namespace srmpc::sr
