#include "srmpc/sr_engine/dataset.h"

#include <algorithm>
#include <cmath>

#include "srmpc/common/error.h"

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

}  // namespace srmpc::sr
