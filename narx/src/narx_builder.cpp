#include "srmpc/narx/narx_builder.h"

#include <set>

#include "srmpc/common/error.h"
#include "srmpc/common/validation.h"

namespace srmpc::narx {

const char* ToString(InputTiming timing) {
  return timing == InputTiming::kFromSample ? "from_sample" : "until_sample";
}

int TimeSeries::size() const {
  if (!outputs.empty()) return static_cast<int>(outputs.front().values.size());
  if (!inputs.empty()) return static_cast<int>(inputs.front().values.size());
  return 0;
}

void TimeSeries::Validate() const {
  if (outputs.empty()) throw Error("time series: no output variables");
  if (inputs.empty()) throw Error("time series: no input variables");
  const size_t n = outputs.front().values.size();
  std::set<std::string> names;
  for (const auto* group : {&outputs, &inputs}) {
    for (const auto& v : *group) {
      if (v.values.size() != n) {
        throw Error("time series: variable '" + v.name + "' has " +
                    std::to_string(v.values.size()) + " samples, expected " + std::to_string(n));
      }
      if (!names.insert(v.name).second) {
        throw Error("time series: variable name '" + v.name + "' is used twice");
      }
    }
  }
  if (!(sample_time_s > 0)) throw Error("time series: sample time must be > 0");
}

// The largest lag a data set may use (docs/reliability.md); keeps every length computed from
// the lags far from integer overflow.
constexpr int kMaxLag = 1000;

bool NarxOptions::IsValid(std::string* error) const {
  const std::string max = std::to_string(kMaxLag);
  if (ny < 1 || ny > kMaxLag)
    return Fail(error, "narx.ny: must be in [1, " + max + "] (got " + std::to_string(ny) + ")");
  if (nu < 0 || nu > kMaxLag)
    return Fail(error, "narx.nu: must be in [0, " + max + "] (got " + std::to_string(nu) + ")");
  return true;
}

int NarxTable::ColumnIndex(const std::string& name) const {
  for (size_t j = 0; j < columns.size(); ++j) {
    if (columns[j].name == name) return static_cast<int>(j);
  }
  return -1;
}

int FirstTargetIndex(const NarxOptions& options, InputTiming timing) {
  const int shift = timing == InputTiming::kFromSample ? 1 : 0;
  return std::max(options.ny, options.nu + shift);
}

NarxTable BuildNarxTable(const TimeSeries& series, int output_index, const NarxOptions& options,
                         int min_rows) {
  std::string error;
  if (!options.IsValid(&error)) throw Error(error);
  series.Validate();
  if (output_index < 0 || output_index >= static_cast<int>(series.outputs.size())) {
    throw Error("BuildNarxTable: output index out of range");
  }
  const int n = series.size();
  const int k0 = FirstTargetIndex(options, series.input_timing);
  const int rows = n - k0;
  if (rows < std::max(1, min_rows)) {
    throw Error("the lags are longer than the series: ny = " + std::to_string(options.ny) +
                ", nu = " + std::to_string(options.nu) + " (input timing " +
                ToString(series.input_timing) + ") need " + std::to_string(k0) + " + " +
                std::to_string(std::max(1, min_rows)) + " samples, the series has " +
                std::to_string(n));
  }
  // Index into a series column of the input in force over the interval ending at k.
  const int shift = series.input_timing == InputTiming::kFromSample ? 1 : 0;

  NarxTable t;
  t.target = series.outputs[output_index].name;
  t.first_target = k0;
  struct Source {
    const std::vector<double>* values;
    int offset;  // value at row for target k = values[k - offset]
  };
  std::vector<Source> sources;
  const auto add = [&](const SeriesVariable& v, int lag, bool is_output, bool is_target,
                       int offset) {
    t.columns.push_back({v.name + "_t" + std::to_string(lag), v.name, lag, is_output, is_target});
    sources.push_back({&v.values, offset});
  };
  const SeriesVariable& y = series.outputs[output_index];
  for (int lag = 0; lag <= options.ny; ++lag) add(y, lag, true, lag == 0, lag);
  if (options.cross_output_lags) {
    for (size_t i = 0; i < series.outputs.size(); ++i) {
      if (static_cast<int>(i) == output_index) continue;
      for (int lag = 1; lag <= options.ny; ++lag) add(series.outputs[i], lag, true, false, lag);
    }
  }
  for (const auto& u : series.inputs) {
    for (int lag = 0; lag <= options.nu; ++lag) add(u, lag, false, false, lag + shift);
  }

  t.values.resize(rows, static_cast<Eigen::Index>(t.columns.size()));
  t.sample_index.resize(rows);
  for (int r = 0; r < rows; ++r) {
    const int k = k0 + r;
    t.sample_index[r] = k;
    for (size_t j = 0; j < sources.size(); ++j) {
      t.values(r, static_cast<Eigen::Index>(j)) = (*sources[j].values)[k - sources[j].offset];
    }
  }
  return t;
}

}  // namespace srmpc::narx
