#include "srmpc/sr_engine/dataset.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "srmpc/common/error.h"
#include "srmpc/common/json_io.h"

namespace srmpc::sr {

std::vector<double> Dataset::Row(std::int64_t i) const {
  std::vector<double> r(features());
  for (int f = 0; f < features(); ++f) r[f] = x[f * rows + i];
  return r;
}

Dataset DatasetFromTable(const CsvTable& table, const std::string& target,
                         const std::vector<std::string>& features) {
  Dataset d;
  d.source = table.source;
  const int t = table.FindColumn(target);
  if (t < 0) {
    std::string cols;
    for (const auto& c : table.columns) cols += (cols.empty() ? "" : ", ") + c;
    throw srmpc::Error(table.source + ": unknown target column '" + target + "' (columns: " + cols +
                       ")");
  }
  std::vector<int> idx;
  if (features.empty()) {
    for (int c = 0; c < static_cast<int>(table.columns.size()); ++c) {
      if (c != t) idx.push_back(c);
    }
  } else {
    for (const auto& f : features) {
      const int c = table.FindColumn(f);
      if (c < 0) throw srmpc::Error(table.source + ": unknown feature column '" + f + "'");
      if (c == t)
        throw srmpc::Error(table.source + ": the target '" + target + "' cannot also be a feature");
      idx.push_back(c);
    }
  }
  if (idx.empty()) throw srmpc::Error(table.source + ": no feature columns besides the target");
  if (table.rows.empty()) throw srmpc::Error(table.source + ": no data rows");
  d.rows = static_cast<std::int64_t>(table.rows.size());
  d.target_name = target;
  for (int c : idx) d.feature_names.push_back(table.columns[c]);
  d.x.resize(idx.size() * d.rows);
  d.y.resize(d.rows);
  std::vector<int> used = idx;
  used.push_back(t);
  for (std::int64_t i = 0; i < d.rows; ++i) {
    const auto& row = table.rows[i];
    for (int c : used) {
      if (!std::isfinite(row[c])) {
        const int line = i < static_cast<std::int64_t>(table.line_numbers.size())
                             ? table.line_numbers[i]
                             : static_cast<int>(i) + 2;
        throw srmpc::Error(table.source + ":" + std::to_string(line) + ":" + std::to_string(c + 1) +
                           ": non-finite value in column '" + table.columns[c] + "'");
      }
    }
    for (std::size_t f = 0; f < idx.size(); ++f) d.x[f * d.rows + i] = row[idx[f]];
    d.y[i] = row[t];
  }
  return d;
}

Dataset MakeDataset(const std::vector<std::vector<double>>& columns, const std::vector<double>& y,
                    std::vector<std::string> names) {
  Dataset d;
  d.source = "memory";
  d.rows = static_cast<std::int64_t>(y.size());
  for (std::size_t f = 0; f < columns.size(); ++f) {
    if (static_cast<std::int64_t>(columns[f].size()) != d.rows) {
      throw srmpc::Error("MakeDataset: column " + std::to_string(f) + " has the wrong length");
    }
    std::string name(1, 'x');
    name += std::to_string(f);
    d.feature_names.push_back(f < names.size() ? names[f] : name);
    d.x.insert(d.x.end(), columns[f].begin(), columns[f].end());
  }
  d.y = y;
  d.target_name = "y";
  for (double v : d.x) {
    if (!std::isfinite(v)) throw srmpc::Error("MakeDataset: non-finite feature value");
  }
  for (double v : d.y) {
    if (!std::isfinite(v)) throw srmpc::Error("MakeDataset: non-finite target value");
  }
  return d;
}

namespace {

CsvTable ReadTable(const std::filesystem::path& p) {
  CsvReadOptions o;
  o.allow_non_finite = true;  // we report NaN with the column name ourselves
  return ReadCsv(p, o);
}

}  // namespace

DatasetBundle LoadCsvSplits(const std::filesystem::path& train,
                            const std::optional<std::filesystem::path>& validation,
                            const std::string& target, const std::vector<std::string>& features) {
  DatasetBundle b;
  b.train = DatasetFromTable(ReadTable(train), target, features);
  if (validation) {
    b.validation = DatasetFromTable(ReadTable(*validation), target, b.train.feature_names);
  }
  b.metadata = {
      {"source", "csv"},
      {"train", train.string()},
      {"validation", validation ? nlohmann::json(validation->string()) : nlohmann::json()},
      {"target", target},
      {"features", b.train.feature_names},
      {"n_train", b.train.rows},
      {"n_validation", b.validation ? b.validation->rows : 0}};
  return b;
}

DatasetBundle LoadDatasetDir(const std::filesystem::path& dir, const std::string& target) {
  const auto meta_path = dir / "dataset.json";
  if (!std::filesystem::exists(meta_path)) {
    throw srmpc::Error(dir.string() + ": not a dataset folder (no dataset.json)");
  }
  const nlohmann::json meta = ReadJsonFile(meta_path);
  const std::string where = meta_path.string();
  if (!meta.is_object()) throw srmpc::Error(where + ": expected a JSON object");
  if (meta.contains("schema") && meta["schema"] != "srmpc.dataset") {
    throw srmpc::Error(where + ": schema is " + meta["schema"].dump() +
                       ", expected \"srmpc.dataset\"");
  }
  if (!meta.contains("splits") || !meta["splits"].is_object()) {
    throw srmpc::Error(where + ": missing object 'splits'");
  }
  const auto& splits = meta["splits"];
  if (!splits.contains("train") || !splits["train"].is_string()) {
    throw srmpc::Error(where + ": 'splits.train' must name the training CSV");
  }
  const auto train_path = dir / splits["train"].get<std::string>();
  const CsvTable train_table = ReadTable(train_path);
  // Exclude every current-time target column "<output>_t0"; without "outputs", exclude columns
  // ending in "_t0" other than the target.
  std::set<std::string> excluded;
  if (meta.contains("outputs") && meta["outputs"].is_array()) {
    for (const auto& o : meta["outputs"]) {
      if (o.is_string()) excluded.insert(o.get<std::string>() + "_t0");
    }
  } else {
    for (const auto& c : train_table.columns) {
      if (c.size() > 3 && c.compare(c.size() - 3, 3, "_t0") == 0) excluded.insert(c);
    }
  }
  if (train_table.FindColumn(target) < 0) {
    throw srmpc::Error(train_path.string() + ": unknown target column '" + target + "'");
  }
  std::vector<std::string> features;
  for (const auto& c : train_table.columns) {
    if (c != target && !excluded.count(c)) features.push_back(c);
  }
  DatasetBundle b;
  b.train = DatasetFromTable(train_table, target, features);
  if (splits.contains("validation") && splits["validation"].is_string()) {
    const auto vp = dir / splits["validation"].get<std::string>();
    if (std::filesystem::exists(vp)) {
      const CsvTable vt = ReadTable(vp);
      // A split may be header-only (e.g. stratified splits with a zero fraction): no validation.
      if (!vt.rows.empty()) b.validation = DatasetFromTable(vt, target, features);
    }
  }
  b.metadata = {{"source", "dataset_dir"},
                {"dir", dir.string()},
                {"target", target},
                {"features", features},
                {"n_train", b.train.rows},
                {"n_validation", b.validation ? b.validation->rows : 0},
                {"scaler", meta.contains("scaler") ? meta["scaler"] : nlohmann::json()},
                {"dataset_json", meta}};
  return b;
}

}  // namespace srmpc::sr
