// NarxModel: a front member wrapped with the dataset's scaler so that it works in physical units.
//
// Evaluation goes through the SR engine's interpreter (sr::EvaluateRow) and never touches the
// heap: sr::ValueAndGradient would allocate its Jet vectors on every call, so the gradient is
// computed here with EvaluateRow<ceres::Jet<double, kJetWidth>> on stack arrays, in chunks of
// kJetWidth regressors (one pass for the ESP models, which have 5).
#include "srmpc/narx/model.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <limits>
#include <set>

#include <ceres/jet.h>

#include "srmpc/common/error.h"
#include "srmpc/common/json_reader.h"
#include "srmpc/narx/front_dataset.h"
#include "srmpc/narx/scaler.h"
#include "srmpc/sr_engine/interpreter.h"
#include "srmpc/sr_engine/parser.h"

namespace srmpc::narx {
namespace {

using Jet = ceres::Jet<double, kJetWidth>;

// Output variables of a dataset: "outputs", every variables[] entry of kind "output", and the
// variable of the target ("H" of "H_t0").
std::set<std::string> OutputVariables(const JsonReader& ds, const std::string& target_variable) {
  std::set<std::string> out;
  if (ds.Has("outputs")) {
    for (const std::string& o : ds.StringArray("outputs")) out.insert(o);
  }
  if (ds.Has("variables")) {
    for (const JsonReader& v : ds.Array("variables").Elements()) {
      if (v.RequireObject().String("kind", "") == "output") out.insert(v.String("name"));
    }
  }
  if (!target_variable.empty()) out.insert(target_variable);
  return out;
}

// Every variable the dataset knows about (variables[].name, the scaler's variables, outputs);
// empty when the metadata lists none, in which case only the scaler decides.
std::set<std::string> KnownVariables(const JsonReader& ds, const FrontScalerJson& scaler,
                                     const std::string& where) {
  std::set<std::string> known;
  if (ds.Has("variables")) {
    for (const JsonReader& v : ds.Array("variables").Elements()) {
      known.insert(v.RequireObject().String("name"));
    }
  }
  // The scaler's names count even for a raw data set, whose scaler is not applied.
  if (scaler.json) {
    const JsonReader s(*scaler.json, where, scaler.path);
    if (const auto vars = s.RequireObject().OptionalObject("variables")) {
      for (const auto& [name, v] : vars->Members()) known.insert(name);
    }
  }
  return known;
}

// The (offset, scale) of `variable`, read through the one Scaler.
const VariableScale& ScaleOf(const Scaler& scaler, const std::string& variable,
                             const std::string& where) {
  const VariableScale* v = scaler.Find(variable);
  if (!v) {
    throw Error(where + ": dataset.scaler.variables has no entry for variable '" + variable + "'");
  }
  return *v;
}

}  // namespace

bool ParseRegressorName(const std::string& name, std::string* variable, int* lag) {
  const auto pos = name.rfind("_t");
  if (pos == std::string::npos || pos == 0 || pos + 2 >= name.size()) return false;
  const std::string digits = name.substr(pos + 2);
  if (digits.size() > 4 || !std::all_of(digits.begin(), digits.end(),
                                        [](unsigned char c) { return std::isdigit(c) != 0; })) {
    return false;
  }
  *variable = name.substr(0, pos);
  *lag = std::stoi(digits);
  return true;
}

NarxModel NarxModel::Build(const sr::Expression& expr, int complexity,
                           const std::vector<std::string>& features, const std::string& target,
                           const nlohmann::json& front_dataset, const std::string& where,
                           const std::string& source) {
  NarxModel m;
  m.source_ = source;
  const JsonReader ds = FrontDatasetReader(front_dataset, where);
  if (!ds.IsObject() || ds.size() == 0) {
    throw Error(where +
                ": the front has no dataset metadata (scaler, outputs); fit it with "
                "`srmpc fit --dataset DIR` or add a \"dataset\" object");
  }
  std::string target_var;
  int target_lag = 0;
  if (ds.Has("target_output")) {
    target_var = ds.String("target_output");
  } else if (!ParseRegressorName(target, &target_var, &target_lag) || target_lag != 0) {
    throw Error(where + ": target '" + target + "' is not of the form <output>_t0");
  }
  m.output_ = target_var;

  // Raw-valued datasets were fitted on physical values: the model needs no scaler.
  const bool scaled = ds.String("values", "scaled") != "raw";
  const FrontScalerJson scaler_json = FindFrontScaler(front_dataset, where);
  if (scaled && !(scaler_json.json && scaler_json.json->contains("variables"))) {
    throw Error(where +
                ": dataset.scaler.variables is missing (the front's values are scaled, so "
                "the runtime needs the dataset's scaler)");
  }
  const Scaler scaler =
      scaled ? Scaler::FromJson(JsonReader(*scaler_json.json, where, scaler_json.path)) : Scaler();
  const std::set<std::string> outputs = OutputVariables(ds, target_var);
  const std::set<std::string> known = KnownVariables(ds, scaler_json, where);

  if (features.size() > static_cast<std::size_t>(kMaxRegressors)) {
    throw Error(where + ": " + std::to_string(features.size()) +
                " regressors; the runtime supports at most " + std::to_string(kMaxRegressors));
  }
  std::set<std::string> seen;
  for (const std::string& name : features) {
    NarxRegressor r;
    r.name = name;
    if (!ParseRegressorName(name, &r.variable, &r.lag)) {
      throw Error(where + ": feature '" + name +
                  "' is not a regressor name of the form <variable>_t<lag>");
    }
    if (!seen.insert(name).second) throw Error(where + ": feature '" + name + "' appears twice");
    if (!known.empty() && !known.count(r.variable) && !outputs.count(r.variable)) {
      throw Error(where + ": feature '" + name + "' names variable '" + r.variable +
                  "', which the dataset does not define");
    }
    r.is_output = outputs.count(r.variable) > 0;
    if (r.is_output && r.lag == 0) {
      throw Error(where + ": feature '" + name +
                  "' is a current output value; a NARX regressor needs lag >= 1");
    }
    // The runtime's per-regressor copy of the Scaler's entry (identity for raw data sets).
    if (scaled) r.scaling = ScaleOf(scaler, r.variable, where);
    m.regressors_.push_back(r);
  }
  if (scaled) m.y_scaling_ = ScaleOf(scaler, target_var, where);

  std::string error;
  if (!sr::IsWellFormed(expr, static_cast<int>(features.size()), &error)) {
    throw Error(where + ": malformed expression: " + error);
  }
  m.stack_depth_ = sr::StackDepth(expr);
  if (m.stack_depth_ > sr::kMaxRowStack) {
    throw Error(where + ": expression needs " + std::to_string(m.stack_depth_) +
                " stack slots; at most " + std::to_string(sr::kMaxRowStack) +
                " are supported without allocation");
  }
  if (expr.constants.size() > static_cast<std::size_t>(kMaxConstants)) {
    throw Error(where + ": expression has " + std::to_string(expr.constants.size()) +
                " constants; at most " + std::to_string(kMaxConstants) + " are supported");
  }
  m.expr_ = expr;
  m.complexity_ = complexity;
  return m;
}

NarxModel NarxModel::FromFront(const sr::ParetoFront& front, int member,
                               const std::string& source) {
  if (member < 0 || member >= static_cast<int>(front.members.size())) {
    throw Error(source + ": member index " + std::to_string(member) +
                " is out of range (front has " + std::to_string(front.members.size()) +
                " members)");
  }
  const sr::FrontMember& fm = front.members[member];
  return Build(fm.expr, fm.complexity, front.features, front.target, front.dataset, source,
               source + "#complexity=" + std::to_string(fm.complexity));
}

NarxModel NarxModel::FromFile(const std::filesystem::path& front_file,
                              const MemberSelection& selection) {
  const sr::ParetoFront front = sr::ReadFront(front_file);
  const int member = sr::SelectMember(front, selection, front_file.string());
  return FromFront(front, member, front_file.string());
}

NarxModel NarxModel::FromInfix(const std::string& equation, const nlohmann::json& dataset_meta,
                               bool scaled, const std::string& source) {
  const JsonReader in(dataset_meta, source);
  in.RequireObject();
  const std::vector<std::string> features = in.StringArray("features");
  const std::string target = in.String("target", "");
  sr::Expression expr;
  try {
    expr = sr::ParseInfix(equation, features);
  } catch (const Error& e) {
    throw Error(source + ": " + e.what());
  }
  // An equation in physical units is the model itself: evaluate it with an identity scaler.
  nlohmann::json meta = dataset_meta;
  if (!scaled) meta["values"] = "raw";
  return Build(expr, sr::Complexity(expr, sr::ComplexityWeights{}), features, target, meta, source,
               source + "#infix");
}

int NarxModel::RegressorIndex(const std::string& name) const {
  for (int i = 0; i < num_regressors(); ++i) {
    if (regressors_[i].name == name) return i;
  }
  return -1;
}

int NarxModel::max_output_lag() const {
  int lag = 0;
  for (const auto& r : regressors_) {
    if (r.is_output) lag = std::max(lag, r.lag);
  }
  return lag;
}

int NarxModel::max_input_lag() const {
  int lag = 0;
  for (const auto& r : regressors_) {
    if (!r.is_output) lag = std::max(lag, r.lag);
  }
  return lag;
}

bool NarxModel::DependsOnInputs() const {
  for (const sr::Node& n : expr_.nodes) {
    if (n.op == sr::Op::kVariable && n.index >= 0 && n.index < num_regressors() &&
        !regressors_[n.index].is_output) {
      return true;
    }
  }
  return false;
}

// The stack arrays are filled only up to num_regressors(); the expression reads no other slot
// (IsWellFormed checked every variable index), so GCC's warning about the tail is spurious.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
double NarxModel::Evaluate(const double* x) const {
  std::array<double, kMaxRegressors> xs;
  const int n = num_regressors();
  for (int i = 0; i < n; ++i) xs[i] = regressors_[i].scaling.Scale(x[i]);
  const double v = sr::EvaluateRow<double>(expr_, xs.data(), expr_.constants.data());
  return y_scaling_.Unscale(v);
}

double NarxModel::ValueAndGradient(const double* x, double* grad) const {
  const int n = num_regressors();
  if (n == 0) {
    return Evaluate(x);
  }
  // Only the live prefix of the stack arrays is touched (no 64-element Jet zeroing per call).
  alignas(Jet) unsigned char xbuf[sizeof(Jet) * kMaxRegressors];
  alignas(Jet) unsigned char cbuf[sizeof(Jet) * kMaxConstants];
  Jet* xj = reinterpret_cast<Jet*>(xbuf);
  Jet* cj = reinterpret_cast<Jet*>(cbuf);
  const int nc = static_cast<int>(expr_.constants.size());
  for (int k = 0; k < nc; ++k) new (cj + k) Jet(expr_.constants[k]);
  double value = std::numeric_limits<double>::quiet_NaN();
  for (int start = 0; start < n; start += kJetWidth) {
    for (int i = 0; i < n; ++i) {
      new (xj + i) Jet(regressors_[i].scaling.Scale(x[i]));
      if (i >= start && i < start + kJetWidth) xj[i].v[i - start] = 1.0;
    }
    const Jet r = sr::EvaluateRow<Jet>(expr_, xj, cj);
    value = r.a;
    const int end = std::min(n, start + kJetWidth);
    // Chain rule through the affine scalers: dy/dx_i = y_scale * dF/dxs_i / scale_i.
    for (int i = start; i < end; ++i) {
      grad[i] = y_scaling_.scale * r.v[i - start] / regressors_[i].scaling.scale;
    }
  }
  return y_scaling_.Unscale(value);
}

#pragma GCC diagnostic pop

std::string NarxModel::Infix() const {
  std::vector<std::string> names;
  names.reserve(regressors_.size());
  for (const auto& r : regressors_) names.push_back(r.name);
  return sr::ToInfix(expr_, names);
}

}  // namespace srmpc::narx
