#include "srmpc/narx/extrapolation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

#include "srmpc/common/error.h"
#include "srmpc/common/summary.h"
#include "srmpc/common/validation.h"
#include "srmpc/narx/validation.h"
#include "srmpc/sr_engine/free_run.h"

namespace srmpc::narx {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Physical value of `table` row r, column c, of `variable`.
double Physical(const LoadedDataset& data, const CsvTable& table, int r, int c,
                const std::string& variable) {
  const double v = table.rows[r][c];
  return data.scaled ? data.scaler.Unscale(variable, v) : v;
}

}  // namespace

bool HorizonErrorOptions::IsValid(std::string* error) const {
  if (horizon < 1) {
    return Fail(error, "horizon_error.horizon: must be >= 1, got " + std::to_string(horizon));
  }
  return IsValidSplit(split, error);
}

std::string HorizonErrorSummary::BriefReport() const {
  return BriefReportLine(ToString(status), message,
                         {{"horizon", double(horizon)}, {"starts", double(starts)}, {"mse", mse}});
}

const char* ToString(HorizonErrorStatus status) {
  switch (status) {
    case HorizonErrorStatus::kNotRun:
      return "not_run";
    case HorizonErrorStatus::kSuccess:
      return "success";
    case HorizonErrorStatus::kNonFinite:
      return "non_finite";
  }
  return "?";
}

HorizonErrorSummary HorizonPredictionError(const NarxModel& model, const LoadedDataset& data,
                                           const HorizonErrorOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw Error("horizon error options: " + error);
  RequireChronologicalSplit(data, "a multi-step prediction");
  const CsvTable& table = options.split == "test" ? data.test : data.validation;
  const std::string csv = (data.dir / (options.split + ".csv")).string();
  const int n = static_cast<int>(table.rows.size());
  if (n < options.horizon) {
    throw Error(csv + ": " + std::to_string(n) + " rows, fewer than the horizon of " +
                std::to_string(options.horizon));
  }
  const std::string out = model.output();
  const int target_col = table.RequireColumn(out + "_t0");
  const int nr = model.num_regressors();

  // The split in the MODEL's scaling (feature-major, as the engine evaluates it): physical
  // values from the data set's scaler, then the model's own offsets and scales.
  std::vector<double> x(static_cast<std::size_t>(std::max(1, nr)) * n), y(n);
  std::vector<std::string> names;
  for (int i = 0; i < nr; ++i) {
    const NarxRegressor& reg = model.regressors()[i];
    names.push_back(reg.name);
    const int c = table.RequireColumn(reg.name);
    for (int r = 0; r < n; ++r) {
      x[static_cast<std::size_t>(i) * n + r] =
          reg.scaling.Scale(Physical(data, table, r, c, reg.variable));
    }
  }
  double ymin = kInf, ymax = -kInf;
  for (int r = 0; r < n; ++r) {
    const double phys = Physical(data, table, r, target_col, out);
    ymin = std::min(ymin, phys);
    ymax = std::max(ymax, phys);
    y[r] = model.output_scaling().Scale(phys);
  }

  HorizonErrorSummary s;
  s.horizon = options.horizon;
  s.starts = n - options.horizon + 1;
  s.range = ymax - ymin;
  sr::FreeRunScratch scratch;
  const double mse_model = sr::FreeRunMse(model.expression(), sr::DataView{x.data(), n, nr, n},
                                          y.data(), sr::NarxFeedbackFeatures(names, out + "_t0"),
                                          options.horizon, nullptr, 0, &scratch);
  if (!std::isfinite(mse_model)) {
    s.status = HorizonErrorStatus::kNonFinite;
    s.message =
        "a " + std::to_string(options.horizon) + "-step prediction on " + csv + " is not finite";
    s.mse = s.rmse = s.nrmse = kInf;
    return s;
  }
  const double mse_phys = mse_model * model.output_scale() * model.output_scale();
  const double ds_scale = data.scaler.Get(out).scale;
  s.mse = mse_phys / (ds_scale * ds_scale);
  s.rmse = std::sqrt(mse_phys);
  s.nrmse = s.range > 0 ? 100.0 * s.rmse / s.range : std::numeric_limits<double>::quiet_NaN();
  s.status = HorizonErrorStatus::kSuccess;
  s.message = s.range > 0 ? "ok" : "the measured output is constant: NRMSE undefined";
  return s;
}

ZoneMemberFigures MeasureZoneMember(const NarxModel& model, const LoadedDataset& zone,
                                    const LoadedDataset& envelope, int horizon,
                                    double* envelope_nrmse) {
  ValidationOptions vo;
  vo.split = "validation";
  const ValidationSummary in = ValidateModel(model, zone, vo);
  HorizonErrorOptions ho;
  ho.horizon = horizon;
  ho.split = "validation";
  const HorizonErrorSummary env = HorizonPredictionError(model, envelope, ho);
  if (envelope_nrmse != nullptr) *envelope_nrmse = env.nrmse;
  ZoneMemberFigures f;
  f.complexity = model.complexity();
  f.in_zone_loss = in.one_step_mse;
  f.in_zone_free_run_nrmse = in.free_run_nrmse;
  f.envelope_error = env.mse;
  return f;
}

bool ExtrapolationRule::IsValid(std::string* error) const {
  if (!(loss_window >= 1) || !std::isfinite(loss_window)) {
    return Fail(error, "extrapolation_rule.loss_window: must be finite and >= 1");
  }
  if (!(max_free_run_nrmse > 0)) {
    return Fail(error, "extrapolation_rule.max_free_run_nrmse: must be > 0");
  }
  if (!(envelope_tie_tolerance >= 0) || !std::isfinite(envelope_tie_tolerance)) {
    return Fail(error, "extrapolation_rule.envelope_tie_tolerance: must be finite and >= 0");
  }
  return true;
}

int SelectExtrapolatingMember(const std::vector<ZoneMemberFigures>& members,
                              const ExtrapolationRule& rule) {
  std::string error;
  if (!rule.IsValid(&error)) throw Error("extrapolation rule: " + error);
  double lowest = kInf;
  for (const ZoneMemberFigures& m : members) {
    if (std::isfinite(m.in_zone_loss)) lowest = std::min(lowest, m.in_zone_loss);
  }
  if (!std::isfinite(lowest)) return -1;
  std::vector<int> eligible;
  double best_envelope = kInf;
  for (int i = 0; i < static_cast<int>(members.size()); ++i) {
    const ZoneMemberFigures& m = members[i];
    if (std::isfinite(m.in_zone_loss) && m.in_zone_loss <= rule.loss_window * lowest &&
        std::isfinite(m.in_zone_free_run_nrmse) &&
        m.in_zone_free_run_nrmse <= rule.max_free_run_nrmse && std::isfinite(m.envelope_error)) {
      eligible.push_back(i);
      best_envelope = std::min(best_envelope, m.envelope_error);
    }
  }
  // Envelope errors within the tolerance of the lowest count as equal: then the simpler member
  // (one that extrapolates as well is not worth extra terms), then the lower in-zone loss.
  int pick = -1;
  for (int i : eligible) {
    const ZoneMemberFigures& m = members[i];
    if (m.envelope_error > (1 + rule.envelope_tie_tolerance) * best_envelope) continue;
    if (pick < 0 || std::make_tuple(m.complexity, m.in_zone_loss) <
                        std::make_tuple(members[pick].complexity, members[pick].in_zone_loss)) {
      pick = i;
    }
  }
  return pick;
}

}  // namespace srmpc::narx
