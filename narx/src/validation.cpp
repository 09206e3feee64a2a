#include "srmpc/narx/validation.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "srmpc/common/csv.h"
#include "srmpc/common/error.h"
#include "srmpc/common/summary.h"
#include "srmpc/common/validation.h"
#include "srmpc/narx/predictor.h"

namespace srmpc::narx {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

nlohmann::json Num(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

// Physical value of column `col` of `table` row `r`.
struct ColumnReader {
  const CsvTable* table;
  const Scaler* scaler;
  bool scaled;
  double Physical(int r, int col, const std::string& variable) const {
    const double v = table->rows[r][col];
    return scaled ? scaler->Unscale(variable, v) : v;
  }
};

}  // namespace

bool IsValidSplit(const std::string& split, std::string* error) {
  if (split != "test" && split != "validation") {
    return Fail(error,
                "validation.split: must be \"test\" or \"validation\", got \"" + split + "\"");
  }
  return true;
}

bool ValidationOptions::IsValid(std::string* error) const { return IsValidSplit(split, error); }

std::string ValidationSummary::BriefReport() const {
  return BriefReportLine(
      ToString(status), message,
      {{"rows", double(rows)}, {"test_mse", test_mse}, {"free_run_nrmse", free_run_nrmse}});
}

const char* ToString(ValidationStatus status) {
  switch (status) {
    case ValidationStatus::kNotRun:
      return "not_run";
    case ValidationStatus::kSuccess:
      return "success";
    case ValidationStatus::kNonFinite:
      return "non_finite";
    case ValidationStatus::kDiverged:
      return "diverged";
  }
  return "?";
}

namespace {

// The split a validation reads: chronological (the free run needs consecutive rows) and not empty.
const CsvTable& ChronologicalSplit(const LoadedDataset& data, const std::string& split) {
  RequireChronologicalSplit(data, "the free-run validation");
  const CsvTable& table = split == "test" ? data.test : data.validation;
  if (table.rows.empty()) {
    throw Error((data.dir / (split + ".csv")).string() + ": the " + split + " split has no rows");
  }
  return table;
}

// What the three steps share: the model, the split's columns in physical units, the output's
// scale and the regressor vector.
struct ValidationRun {
  ValidationRun(const NarxModel& m, const CsvTable& t, const ColumnReader& r)
      : model(m), table(t), reader(r) {}
  const NarxModel& model;
  const CsvTable& table;
  ColumnReader reader;
  std::string out;        // the model's output
  int target_col = 0;     // <out>_t0
  std::vector<int> cols;  // column of each regressor
  double y_scale = 1;     // the data set's scale of the output (z-scores)
  int n = 0;              // rows
  std::vector<double> x;  // regressors of the row being evaluated

