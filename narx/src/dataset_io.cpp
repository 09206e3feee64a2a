#include "srmpc/narx/dataset_io.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <set>

#include "format.h"
#include "srmpc/common/error.h"
#include "srmpc/common/format.h"
#include "srmpc/common/json_io.h"
#include "srmpc/common/random.h"
#include "srmpc/common/version.h"

namespace srmpc::narx {
namespace fs = std::filesystem;

// The largest row count a data set may declare ("rows", "split.sizes").
constexpr std::int64_t kMaxDatasetRows = std::int64_t{1} << 40;

std::string SplitCsv(const Dataset& d, const std::vector<int>& rows) {
  const auto& cols = d.table.columns;
  std::string s;
  s.reserve(rows.size() * cols.size() * 22 + 64);
  for (size_t j = 0; j < cols.size(); ++j) {
    if (j) s += ',';
    s += cols[j].name;
  }
  s += '\n';
  // Per column scale of the column's variable (the identity when raw values are stored).
  static const VariableScale kIdentity;
  std::vector<const VariableScale*> scales(cols.size(), &kIdentity);
  if (d.options.store_scaled) {
    for (size_t j = 0; j < cols.size(); ++j) scales[j] = &d.scaler.Get(cols[j].variable);
  }
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const int r = rows[i];
    for (size_t j = 0; j < cols.size(); ++j) {
      if (j) s += ',';
      internal::AppendNumber(&s, scales[j]->Scale(d.table.values(r, static_cast<Eigen::Index>(j))),
                             "a data-set split", cols[j].name, i);
    }
    s += '\n';
  }
  return s;
}

namespace {

// "columns" (name, variable, lag, role, unit, meaning of each table column); fills *features
// with the names of the non-target columns.
nlohmann::json ColumnsJson(const Dataset& d, nlohmann::json* features) {
  const auto unit_of = [&](const std::string& var) {
    for (const auto& v : d.variables) {
      if (v.name == var) return v.unit;
    }
    return std::string();
  };
  nlohmann::json columns = nlohmann::json::array();
  for (const auto& c : d.table.columns) {
    std::string role = c.is_target ? "target" : "feature";
    // "t" or "t-2" (built by appending: GCC 12 warns falsely on "-" + std::string).
    std::string at = "t";
    if (c.lag) {
      at += '-';
      at += std::to_string(c.lag);
    }
    std::string meaning = c.variable;
    meaning += c.is_output ? "(" + at + ")" : " in force over the interval ending at " + at;
    columns.push_back({{"name", c.name},
                       {"variable", c.variable},
                       {"lag", c.lag},
                       {"role", role},
                       {"unit", unit_of(c.variable)},
                       {"meaning", meaning}});
    if (!c.is_target) features->push_back(c.name);
  }
  return columns;
}

bool IsOutput(const Dataset& d, const std::string& name) {
  return std::find(d.output_names.begin(), d.output_names.end(), name) != d.output_names.end();
}

// "variables": each source variable with its kind, source column and unit.
nlohmann::json VariablesJson(const Dataset& d) {
  nlohmann::json variables = nlohmann::json::array();
  for (const auto& v : d.variables) {
    variables.push_back({{"name", v.name},
                         {"kind", IsOutput(d, v.name) ? "output" : "input"},
                         {"source_column", v.source_column},
                         {"unit", v.unit}});
  }
  return variables;
}

// "split": method, fractions, sizes and, for a stratified split, its strata.
nlohmann::json SplitJson(const Dataset& d) {
  const auto& so = d.options.split;
  nlohmann::json split = {
      {"method", ToString(so.method)},
      {"fractions", {{"train", so.train}, {"validation", so.validation}, {"test", so.test}}},
      {"sizes",
       {{"train", d.split.train.size()},
        {"validation", d.split.validation.size()},
        {"test", d.split.test.size()}}},
      {"rows_in_time_order", true}};
  if (so.method == SplitMethod::kStratified) {
    std::vector<std::string> strata = d.options.strata_columns;
    if (strata.empty()) {
      for (const auto& v : d.variables) {
        if (!IsOutput(d, v.name)) strata.push_back(v.name + "_t0");
      }
    }
    split["seed"] = so.seed;
    split["bins_per_column"] = so.bins;
    split["strata_columns"] = strata;
    split["strata"] = d.split.num_strata;
  }
  return split;
}

nlohmann::json LagsJson(const Dataset& d) {
  const auto& t = d.table;
  const int first_index = t.sample_index.empty() ? 0 : t.sample_index.front();
  return {{"ny", d.options.narx.ny},
          {"nu", d.options.narx.nu},
          {"cross_output_lags", d.options.narx.cross_output_lags},
          {"input_timing", ToString(d.input_timing)},
          {"first_target_sample", first_index},
          {"definition",
           "<y>_t<j> = y(t-j); <u>_t<j> = the input in force over the interval ending at t-j "
           "(u_t0 produced y(t)). Row r of the table predicts series sample first_target_sample + "
           "r (chronological split: train rows first)."}};
}

}  // namespace

