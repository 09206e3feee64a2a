#include "srmpc/narx/series_csv.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "srmpc/common/csv.h"
#include "srmpc/common/error.h"
#include "srmpc/common/validation.h"

namespace srmpc::narx {
namespace {

// "lines 5, 9, 12 and 3 more"
std::string LineList(const std::vector<int>& lines) {
  constexpr size_t kShown = 10;
  std::ostringstream s;
  s << (lines.size() == 1 ? "line " : "lines ");
  for (size_t i = 0; i < lines.size() && i < kShown; ++i) s << (i ? ", " : "") << lines[i];
  if (lines.size() > kShown) s << " and " << lines.size() - kShown << " more";
  return s.str();
}

bool IsIdentifier(const std::string& s) {
  if (s.empty() || std::isdigit(static_cast<unsigned char>(s[0]))) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
  });
}

}  // namespace

bool SeriesCsvOptions::IsValid(std::string* error) const {
  if (inputs.empty()) return Fail(error, "series.inputs: must name at least one column");
  if (outputs.empty()) return Fail(error, "series.outputs: must name at least one column");
  if (!(sample_time_s >= 0 && std::isfinite(sample_time_s)))
    return Fail(error, "series.sample_time_s: must be >= 0");
  if (time_column.empty() && !(sample_time_s > 0))
    return Fail(error, "series.sample_time_s: must be > 0 without a time column");
  if (!(sampling_tolerance > 0 && sampling_tolerance < 0.5))
    return Fail(error, "series.sampling_tolerance: must be in (0, 0.5)");
  return true;
}

std::pair<std::string, std::string> ShortNameAndUnit(const std::string& column) {
  static const std::vector<std::pair<std::string, std::pair<std::string, std::string>>> known = {
      {"H_m", {"H", "m"}},        {"qc_m3h", {"qc", "m3/h"}}, {"f_Hz", {"f", "Hz"}},
      {"zc", {"zc", "fraction"}}, {"pm_Pa", {"pm", "Pa"}},    {"pr_Pa", {"pr", "Pa"}}};
  for (const auto& [col, nu] : known) {
    if (column == col) return nu;
  }
  static const std::vector<std::pair<std::string, std::string>> suffixes = {
      {"_m3h", "m3/h"}, {"_m3s", "m3/s"}, {"_kPa", "kPa"}, {"_bar", "bar"}, {"_pct", "%"},
      {"_Hz", "Hz"},    {"_Pa", "Pa"},    {"_m", "m"},     {"_s", "s"}};
  std::string name = column, unit;
  for (const auto& [suffix, u] : suffixes) {
    if (name.size() > suffix.size() &&
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
      name = name.substr(0, name.size() - suffix.size());
      unit = u;
      break;
    }
  }
  if (!IsIdentifier(name)) {
    throw Error("column '" + column + "': its short name '" + name +
                "' is not an identifier ([A-Za-z_][A-Za-z0-9_]*); rename the column");
  }
  return {name, unit};
}

