// Files of a data set, in a folder per output (e.g. OUT/H/):
//   train.csv, validation.csv, test.csv  header = column names (target first), one row per
//                                        target sample, values scaled (or raw, see "values")
//   dataset.json                         schema "srmpc.dataset" v1, see docs/narx.md
// `LoadDatasetDir` (srmpc fit --dataset) reads dataset.json: "splits" (file names relative to
// the folder), "target" ("H_t0"), "outputs" (short names; every "<output>_t0" column is a target,
// never a feature), "features", "scaler" and "values". Every field is read through
// srmpc::JsonReader, so an error names the file and the JSON path.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "srmpc/common/csv.h"
#include "srmpc/common/json_reader.h"
#include "srmpc/narx/dataset.h"
#include "srmpc/narx/output_set.h"
#include "srmpc/narx/scaler.h"
#include "srmpc/sr_engine/dataset.h"

namespace srmpc::narx {

inline constexpr const char* kDatasetSchema = "srmpc.dataset";
// Version 2: the stratified split draws from srmpc::Rng (xoshiro256**; version 1 used
// std::mt19937_64), recorded as "rng". Version 1 folders still load.
inline constexpr int kDatasetSchemaVersion = 2;

// dataset.json of a data-set folder, read strictly (docs/formats.md, "Data-set folder"): the
// schema name and an integer version 1..kDatasetSchemaVersion; "splits" (a "train" file name
// and optional "validation", "test": plain names inside the folder) and a valid "scaler"
// (finite offsets, finite scales > 0) are required; every other documented key is optional but
// checked for its type and range when present ("values" scaled|raw, "target" and "outputs" and
// "features" unique non-empty names with the target not a feature, "split" method and
// fractions, "lags" ny >= 1 / nu >= 0 / first_target_sample >= 0, "sample_time_s" > 0, "rows"
// >= 0, "columns" with unique names). Errors name the file and the field.
struct DatasetMeta {
  nlohmann::json json;  // the document as read
  Scaler scaler;
  bool scaled = true;                   // "values" is "scaled" (the default)
  std::string target;                   // "target" ("" when absent)
  std::vector<std::string> outputs;     // "outputs" (empty when absent)
  std::vector<std::string> features;    // "features" (empty when absent)
  std::string train, validation, test;  // split file names ("" when absent)
};
DatasetMeta DatasetMetaFromJson(const nlohmann::json& j, const std::string& source);
// DIR/dataset.json; a missing file is "DIR: not a dataset folder (no dataset.json)".
DatasetMeta ReadDatasetMeta(const std::filesystem::path& dir);

// The CSV text of the rows `rows` of the data set (scaled or raw as options.store_scaled says).
std::string SplitCsv(const Dataset& dataset, const std::vector<int>& rows);
// dataset.json.
nlohmann::json DatasetJson(const Dataset& dataset);
// Adds "<prefix>/<target>/{train,validation,test}.csv" and ".../dataset.json" to `out`
// (prefix may be empty).
void AddDatasetFiles(const Dataset& dataset, const std::filesystem::path& prefix, OutputSet* out);

// A data set read back from its folder.
struct LoadedDataset {
  std::filesystem::path dir;
  nlohmann::json meta;  // dataset.json, schema checked
  Scaler scaler;
  bool scaled = true;  // values in the CSVs are scaled
  CsvTable train, validation, test;
};

// Throws srmpc::Error (file and field) for a missing or malformed data set.
LoadedDataset ReadDataset(const std::filesystem::path& dir);

// Throws srmpc::Error ("<file>: split.method: must be \"chrono\" ...") unless the data set's
// split is chronological with its rows in time order: what free runs, multi-step losses and
// extrapolation checks need. `purpose` says who needs it ("the free-run validation").
void RequireChronologicalSplit(const JsonReader& dataset_json, const std::string& purpose);
void RequireChronologicalSplit(const LoadedDataset& data, const std::string& purpose);
// lags.first_target_sample of dataset.json: the sample index of the first row (0 when absent).
long FirstTargetSample(const LoadedDataset& data);

// The training data of target `target` (e.g. "H_t0") of a data-set folder, for the SR engine:
// the features are every column except the "<output>_t0" columns of all outputs (without
// "outputs", every "_t0" column); the validation split is used when listed, present and not
// empty. The bundle's metadata (source "dataset_dir") carries the folder's dataset.json under
// "dataset_json" (its scaler included: the one copy a front stores). Throws
// srmpc::Error naming the file for a missing folder, a malformed dataset.json or an unknown target.
sr::DatasetBundle LoadDatasetDir(const std::filesystem::path& dir, const std::string& target);

}  // namespace srmpc::narx