nlohmann::json DatasetJson(const Dataset& d) {
  const auto& t = d.table;
  nlohmann::json features = nlohmann::json::array();
  nlohmann::json columns = ColumnsJson(d, &features);
  // The outputs whose lags appear in this file (target first).
  nlohmann::json outputs = nlohmann::json::array({t.target});
  if (d.options.narx.cross_output_lags) {
    for (const auto& o : d.output_names) {
      if (o != t.target) outputs.push_back(o);
    }
  }
  return {
      {"schema", kDatasetSchema},
      {"schema_version", kDatasetSchemaVersion},
      {"producer", kProducer},
      {"rng", kRngName},
      {"target", t.target + "_t0"},
      {"target_output", t.target},
      {"outputs", outputs},
      {"features", features},
      {"columns", columns},
      {"values", d.options.store_scaled ? "scaled" : "raw"},
      {"splits", {{"train", "train.csv"}, {"validation", "validation.csv"}, {"test", "test.csv"}}},
      {"split", SplitJson(d)},
      {"scaler", d.scaler.ToJson()},
      {"variables", VariablesJson(d)},
      {"lags", LagsJson(d)},
      {"sample_time_s", d.sample_time_s},
      {"rows", t.values.rows()},
      {"source", d.source},
  };
}

void AddDatasetFiles(const Dataset& d, const fs::path& prefix, OutputSet* out) {
  const fs::path dir = prefix / d.table.target;
  out->Add(dir / "train.csv", SplitCsv(d, d.split.train));
  out->Add(dir / "validation.csv", SplitCsv(d, d.split.validation));
  out->Add(dir / "test.csv", SplitCsv(d, d.split.test));
  out->Add(dir / "dataset.json", DatasetJson(d).dump(2) + "\n");
}

namespace {

// A list of names that are non-empty and unique ("features", "outputs").
std::vector<std::string> UniqueNames(const JsonReader& meta, const std::string& key) {
  std::vector<std::string> names = meta.StringArray(key);
  std::set<std::string> seen;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string where = key + "[" + std::to_string(i) + "]";
    if (names[i].empty()) meta.Fail(where, "empty name");
    if (!seen.insert(names[i]).second) meta.Fail(where, "'" + names[i] + "' appears twice");
  }
  return names;
}

// A split file name: a plain file name inside the data-set folder.
std::string SplitFile(const JsonReader& splits, const std::string& key) {
  const std::string name = splits.String(key);
  const fs::path p(name);
  if (name.empty() || p.is_absolute() || p.filename() != p || name == "." || name == "..") {
    splits.Fail(key, "must be a file name inside the data-set folder (got \"" + name + "\")");
  }
  return name;
}

// "split": the method and fractions (each in [0, 1], summing to 1) and the sizes (>= 0).
void CheckSplitObject(const JsonReader& split) {
  const std::string method = split.String("method");
  if (method != "chrono" && method != "stratified") {
    split.Fail("method", "must be \"chrono\" or \"stratified\" (got \"" + method + "\")");
  }
  if (const auto f = split.OptionalObject("fractions")) {
    double sum = 0;
    for (const char* k : {"train", "validation", "test"}) {
      const double v = f->FiniteNumber(k);
      if (v < 0 || v > 1) f->Fail(k, "must be in [0, 1] (got " + FormatNumber(v) + ")");
      sum += v;
    }
    if (std::abs(sum - 1) > 1e-6) f->Fail("the fractions sum to " + FormatNumber(sum) + ", not 1");
  }
  if (const auto sizes = split.OptionalObject("sizes")) {
    for (const char* k : {"train", "validation", "test"}) sizes->Integer(k, 0, kMaxDatasetRows);
  }
}

