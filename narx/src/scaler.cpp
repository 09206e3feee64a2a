#include "srmpc/narx/scaler.h"

#include <cmath>
#include <limits>

#include "srmpc/common/error.h"
#include "srmpc/common/format.h"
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

const VariableScale* Scaler::Find(const std::string& variable) const {
  for (const auto& v : vars_) {
    if (v.variable == variable) return &v;
  }
  return nullptr;
}

const VariableScale& Scaler::Get(const std::string& variable) const {
  const VariableScale* v = Find(variable);
  if (!v) throw Error("scaler: no variable '" + variable + "'");
  return *v;
}

double Scaler::Scale(const std::string& variable, double raw) const {
  return Get(variable).Scale(raw);
}

double Scaler::Unscale(const std::string& variable, double scaled) const {
  return Get(variable).Unscale(scaled);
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
  return FromJson(JsonReader(j, where, "scaler"));
}

Scaler Scaler::FromJson(const JsonReader& j) {
  j.RequireObject();
  Scaler s;
  try {
    s.method_ = ParseScalingMethod(j.String("method"));
  } catch (const Error& e) {
    j.Fail("method", e.what());
  }
  for (const auto& [name, v] : j.Object("variables").Members()) {
    VariableScale vs;
    vs.variable = name;
    vs.offset = v.FiniteNumber("offset");
    vs.scale = v.FiniteNumber("scale");
    if (!(vs.scale > 0)) v.Fail("scale", "must be > 0 (got " + FormatNumber(vs.scale) + ")");
    // The statistics are informational (docs/formats.md); older files may lack them.
    vs.constant = v.Bool("constant", false);
    vs.mean = v.FiniteNumber("mean", 0.0);
    vs.stddev = v.FiniteNumber("std", 0.0);
    vs.min = v.FiniteNumber("min", 0.0);
    vs.max = v.FiniteNumber("max", 0.0);
    vs.count = static_cast<long>(v.Integer("count", 0, 0, std::numeric_limits<long>::max()));
    s.vars_.push_back(vs);
  }
  return s;
}

}  // namespace srmpc::narx