namespace {

// Throws naming every column of `wanted` the header lacks (all in one message).
void RequireColumns(const CsvTable& csv, const std::vector<std::string>& wanted) {
  std::vector<std::string> missing;
  for (const auto& c : wanted) {
    if (csv.FindColumn(c) < 0) missing.push_back(c);
  }
  if (missing.empty()) return;
  std::string m, have;
  for (const auto& c : missing) m += (m.empty() ? "'" : ", '") + c + "'";
  for (const auto& c : csv.columns) have += (have.empty() ? "" : ",") + c;
  throw Error(csv.source + ": missing column" + (missing.size() > 1 ? "s " : " ") + m +
              " (the header has: " + have + ")");
}

// Throws naming the lines and columns of every non-finite value in a used column.
void RequireFiniteRows(const CsvTable& csv, const std::vector<std::string>& wanted) {
  std::vector<int> bad_lines;
  std::vector<std::string> bad_columns;
  for (size_t i = 0; i < csv.rows.size(); ++i) {
    bool bad = false;
    for (const auto& c : wanted) {
      if (!std::isfinite(csv.rows[i][csv.FindColumn(c)])) {
        bad = true;
        if (std::find(bad_columns.begin(), bad_columns.end(), c) == bad_columns.end()) {
          bad_columns.push_back(c);
        }
      }
    }
    if (bad) bad_lines.push_back(csv.line_numbers[i]);
  }
  if (bad_lines.empty()) return;
  std::string cols;
  for (const auto& c : bad_columns) cols += (cols.empty() ? "" : ", ") + c;
  throw Error(csv.source + ": " + std::to_string(bad_lines.size()) +
              " row(s) with NaN, Inf or empty values (columns " + cols + ") at " +
              LineList(bad_lines) + "; remove or repair them (a removed row is a gap)");
}

// The sampling interval of the time column: options.sample_time_s, or when that is <= 0 the
// median step. Throws when the time does not increase or a step leaves the tolerance.
double SampleTime(const CsvTable& csv, const SeriesCsvOptions& options) {
  const std::string& src = csv.source;
  const int tj = csv.FindColumn(options.time_column);
  std::vector<int> decreasing;
  std::vector<double> steps;
  for (size_t i = 1; i < csv.rows.size(); ++i) {
    const double dt = csv.rows[i][tj] - csv.rows[i - 1][tj];
    if (!(dt > 0)) decreasing.push_back(csv.line_numbers[i]);
    steps.push_back(dt);
  }
  if (!decreasing.empty()) {
    throw Error(src + ": column '" + options.time_column + "' does not increase at " +
                LineList(decreasing));
  }
  double ts_s = options.sample_time_s;
  if (ts_s <= 0) {
    if (steps.empty()) throw Error(src + ": one row only; cannot infer the sampling interval");
    std::vector<double> sorted = steps;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    ts_s = sorted[sorted.size() / 2];
  }
  std::vector<int> gaps, irregular;
  const double tol = options.sampling_tolerance;
  for (size_t i = 0; i < steps.size(); ++i) {
    if (steps[i] > ts_s * (1 + tol))
      gaps.push_back(csv.line_numbers[i + 1]);
    else if (steps[i] < ts_s * (1 - tol))
      irregular.push_back(csv.line_numbers[i + 1]);
  }
  if (!gaps.empty() || !irregular.empty()) {
    std::ostringstream m;
    m << src << ": irregular sampling in column '" << options.time_column
      << "' (expected a step of " << ts_s << " s within " << 100 * tol << " %):";
    if (!gaps.empty()) m << " gaps (step too long) before " << LineList(gaps) << ";";
    if (!irregular.empty()) m << " steps too short before " << LineList(irregular) << ";";
    m << " a NARX data set needs a regular series; split the file at the gaps or resample it";
    throw Error(m.str());
  }
  return ts_s;
}

// One column as a series variable (name and unit from the header, e.g. "H_m").
SeriesVariable LoadColumn(const CsvTable& csv, const std::string& column) {
  SeriesVariable v;
  v.source_column = column;
  try {
    std::tie(v.name, v.unit) = ShortNameAndUnit(column);
  } catch (const Error& e) {
    throw Error(csv.source + ": " + e.what());
  }
  const int j = csv.FindColumn(column);
  v.values.reserve(csv.rows.size());
  for (const auto& row : csv.rows) v.values.push_back(row[j]);
  return v;
}

}  // namespace

TimeSeries ReadSeriesCsv(const std::filesystem::path& path, const SeriesCsvOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw Error(error);
  CsvReadOptions read;
  read.allow_non_finite = true;  // we report every bad row ourselves
  const CsvTable csv = ReadCsv(path, read);

  std::vector<std::string> wanted = options.outputs;
  wanted.insert(wanted.end(), options.inputs.begin(), options.inputs.end());
  if (!options.time_column.empty()) wanted.push_back(options.time_column);
  RequireColumns(csv, wanted);
  if (csv.rows.empty()) throw Error(csv.source + ": no data rows");
  RequireFiniteRows(csv, wanted);

  TimeSeries ts;
  ts.input_timing = options.input_timing;
  ts.sample_time_s = options.sample_time_s;
  if (!options.time_column.empty()) ts.sample_time_s = SampleTime(csv, options);
  for (const auto& c : options.outputs) ts.outputs.push_back(LoadColumn(csv, c));
  for (const auto& c : options.inputs) ts.inputs.push_back(LoadColumn(csv, c));
  try {
    ts.Validate();
  } catch (const Error& e) {
    throw Error(csv.source + ": " + e.what());
  }
  return ts;
}

}  // namespace srmpc::narx
