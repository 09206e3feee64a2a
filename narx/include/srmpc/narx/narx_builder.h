// NARX-MISO regressor tables (paper eq. miso_narx). For one output y_i the row of target
// sample t holds
//   y_i(t)  (target, column "<y>_t0"),
//   y_i(t-1) ... y_i(t-ny)            ("<y>_t1" ... "<y>_t<ny>"),
//   [other outputs' y_j(t-1 ... t-ny) when cross_output_lags is on],
//   u(t), u(t-1) ... u(t-nu)          ("<u>_t0" ... "<u>_t<nu>") for every input u,
// where u(t) -- "f_t0" -- is the input IN FORCE OVER THE INTERVAL THAT ENDS AT t, i.e. the
// input that produced y(t), and u(t-j) the one in force over the interval ending at t-j. All
// regressors are known one interval before y(t) is measured, so a model
// y(t) = F(y(t-1), u(t), u(t-1)) is a causal one-step-ahead predictor: at sample j the NMPC
// knows y(j) and u(j-1) and plans u(j) (applied over [j, j+1)) to predict y(j+1).
//
// With the campaign record convention (campaign.h, input timing "from sample": row k's input is
// applied from t_k on) the input in force over the interval ending at row k is row k-1's
// input; with "until sample" (row k's input is the one held during [t_{k-1}, t_k)) it is row
// k's own input.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace srmpc::narx {

enum class InputTiming {
  kFromSample,   // row k's input is applied from t_k over [t_k, t_{k+1})
  kUntilSample,  // row k's input was held over [t_{k-1}, t_k) and produced row k's outputs
};

const char* ToString(InputTiming timing);  // "from_sample" / "until_sample"

// One recorded signal.
struct SeriesVariable {
  std::string name;            // short name used in column names: "H", "qc", "f", "zc"
  std::string source_column;   // the column it came from: "H_m", "f_Hz"
  std::string unit;            // "m", "m3/h", "Hz", "fraction", or "" if unknown
  std::vector<double> values;  // one per sample
};

// Regularly sampled multivariable series.
struct TimeSeries {
  std::vector<SeriesVariable> inputs;
  std::vector<SeriesVariable> outputs;
  double sample_time_s = 30.0;
  InputTiming input_timing = InputTiming::kFromSample;
  int size() const;  // samples; all variables have the same length (checked by Validate)
  // Throws srmpc::Error for empty or ragged series or duplicate names.
  void Validate() const;
};

struct NarxOptions {
  int ny = 1;                      // output lags, >= 1
  int nu = 1;                      // input lags beyond the current input, >= 0
  bool cross_output_lags = false;  // also use the other outputs' lags 1..ny as regressors

  bool IsValid(std::string* error) const;
};

struct RegressorColumn {
  std::string name;      // "<variable>_t<lag>"
  std::string variable;  // short variable name
  int lag = 0;           // 0 for the target and the current input
  bool is_output = false;
  bool is_target = false;
};

// A table of raw (unscaled) regressors, one row per target sample.
struct NarxTable {
  std::string target;                              // short name of the output this table predicts
  std::vector<RegressorColumn> columns;            // target first, then outputs' lags, then inputs
  Eigen::MatrixXd values;                          // rows x columns, physical units
  std::vector<int> sample_index;                   // series index k of the target of each row
  int first_target = 0;                            // the first k with all regressors available
  int ColumnIndex(const std::string& name) const;  // -1 if absent
};

// First series index that has every regressor: max(ny, nu + s) with s = 1 for kFromSample,
// 0 for kUntilSample.
int FirstTargetIndex(const NarxOptions& options, InputTiming timing);

// Builds the table for outputs[output_index]. Throws srmpc::Error for invalid options, an
// invalid series, or lags that leave no (or fewer than min_rows) rows.
NarxTable BuildNarxTable(const TimeSeries& series, int output_index, const NarxOptions& options,
                         int min_rows = 1);

}  // namespace srmpc::narx