  void MeasuredRegressors(int r) {
    for (int i = 0; i < model.num_regressors(); ++i)
      x[i] = reader.Physical(r, cols[i], model.regressors()[i].variable);
  }
};

ValidationRun MakeRun(const NarxModel& model, const LoadedDataset& data, const CsvTable& table) {
  ValidationRun run(model, table, ColumnReader{&table, &data.scaler, data.scaled});
  run.out = model.output();
  run.target_col = table.RequireColumn(run.out + "_t0");
  for (const NarxRegressor& r : model.regressors()) run.cols.push_back(table.RequireColumn(r.name));
  for (const NarxRegressor& r : model.regressors()) {
    if (data.scaled) data.scaler.Get(r.variable);  // throws for a variable the scaler lacks
  }
  run.y_scale = data.scaler.Get(run.out).scale;
  run.n = static_cast<int>(table.rows.size());
  run.x.assign(std::max(1, model.num_regressors()), 0.0);
  return run;
}

// Mean squared and absolute z-scored error of `values` against the measurements (+inf both
// when one is not finite).
void ZScoredErrors(const ValidationRun& run, const ValidationSummary& s,
                   const std::vector<double>& values, double* mse, double* mae) {
  double se = 0, ae = 0;
  bool finite = true;
  for (int r = 0; r < run.n; ++r) {
    const double e = (values[r] - s.series[r].measured) / run.y_scale;
    finite = finite && std::isfinite(e);
    se += e * e;
    ae += std::abs(e);
  }
  *mse = finite ? se / run.n : kInf;
  *mae = finite ? ae / run.n : kInf;
}

// Step (1): the model on the measured rows; also fills the series' times and measurements.
void MeasuredRowErrors(ValidationRun* run, long first, ValidationSummary* s) {
  std::vector<double> values(run->n);
  for (int r = 0; r < run->n; ++r) {
    ValidationRow& row = s->series[r];
    row.t = first + r;
    row.measured = run->reader.Physical(r, run->target_col, run->out);
    run->MeasuredRegressors(r);
    values[r] = run->model.Evaluate(run->x.data());
  }
  ZScoredErrors(*run, *s, values, &s->test_mse, &s->test_mae);
}

// Step (2) through NarxPredictor, as the controller runs it: history from row 0
// (y(k-l) = <out>_t<l+1>, u(k-1-l) = <in>_t<l+1>; a lag the data set does not have is never read
// by the model), then PredictOneStep and Push of the input and the measurement at every row.
std::vector<double> PredictorOneStep(const ValidationRun& run, const ValidationSummary& s,
                                     const std::vector<std::string>& inputs) {
  const CsvTable& table = run.table;
  NarxPredictor p({run.model}, {run.out}, inputs);
  std::vector<int> u0;
  for (const auto& in : inputs) u0.push_back(table.RequireColumn(in + "_t0"));
  Eigen::MatrixXd yp = Eigen::MatrixXd::Zero(p.output_history(), 1);
  Eigen::MatrixXd up = Eigen::MatrixXd::Zero(p.input_history(), static_cast<int>(inputs.size()));
  for (int l = 0; l < p.output_history(); ++l) {
    const int c = table.FindColumn(run.out + "_t" + std::to_string(l + 1));
    if (c >= 0) yp(l, 0) = run.reader.Physical(0, c, run.out);
  }
  for (int l = 0; l < p.input_history(); ++l) {
    for (std::size_t i = 0; i < inputs.size(); ++i) {
      const int c = table.FindColumn(inputs[i] + "_t" + std::to_string(l + 1));
      if (c >= 0) up(l, static_cast<int>(i)) = run.reader.Physical(0, c, inputs[i]);
    }
  }
  p.SetHistory(yp, up);
  std::vector<double> one(run.n, kNaN);
  Eigen::VectorXd u(static_cast<int>(inputs.size())), y(1), meas(1);
  for (int r = 0; r < run.n; ++r) {
    for (std::size_t i = 0; i < inputs.size(); ++i)
      u(static_cast<int>(i)) = run.reader.Physical(r, u0[i], inputs[i]);
    p.PredictOneStep(u, &y);
    one[r] = y(0);
    meas(0) = s.series[r].measured;
    p.Push(u, meas);
  }
  return one;
}

// Step (2): one step ahead, realigned with the measurements at each sample. A model with lags
// of another output cannot run in a single-output predictor: it is evaluated on measured rows.
void OneStepErrors(ValidationRun* run, ValidationSummary* s) {
  bool cross = false;
  std::vector<std::string> inputs;
  for (const NarxRegressor& r : run->model.regressors()) {
    if (r.is_output && r.variable != run->out) cross = true;
    if (!r.is_output && std::find(inputs.begin(), inputs.end(), r.variable) == inputs.end()) {
      inputs.push_back(r.variable);
    }
  }
  std::vector<double> one(run->n, kNaN);
  if (!cross && !inputs.empty()) {
    s->one_step_method = "predictor";
    one = PredictorOneStep(*run, *s, inputs);
  } else {
    s->one_step_method = "model";
    for (int r = 0; r < run->n; ++r) {
      run->MeasuredRegressors(r);
      one[r] = run->model.Evaluate(run->x.data());
    }
  }
  for (int r = 0; r < run->n; ++r) s->series[r].one_step = one[r];
  ZScoredErrors(*run, *s, one, &s->one_step_mse, &s->one_step_mae);
}

// Step (3): free run. Own output lags come from the simulation once it has produced them
// (before that, the measured values of the first rows are the initial condition); other
// outputs' lags and the inputs from the data. Stops at the first non-finite prediction.
void FreeRunErrors(ValidationRun* run, ValidationSummary* s) {
  const int n = run->n;
  double se_phys = 0, se = 0, ae = 0;
  double ymin = kInf, ymax = -kInf;
  for (int r = 0; r < n; ++r) {
    ymin = std::min(ymin, s->series[r].measured);
    ymax = std::max(ymax, s->series[r].measured);
  }
  for (int r = 0; r < n; ++r) {
    if (s->diverged_at_row >= 0) {
      s->series[r].free_run = kNaN;
      continue;
    }
    run->MeasuredRegressors(r);
    for (int i = 0; i < run->model.num_regressors(); ++i) {
      const NarxRegressor& reg = run->model.regressors()[i];
      if (reg.is_output && reg.variable == run->out && r - reg.lag >= 0)
        run->x[i] = s->series[r - reg.lag].free_run;
    }
    const double v = run->model.Evaluate(run->x.data());
    s->series[r].free_run = v;
    if (!std::isfinite(v)) {
      s->diverged_at_row = r;
      s->series[r].free_run = kNaN;
      continue;
    }
    const double d = v - s->series[r].measured;
    se_phys += d * d;
    se += (d / run->y_scale) * (d / run->y_scale);
    ae += std::abs(d) / run->y_scale;
  }
  s->measured_range = ymax - ymin;
  if (s->diverged_at_row >= 0) {
    s->free_run_mse = s->free_run_mae = s->free_run_rmse = s->free_run_nrmse = kInf;
  } else {
    s->free_run_mse = se / n;
    s->free_run_mae = ae / n;
    s->free_run_rmse = std::sqrt(se_phys / n);
    s->free_run_nrmse = s->measured_range > 0 ? 100.0 * s->free_run_rmse / s->measured_range : kNaN;
  }
}

void SetValidationStatus(const std::string& split, ValidationSummary* s) {
  if (!std::isfinite(s->test_mse) || !std::isfinite(s->one_step_mse)) {
    s->status = ValidationStatus::kNonFinite;
    s->message = "the model is not finite on some measured " + split + " rows";
  } else if (s->diverged_at_row >= 0) {
    s->status = ValidationStatus::kDiverged;
    s->message = "the free run became non-finite at row " + std::to_string(s->diverged_at_row) +
                 " (t = " + std::to_string(s->first_sample + s->diverged_at_row) + ")";
  } else {
    s->status = ValidationStatus::kSuccess;
    s->message = s->measured_range > 0 ? "ok" : "the measured output is constant: NRMSE undefined";
  }
}

}  // namespace

ValidationSummary ValidateModel(const NarxModel& model, const LoadedDataset& data,
                                const ValidationOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw Error("validation options: " + error);
  const CsvTable& table = ChronologicalSplit(data, options.split);
  ValidationRun run = MakeRun(model, data, table);

  ValidationSummary s;
  s.split = options.split;
  s.rows = run.n;
  long first = FirstTargetSample(data);
  first += static_cast<long>(data.train.rows.size());
  if (options.split == "test") first += static_cast<long>(data.validation.rows.size());
  s.first_sample = first;
  s.series.resize(run.n);

  MeasuredRowErrors(&run, first, &s);
  OneStepErrors(&run, &s);
  FreeRunErrors(&run, &s);
  SetValidationStatus(options.split, &s);
  return s;
}

nlohmann::json ValidationJson(const ValidationSummary& s, const NarxModel& model) {
  return {{"schema", "srmpc.validation"},
          {"schema_version", 1},
          {"status", ToString(s.status)},
          {"message", s.message},
          {"model", model.source()},
          {"output", model.output()},
          {"equation", model.Infix()},
          {"complexity", model.complexity()},
          {"split", s.split},
          {"rows", s.rows},
          {"first_sample", s.first_sample},
          {"test_mse", Num(s.test_mse)},
          {"test_mae", Num(s.test_mae)},
          {"one_step_mse", Num(s.one_step_mse)},
          {"one_step_mae", Num(s.one_step_mae)},
          {"one_step_method", s.one_step_method},
          {"free_run_mse", Num(s.free_run_mse)},
          {"free_run_mae", Num(s.free_run_mae)},
          {"free_run_rmse", Num(s.free_run_rmse)},
          {"free_run_nrmse", Num(s.free_run_nrmse)},
          {"measured_range", Num(s.measured_range)},
          {"diverged_at_row", s.diverged_at_row},
          {"definitions",
           {{"mse", "mean(((yhat - y) / s_y)^2) on the dataset's z-scored output"},
            {"mae", "mean(|yhat - y| / s_y)"},
            {"free_run_nrmse",
             "100 * sqrt(mean((yhat_free - y)^2)) / (max(y) - min(y)) over the rows [%]"}}}};
}

std::string ValidationCsv(const ValidationSummary& s) {
  std::string text = "t,measured,one_step,free_run\n";
  for (const ValidationRow& r : s.series) {
    text += std::to_string(r.t) + "," + FormatNumber(r.measured) + "," + FormatNumber(r.one_step) +
            "," + FormatNumber(r.free_run) + "\n";
  }
  return text;
}

}  // namespace srmpc::narx
