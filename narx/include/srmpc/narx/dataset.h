// A NARX-MISO data set for one output: the regressor table (narx_builder.h), its split
// (split.h) and the scaler fitted on the training rows (scaler.h), plus where the data came
// from. BuildDatasets makes one per output of a series.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "srmpc/narx/narx_builder.h"
#include "srmpc/narx/scaler.h"
#include "srmpc/narx/split.h"

namespace srmpc::narx {

struct DatasetOptions {
  NarxOptions narx;                                // lags (default ny = nu = 1)
  ScalingMethod scaling = ScalingMethod::kZScore;  // fitted on training rows only
  SplitOptions split;                              // default chrono 50/25/25
  // Store scaled values in the split CSVs (true, the SR engine fits on them directly) or raw
  // physical values (false); the scaler parameters are written either way.
  bool store_scaled = true;
  // Stratification columns of the stratified split; empty = every input's t0 column.
  std::vector<std::string> strata_columns;

  bool IsValid(std::string* error) const;
};

struct Dataset {
  NarxTable table;  // raw values
  Split split;
  Scaler scaler;
  DatasetOptions options;
  std::vector<SeriesVariable> variables;  // names, units, source columns (values emptied)
  std::vector<std::string> output_names;  // all outputs of the series, in order
  double sample_time_s = 0;
  InputTiming input_timing = InputTiming::kFromSample;
  // Free-form description of the origin: {"kind": "campaign", ...} or {"kind": "csv", ...}.
  nlohmann::json source;
};

// One data set per output of `series` (in output order). Throws srmpc::Error for invalid
// options, lags longer than the series or an empty training split.
std::vector<Dataset> BuildDatasets(const TimeSeries& series, const DatasetOptions& options,
                                   const nlohmann::json& source);

}  // namespace srmpc::narx
