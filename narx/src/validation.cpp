#include "srmpc/narx/validation.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "srmpc/common/csv.h"
#include "srmpc/common/error.h"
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
    return Fail(error, "split must be \"test\" or \"validation\", got \"" + split + "\"");
  }
  return true;
}

bool ValidationOptions::IsValid(std::string* error) const { return IsValidSplit(split, error); }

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

ValidationSummary ValidateModel(const NarxModel& model, const LoadedDataset& data,
                                const ValidationOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw Error("validation options: " + error);
  const std::string meta_file = (data.dir / "dataset.json").string();
  const nlohmann::json& meta = data.meta;
  // The free run needs consecutive samples: only a chronological split keeps them.
  const std::string method = meta.contains("split") && meta["split"].is_object()
                                 ? meta["split"].value("method", std::string())
                                 : "";
  if (method != "chrono") {
    throw Error(
        meta_file + ": split.method is '" + method +
        "'; the free-run validation needs a chronological split (srmpc narx --split chrono), "
        "whose rows are consecutive in time");
  }
  if (meta["split"].contains("rows_in_time_order") && meta["split"]["rows_in_time_order"] != true) {
    throw Error(meta_file + ": split.rows_in_time_order is not true");
  }
  const CsvTable& table = options.split == "test" ? data.test : data.validation;
  const std::string csv = (data.dir / (options.split + ".csv")).string();
  const int n = static_cast<int>(table.rows.size());
  if (n == 0) throw Error(csv + ": the " + options.split + " split has no rows");

  const std::string out = model.output();
  const int target_col = table.RequireColumn(out + "_t0");
  std::vector<int> cols;
  for (const NarxRegressor& r : model.regressors()) cols.push_back(table.RequireColumn(r.name));
  for (const NarxRegressor& r : model.regressors()) {
    if (data.scaled) data.scaler.Get(r.variable);  // throws for a variable the scaler lacks
  }
  const VariableScale& ys = data.scaler.Get(out);
  const ColumnReader rd{&table, &data.scaler, data.scaled};

  ValidationSummary s;
  s.split = options.split;
  s.rows = n;
  long first = meta.contains("lags") ? meta["lags"].value("first_target_sample", 0L) : 0L;
  first += static_cast<long>(data.train.rows.size());
  if (options.split == "test") first += static_cast<long>(data.validation.rows.size());
  s.first_sample = first;
  s.series.resize(n);

  const int nr = model.num_regressors();
  std::vector<double> x(std::max(1, nr));
  auto measured_regressors = [&](int r) {
    for (int i = 0; i < nr; ++i) x[i] = rd.Physical(r, cols[i], model.regressors()[i].variable);
  };

  // (1) the model on the measured rows.
  double se = 0, ae = 0;
  bool finite = true;
  for (int r = 0; r < n; ++r) {
    ValidationRow& row = s.series[r];
    row.t = first + r;
    row.measured = rd.Physical(r, target_col, out);
    measured_regressors(r);
    const double e = (model.Evaluate(x.data()) - row.measured) / ys.scale;
    finite = finite && std::isfinite(e);
    se += e * e;
    ae += std::abs(e);
  }
  s.test_mse = finite ? se / n : kInf;
  s.test_mae = finite ? ae / n : kInf;

  // (2) one step ahead through the predictor, realigned with the measurements at each sample.
  bool cross = false;
  std::vector<std::string> inputs;
  for (const NarxRegressor& r : model.regressors()) {
    if (r.is_output && r.variable != out) cross = true;
    if (!r.is_output && std::find(inputs.begin(), inputs.end(), r.variable) == inputs.end()) {
      inputs.push_back(r.variable);
    }
  }
  std::vector<double> one(n, kNaN);
  if (!cross && !inputs.empty()) {
    s.one_step_method = "predictor";
    NarxPredictor p({model}, {out}, inputs);
    std::vector<int> u0;
    for (const auto& in : inputs) u0.push_back(table.RequireColumn(in + "_t0"));
    // History from row 0: y(k-l) = <out>_t<l+1>, u(k-1-l) = <in>_t<l+1> (a lag the data set
    // does not have is never read by the model).
    Eigen::MatrixXd yp = Eigen::MatrixXd::Zero(p.output_history(), 1);
    Eigen::MatrixXd up = Eigen::MatrixXd::Zero(p.input_history(), static_cast<int>(inputs.size()));
    for (int l = 0; l < p.output_history(); ++l) {
      const int c = table.FindColumn(out + "_t" + std::to_string(l + 1));
      if (c >= 0) yp(l, 0) = rd.Physical(0, c, out);
    }
    for (int l = 0; l < p.input_history(); ++l) {
      for (std::size_t i = 0; i < inputs.size(); ++i) {
        const int c = table.FindColumn(inputs[i] + "_t" + std::to_string(l + 1));
        if (c >= 0) up(l, static_cast<int>(i)) = rd.Physical(0, c, inputs[i]);
      }
    }
    p.SetHistory(yp, up);
    Eigen::VectorXd u(static_cast<int>(inputs.size())), y(1), meas(1);
    for (int r = 0; r < n; ++r) {
      for (std::size_t i = 0; i < inputs.size(); ++i)
        u(static_cast<int>(i)) = rd.Physical(r, u0[i], inputs[i]);
      p.PredictOneStep(u, &y);
      one[r] = y(0);
      meas(0) = s.series[r].measured;
      p.Push(u, meas);
    }
  } else {
    s.one_step_method = "model";
    for (int r = 0; r < n; ++r) {
      measured_regressors(r);
      one[r] = model.Evaluate(x.data());
    }
  }
  se = ae = 0;
  finite = true;
  for (int r = 0; r < n; ++r) {
    s.series[r].one_step = one[r];
    const double e = (one[r] - s.series[r].measured) / ys.scale;
    finite = finite && std::isfinite(e);
    se += e * e;
    ae += std::abs(e);
  }
  s.one_step_mse = finite ? se / n : kInf;
  s.one_step_mae = finite ? ae / n : kInf;

  // (3) free run: own output lags from the simulation once it has produced them (before that,
  // the measured values of the first rows are the initial condition); other outputs' lags and
  // the inputs from the data.
  double se_phys = 0;
  se = ae = 0;
  double ymin = kInf, ymax = -kInf;
  for (int r = 0; r < n; ++r) {
    ymin = std::min(ymin, s.series[r].measured);
    ymax = std::max(ymax, s.series[r].measured);
  }
  for (int r = 0; r < n; ++r) {
    if (s.diverged_at_row >= 0) {
      s.series[r].free_run = kNaN;
      continue;
    }
    measured_regressors(r);
    for (int i = 0; i < nr; ++i) {
      const NarxRegressor& reg = model.regressors()[i];
      if (reg.is_output && reg.variable == out && r - reg.lag >= 0)
        x[i] = s.series[r - reg.lag].free_run;
    }
    const double v = model.Evaluate(x.data());
    s.series[r].free_run = v;
    if (!std::isfinite(v)) {
      s.diverged_at_row = r;
      s.series[r].free_run = kNaN;
      continue;
    }
    const double d = v - s.series[r].measured;
    se_phys += d * d;
    se += (d / ys.scale) * (d / ys.scale);
    ae += std::abs(d) / ys.scale;
  }
  s.measured_range = ymax - ymin;
  if (s.diverged_at_row >= 0) {
    s.free_run_mse = s.free_run_mae = s.free_run_rmse = s.free_run_nrmse = kInf;
  } else {
    s.free_run_mse = se / n;
    s.free_run_mae = ae / n;
    s.free_run_rmse = std::sqrt(se_phys / n);
    s.free_run_nrmse = s.measured_range > 0 ? 100.0 * s.free_run_rmse / s.measured_range : kNaN;
  }

  if (!std::isfinite(s.test_mse) || !std::isfinite(s.one_step_mse)) {
    s.status = ValidationStatus::kNonFinite;
    s.message = "the model is not finite on some measured " + options.split + " rows";
  } else if (s.diverged_at_row >= 0) {
    s.status = ValidationStatus::kDiverged;
    s.message = "the free run became non-finite at row " + std::to_string(s.diverged_at_row) +
                " (t = " + std::to_string(first + s.diverged_at_row) + ")";
  } else {
    s.status = ValidationStatus::kSuccess;
    s.message = s.measured_range > 0 ? "ok" : "the measured output is constant: NRMSE undefined";
  }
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
