// Helpers for the model-runtime tests: fronts built programmatically (no shipped model files).
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "srmpc/sr_engine/expression.h"
#include "srmpc/sr_engine/pareto.h"

namespace srmpc::narx::test {

namespace sx = srmpc::sr;

inline sx::Expression C(double v) { return sx::MakeConstant(v); }
inline sx::Expression V(int i) { return sx::MakeVariable(i); }
inline sx::Expression Add(const sx::Expression& a, const sx::Expression& b) {
  return sx::MakeBinary(sx::Op::kAdd, a, b);
}
inline sx::Expression Sub(const sx::Expression& a, const sx::Expression& b) {
  return sx::MakeBinary(sx::Op::kSub, a, b);
}
inline sx::Expression Mul(const sx::Expression& a, const sx::Expression& b) {
  return sx::MakeBinary(sx::Op::kMul, a, b);
}
inline sx::Expression Div(const sx::Expression& a, const sx::Expression& b) {
  return sx::MakeBinary(sx::Op::kDiv, a, b);
}
inline sx::Expression Sin(const sx::Expression& a) { return sx::MakeUnary(sx::Op::kSin, a); }
inline sx::Expression Exp(const sx::Expression& a) { return sx::MakeUnary(sx::Op::kExp, a); }
inline sx::Expression Tanh(const sx::Expression& a) { return sx::MakeUnary(sx::Op::kTanh, a); }

// Scaler entries per variable: (offset, scale).
using ScaleMap = std::map<std::string, std::pair<double, double>>;

// A dataset.json-like object (what `srmpc fit --dataset` stores as front.dataset.dataset_json).
inline nlohmann::json DatasetJson(const std::string& target_output,
                                  const std::vector<std::string>& outputs,
                                  const std::vector<std::string>& inputs, const ScaleMap& scales,
                                  bool raw = false) {
  nlohmann::json vars = nlohmann::json::object();
  for (const auto& [name, os] : scales) vars[name] = {{"offset", os.first}, {"scale", os.second}};
  nlohmann::json variables = nlohmann::json::array();
  for (const auto& o : outputs) variables.push_back({{"name", o}, {"kind", "output"}});
  for (const auto& i : inputs) variables.push_back({{"name", i}, {"kind", "input"}});
  return {
      {"schema", "srmpc.dataset"},       {"schema_version", 1},
      {"target", target_output + "_t0"}, {"target_output", target_output},
      {"outputs", {target_output}},      {"values", raw ? "raw" : "scaled"},
      {"variables", variables},          {"scaler", {{"method", "zscore"}, {"variables", vars}}}};
}

// A front with one member per expression, the dataset metadata in the layout `srmpc fit
// --dataset` writes (front schema v3: the scaler once, inside dataset_json). Each label is the
// complexity the nodes give (default weights), as the front reader demands; a front's complexities
// increase strictly, so a member that is not more complex than the one before is padded with "+ 0"
// (same values and gradients) until it is.
inline sx::ParetoFront MakeFront(const std::vector<std::string>& features,
                                 const std::string& target, const nlohmann::json& dataset_json,
                                 const std::vector<sx::Expression>& exprs) {
  sx::ParetoFront f;
  f.producer = "test";
  f.target = target;
  f.features = features;
  f.dataset = {{"source", "dataset_dir"},
               {"target", target},
               {"features", features},
               {"dataset_json", dataset_json}};
  int previous = 0, c = 1;
  for (const auto& e : exprs) {
    sx::FrontMember m;
    m.expr = e;
    while (sx::Complexity(m.expr, sx::ComplexityWeights{}) <= previous)
      m.expr = Add(m.expr, C(0.0));
    m.complexity = previous = sx::Complexity(m.expr, sx::ComplexityWeights{});
    ++c;
    m.loss = 1.0 / c;
    m.validation_loss = 1.0 / c;
    f.members.push_back(m);
  }
  sx::ComputeScores(&f.members, 1e-30);
  return f;
}

}  // namespace srmpc::narx::test
