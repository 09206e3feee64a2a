// Affine per-variable scaling, fitted on the training rows only (no leakage) and invertible:
//   scaled = (raw - offset) / scale,   raw = offset + scale * scaled.
// One (offset, scale) pair per VARIABLE (not per column): H_t0 and H_t1 share H's pair, so a
// model's own prediction can be fed back as the next lag without rescaling.
//   z-score: offset = mean, scale = population standard deviation (the paper's results);
//   min-max: offset = min, scale = max - min, mapping the training range to [0, 1] (its method).
// A variable that is constant on the training rows gets scale 1 (flagged "constant").
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "srmpc/common/json_reader.h"
#include "srmpc/narx/narx_builder.h"

namespace srmpc::narx {

enum class ScalingMethod { kZScore, kMinMax };

const char* ToString(ScalingMethod method);  // "zscore" / "minmax"
// Throws srmpc::Error for another name.
ScalingMethod ParseScalingMethod(const std::string& name);

struct VariableScale {
  std::string variable;
  double offset = 0;
  double scale = 1;
  bool constant = false;  // the training rows had no spread; scale forced to 1
  // Statistics of the training rows: mean, standard deviation, min and max.
  double mean = 0, stddev = 0, min = 0, max = 0;
  long count = 0;  // training values used

  // The one place the affine map is written out; everything that scales goes through these.
  double Scale(double raw) const { return (raw - offset) / scale; }
  double Unscale(double scaled) const { return offset + scale * scaled; }
};

class Scaler {
 public:
  Scaler() = default;
  // Fits one scale per variable of `table` on the rows listed in `train_rows` (row indices of
  // table.values). Each variable uses its smallest-lag column (the t0 column when there is one).
  // Throws srmpc::Error when train_rows is empty or a value is not finite.
  static Scaler Fit(ScalingMethod method, const NarxTable& table,
                    const std::vector<int>& train_rows);

  ScalingMethod method() const { return method_; }
  const std::vector<VariableScale>& variables() const { return vars_; }
  // Throws srmpc::Error for an unknown variable.
  const VariableScale& Get(const std::string& variable) const;
  // nullptr for an unknown variable.
  const VariableScale* Find(const std::string& variable) const;
  double Scale(const std::string& variable, double raw) const;
  double Unscale(const std::string& variable, double scaled) const;

  // {"method", "formula", "fitted_on", "variables": {name: {offset, scale, ...}}}.
  nlohmann::json ToJson() const;
  // Reads what ToJson wrote; errors name `where` and the field ("<where>: scaler.variables.H.scale:
  // must be a finite number ...").
  static Scaler FromJson(const nlohmann::json& j, const std::string& where);
  // The same from a reader that knows the file and the JSON path of the scaler object.
  static Scaler FromJson(const JsonReader& j);

 private:
  ScalingMethod method_ = ScalingMethod::kZScore;
  std::vector<VariableScale> vars_;
};

}  // namespace srmpc::narx