// The optional keys, each checked for its type and range when present.
void CheckOptionalDatasetKeys(const JsonReader& meta) {
  if (const auto split = meta.OptionalObject("split")) CheckSplitObject(*split);
  if (const auto lags = meta.OptionalObject("lags")) {
    if (lags->Has("ny")) lags->Integer("ny", 1, std::numeric_limits<int>::max());
    if (lags->Has("nu")) lags->Integer("nu", 0, std::numeric_limits<int>::max());
    lags->Integer("first_target_sample", 0, 0, std::numeric_limits<std::int64_t>::max());
  }
  if (meta.Has("sample_time_s")) {
    const double ts = meta.FiniteNumber("sample_time_s");
    if (!(ts > 0)) meta.Fail("sample_time_s", "must be > 0 (got " + FormatNumber(ts) + ")");
  }
  if (meta.Has("rows")) meta.Integer("rows", 0, kMaxDatasetRows);
  if (const auto columns = meta.OptionalArray("columns")) {
    std::set<std::string> names;
    for (const JsonReader& c : columns->Elements()) {
      const std::string name = c.RequireObject().String("name");
      if (name.empty()) c.Fail("name", "empty name");
      if (!names.insert(name).second) c.Fail("name", "'" + name + "' appears twice");
    }
  }
}

}  // namespace

DatasetMeta DatasetMetaFromJson(const nlohmann::json& j, const std::string& source) {
  CheckSchema(j, kDatasetSchema, kDatasetSchemaVersion, source);
  const JsonReader meta(j, source);
  DatasetMeta m;
  m.json = j;
  m.scaler = Scaler::FromJson(meta.Object("scaler"));
  const std::string values = meta.String("values", "scaled");
  if (values != "scaled" && values != "raw") {
    meta.Fail("values", "must be \"scaled\" or \"raw\" (got \"" + values + "\")");
  }
  m.scaled = values == "scaled";
  const JsonReader splits = meta.Object("splits");
  m.train = SplitFile(splits, "train");
  if (splits.Has("validation")) m.validation = SplitFile(splits, "validation");
  if (splits.Has("test")) m.test = SplitFile(splits, "test");
  if (meta.Has("target")) {
    m.target = meta.String("target");
    if (m.target.empty()) meta.Fail("target", "empty name");
  }
  if (meta.Has("outputs")) m.outputs = UniqueNames(meta, "outputs");
  if (meta.Has("features")) m.features = UniqueNames(meta, "features");
  if (!m.target.empty() &&
      std::find(m.features.begin(), m.features.end(), m.target) != m.features.end()) {
    meta.Fail("features", "holds the target '" + m.target + "'");
  }
  CheckOptionalDatasetKeys(meta);
  return m;
}

DatasetMeta ReadDatasetMeta(const fs::path& dir) {
  const fs::path meta_path = dir / "dataset.json";
  std::error_code ec;
  if (!fs::exists(meta_path, ec)) {
    throw Error(dir.string() + ": not a dataset folder (no dataset.json)");
  }
  return DatasetMetaFromJson(ReadJsonFile(meta_path), meta_path.string());
}

namespace {

// Every column dataset.json names ("target", "features") is a column of the train split.
void CheckColumnsPresent(const DatasetMeta& m, const CsvTable& train, const fs::path& file) {
  std::vector<std::string> named = m.features;
  if (!m.target.empty()) named.push_back(m.target);
  for (const std::string& c : named) {
    if (train.FindColumn(c) < 0) {
      throw Error(file.string() + ": no column '" + c + "', which dataset.json names");
    }
  }
}

}  // namespace

