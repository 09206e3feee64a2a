// Reading a regularly sampled plant time series from a CSV file (a user's measured data, or a
// campaign.csv) into a TimeSeries, with the checks a data set needs: the named columns exist,
// no used value is NaN/Inf/empty (offending rows are listed by file line), and, when a time
// column is given, the sampling is regular (gaps and irregular steps are listed by file line).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "srmpc/narx/narx_builder.h"

namespace srmpc::narx {

struct SeriesCsvOptions {
  std::vector<std::string> inputs = {"f_Hz", "zc"};      // exogenous input columns, >= 1
  std::vector<std::string> outputs = {"H_m", "qc_m3h"};  // output columns, >= 1
  // Time column [s] (the column every campaign.csv has); empty = none (rows are taken as
  // regularly sampled at sample_time_s).
  std::string time_column = "t_s";
  // Sampling interval [s]. 0 = take it from the time column (the median step); > 0 and a time
  // column = check the steps against it. Required (> 0) without a time column.
  double sample_time_s = 0.0;
  // Relative tolerance of the regularity check: every step must lie within
  // Ts (1 +- tolerance); longer steps are reported as gaps, shorter ones as irregular. (0, 0.5).
  double sampling_tolerance = 0.01;
  InputTiming input_timing = InputTiming::kFromSample;  // see narx_builder.h

  bool IsValid(std::string* error) const;
};

// The short name and unit of a column: H_m -> (H, m), qc_m3h -> (qc, m3/h), f_Hz -> (f, Hz),
// zc -> (zc, fraction), pm_Pa -> (pm, Pa); otherwise a known unit suffix (_m, _s, _Hz, _Pa,
// _kPa, _bar, _m3h, _m3s, _pct) is stripped, else the name is kept with an empty unit. Throws
// srmpc::Error when the short name is not an identifier ([A-Za-z_][A-Za-z0-9_]*).
std::pair<std::string, std::string> ShortNameAndUnit(const std::string& column);

// Throws srmpc::Error (file, line, column) for unreadable files, missing columns, non-finite
// values, irregular sampling or gaps.
TimeSeries ReadSeriesCsv(const std::filesystem::path& path, const SeriesCsvOptions& options);

}  // namespace srmpc::narx
