#include "srmpc/narx/scaler.h"

#include <cmath>
#include <limits>

#include "srmpc/common/error.h"
#include "srmpc/common/json_io.h"

namespace srmpc::narx {

const char* ToString(ScalingMethod method) {
  return method == ScalingMethod::kZScore ? "zscore" : "minmax";
}

ScalingMethod ParseScalingMethod(const std::string& name) {
  if (name == "zscore") return ScalingMethod::kZScore;
  if (name == "minmax") return ScalingMethod::kMinMax;
  throw Error("unknown scaling '" + name + "' (expected zscore or minmax)");
}

Scaler Scaler::Fit(ScalingMethod method, const NarxTable& table,
                   const std::vector<int>& train_rows) {
  if (train_rows.empty()) throw Error("scaler: the training split is empty");
  Scaler s;
  s.method_ = method;
  // Variables in column order, each with its smallest-lag column.
  std::vector<std::pair<std::string, int>> picks;
  for (size_t j = 0; j < table.columns.size(); ++j) {
    const auto& c = table.columns[j];
    bool found = false;
    for (auto& p : picks) {
      if (p.first == c.variable) {
        found = true;
        if (c.lag < table.columns[p.second].lag) p.second = static_cast<int>(j);
      }
    }
    if (!found) picks.emplace_back(c.variable, static_cast<int>(j));
  }
  for (const auto& [name, col] : picks) {
    VariableScale v;
    v.variable = name;
    // Two-pass mean and variance for accuracy.
    double sum = 0, lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const int r : train_rows) {
      const double x = table.values(r, col);
      if (!std::isfinite(x)) throw Error("scaler: non-finite training value in " + name);
      sum += x;
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
    v.count = static_cast<long>(train_rows.size());
    v.mean = sum / v.count;
    double ss = 0;
    for (const int r : train_rows) {
      const double dx = table.values(r, col) - v.mean;
      ss += dx * dx;
    }
    v.stddev = std::sqrt(ss / v.count);
    v.min = lo;
    v.max = hi;
    if (method == ScalingMethod::kZScore) {
      v.offset = v.mean;
      v.scale = v.stddev;
    } else {
      v.offset = v.min;
      v.scale = v.max - v.min;
    }
    // No spread (or spread lost in rounding): keep the shift, do not divide by ~0.
    if (!(v.scale > 1e-12 * std::max(1.0, std::abs(v.offset)))) {
      v.scale = 1.0;
      v.constant = true;
    }
    s.vars_.push_back(v);
  }
  return s;
}

const VariableScale& Scaler::Get(const std::string& variable) const {
  for (const auto& v : vars_) {
    if (v.variable == variable) return v;
  }
  throw Error("scaler: no variable '" + variable + "'");
}

double Scaler::Scale(const std::string& variable, double raw) const {
  const auto& v = Get(variable);
  return (raw - v.offset) / v.scale;
}

double Scaler::Unscale(const std::string& variable, double scaled) const {
  const auto& v = Get(variable);
  return v.offset + v.scale * scaled;
}

nlohmann::json Scaler::ToJson() const {
  nlohmann::json vars = nlohmann::json::object();
  for (const auto& v : vars_) {
    vars[v.variable] = {{"offset", v.offset}, {"scale", v.scale}, {"constant", v.constant},
                        {"mean", v.mean},     {"std", v.stddev},  {"min", v.min},
                        {"max", v.max},       {"count", v.count}};
  }
  return {{"method", ToString(method_)},
          {"formula", "scaled = (raw - offset) / scale"},
          {"fitted_on", "train"},
          {"variables", vars}};
}

Scaler Scaler::FromJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object() || !j.contains("method") || !j["method"].is_string()) {
    throw Error(where + ": scaler.method is missing");
  }
  Scaler s;
  s.method_ = ParseScalingMethod(j["method"].get<std::string>());
  if (!j.contains("variables") || !j["variables"].is_object()) {
    throw Error(where + ": scaler.variables is missing");
  }
  for (const auto& [name, v] : j["variables"].items()) {
    const std::string at = where + ": scaler.variables." + name;
    VariableScale vs;
    vs.variable = name;
    vs.offset = RequireNumber(v, "offset", at);
    vs.scale = RequireNumber(v, "scale", at);
    if (!(vs.scale > 0)) throw Error(at + ".scale must be > 0");
    vs.constant = v.value("constant", false);
    vs.mean = v.value("mean", 0.0);
    vs.stddev = v.value("std", 0.0);
    vs.min = v.value("min", 0.0);
    vs.max = v.value("max", 0.0);
    vs.count = v.value("count", 0L);
    s.vars_.push_back(vs);
  }
  return s;
}

}  // namespace srmpc::narx