LoadedDataset ReadDataset(const fs::path& dir) {
  const DatasetMeta m = ReadDatasetMeta(dir);
  LoadedDataset ld;
  ld.dir = dir;
  ld.meta = m.json;
  ld.scaler = m.scaler;
  ld.scaled = m.scaled;
  const auto read = [&](const std::string& name, const char* key) {
    if (name.empty()) {
      JsonReader(m.json, (dir / "dataset.json").string())
          .Fail("splits." + std::string(key), "is missing");
    }
    return ReadCsv(dir / name);
  };
  ld.train = read(m.train, "train");
  ld.validation = read(m.validation, "validation");
  ld.test = read(m.test, "test");
  CheckColumnsPresent(m, ld.train, dir / m.train);
  return ld;
}

namespace {

CsvTable ReadFitTable(const fs::path& p) {
  CsvReadOptions o;
  o.allow_non_finite = true;  // sr::DatasetFromTable reports NaN with the column name
  return ReadCsv(p, o);
}

}  // namespace

namespace {

// The columns LoadDatasetDir never uses as features: every current-time target "<output>_t0"
// of "outputs"; without "outputs", every column ending in "_t0".
std::set<std::string> ExcludedColumns(const JsonReader& meta, const CsvTable& train) {
  std::set<std::string> excluded;
  if (meta.Has("outputs")) {
    for (const std::string& o : meta.StringArray("outputs")) excluded.insert(o + "_t0");
    return excluded;
  }
  for (const auto& c : train.columns) {
    if (c.size() > 3 && c.compare(c.size() - 3, 3, "_t0") == 0) excluded.insert(c);
  }
  return excluded;
}

}  // namespace

sr::DatasetBundle LoadDatasetDir(const std::filesystem::path& dir, const std::string& target) {
  const DatasetMeta m = ReadDatasetMeta(dir);
  const nlohmann::json& meta_json = m.json;
  const JsonReader meta(meta_json, (dir / "dataset.json").string());
  const auto train_path = dir / m.train;
  const CsvTable train_table = ReadFitTable(train_path);
  CheckColumnsPresent(m, train_table, train_path);
  const std::set<std::string> excluded = ExcludedColumns(meta, train_table);
  if (train_table.FindColumn(target) < 0) {
    throw Error(train_path.string() + ": unknown target column '" + target + "'");
  }
  std::vector<std::string> features;
  for (const auto& c : train_table.columns) {
    if (c != target && !excluded.count(c)) features.push_back(c);
  }
  sr::DatasetBundle b;
  b.train = sr::DatasetFromTable(train_table, target, features);
  const std::string& validation = m.validation;
  if (!validation.empty() && std::filesystem::exists(dir / validation)) {
    const CsvTable vt = ReadFitTable(dir / validation);
    // A split may be header-only (e.g. stratified splits with a zero fraction): no validation.
    if (!vt.rows.empty()) b.validation = sr::DatasetFromTable(vt, target, features);
  }
  // The data set's scaler is stored once, inside the verbatim copy of dataset.json (front
  // schema v3; docs/formats.md, "Pareto-front JSON").
  b.metadata = {{"source", "dataset_dir"},  {"dir", dir.string()},
                {"target", target},         {"features", features},
                {"n_train", b.train.rows},  {"n_validation", b.validation ? b.validation->rows : 0},
                {"dataset_json", meta_json}};
  return b;
}

void RequireChronologicalSplit(const JsonReader& meta, const std::string& purpose) {
  const std::optional<JsonReader> split = meta.OptionalObject("split");
  const std::string method = split ? split->String("method", "") : "";
  if (method != "chrono") {
    meta.Fail("split.method", "must be \"chrono\" (got \"" + method + "\"); " + purpose +
                                  " needs a chronological split (srmpc narx --split chrono), "
                                  "whose rows are consecutive in time");
  }
  if (!split->Bool("rows_in_time_order", true)) {
    split->Fail("rows_in_time_order", "must be true (" + purpose + " needs rows in time order)");
  }
}

void RequireChronologicalSplit(const LoadedDataset& data, const std::string& purpose) {
  RequireChronologicalSplit(JsonReader(data.meta, (data.dir / "dataset.json").string()), purpose);
}

long FirstTargetSample(const LoadedDataset& data) {
  const JsonReader meta(data.meta, (data.dir / "dataset.json").string());
  const std::optional<JsonReader> lags = meta.OptionalObject("lags");
  return lags ? static_cast<long>(
                    lags->Integer("first_target_sample", 0, 0, std::numeric_limits<long>::max()))
              : 0L;
}

}  // namespace srmpc::narx
