// Tiny data sets and fronts on disk for the front-selection tests (ensemble select, manifest
// build): raw values, unit scalers, so that a model's physical value is its expression's value.
#pragma once

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "narx/runtime_test_util.h"
#include "srmpc/sr_engine/pareto.h"

namespace srmpc::rnmpc::test {

namespace fs = std::filesystem;
using narx::test::ScaleMap;

inline const ScaleMap kUnitScales = {
    {"H", {0.0, 1.0}}, {"qc", {0.0, 1.0}}, {"f", {0.0, 1.0}}, {"zc", {0.0, 1.0}}};

// dir/{train,validation,test}.csv and dataset.json for output `out`: `columns` (target first)
// and `rows` in time order, the first n_train rows train, the next n_validation validation.
inline void WriteDataset(const fs::path& dir, const std::string& out,
                         const std::vector<std::string>& columns,
                         const std::vector<std::vector<double>>& rows, int n_train,
                         int n_validation) {
  fs::create_directories(dir);
  nlohmann::json meta =
      narx::test::DatasetJson(out, {"H", "qc"}, {"f", "zc"}, kUnitScales, /*raw=*/true);
  meta["splits"] = {{"train", "train.csv"}, {"validation", "validation.csv"}, {"test", "test.csv"}};
  meta["split"] = {{"method", "chrono"}, {"rows_in_time_order", true}};
  meta["lags"] = {{"first_target_sample", 1}};
  meta["columns"] = nlohmann::json::array();
  for (std::size_t c = 0; c < columns.size(); ++c) {
    meta["columns"].push_back({{"name", columns[c]}, {"role", c == 0 ? "target" : "feature"}});
  }
  meta["features"] = std::vector<std::string>(columns.begin() + 1, columns.end());
  std::ofstream(dir / "dataset.json") << meta.dump(2);
  const int ends[] = {n_train, n_train + n_validation, static_cast<int>(rows.size())};
  const char* names[] = {"train.csv", "validation.csv", "test.csv"};
  int r = 0;
  for (int s = 0; s < 3; ++s) {
    std::ofstream f(dir / names[s]);
    f.precision(17);
    for (std::size_t c = 0; c < columns.size(); ++c) f << (c ? "," : "") << columns[c];
    f << "\n";
    for (; r < ends[s]; ++r) {
      for (std::size_t c = 0; c < rows[r].size(); ++c) f << (c ? "," : "") << rows[r][c];
      f << "\n";
    }
  }
}

// `e` grown to exactly `complexity` nodes (default weights) without changing its values or
// gradients: "+ 0" adds two nodes, "+ (-0)" three, and a constant c written as -(-c) one more.
// The front reader checks every label against the nodes, so a fixture written to disk must
// have the complexities it claims. A label the nodes cannot give (fewer nodes than the
// expression has, or one more than a non-constant) leaves `e` as it is: such a front may only
// be used in memory (the selection rules read the labels), never written and read back.
inline sr::Expression PadToComplexity(sr::Expression e, int complexity) {
  const auto nodes = [](const sr::Expression& x) {
    return sr::Complexity(x, sr::ComplexityWeights{});
  };
  int d = complexity - nodes(e);
  if (d == 1 && e.nodes.size() == 1 && e.nodes[0].op == sr::Op::kConstant) {
    return sr::MakeUnary(sr::Op::kNeg, sr::MakeConstant(-e.constants[0]));
  }
  if (d == 1 || d < 0) return e;
  if (d % 2 == 1) {
    e = narx::test::Add(e, sr::MakeUnary(sr::Op::kNeg, narx::test::C(0.0)));
    d -= 3;
  }
  for (; d > 0; d -= 2) e = narx::test::Add(e, narx::test::C(0.0));
  return e;
}

// A front for `out` over features {<out>_t1, f_t0} with the given members; validation losses
// set to `losses` (what the selection rules judge) and complexities to `complexities` (each
// member's expression padded to that many nodes, see PadToComplexity). The training losses are
// 1, 1/2, 1/4, ...: a front is strictly decreasing in its training loss (sr::FrontFromJson
// refuses a dominated member), whatever the validation losses do.
inline sr::ParetoFront Front(const std::string& out, const std::vector<sr::Expression>& exprs,
                             const std::vector<int>& complexities,
                             const std::vector<double>& losses) {
  sr::ParetoFront f = narx::test::MakeFront(
      {out + "_t1", "f_t0"}, out + "_t0",
      narx::test::DatasetJson(out, {"H", "qc"}, {"f", "zc"}, kUnitScales), exprs);
  for (std::size_t i = 0; i < f.members.size(); ++i) {
    f.members[i].expr = PadToComplexity(exprs[i], complexities[i]);
    f.members[i].complexity = complexities[i];
    f.members[i].validation_loss = losses[i];
    f.members[i].loss = std::ldexp(1.0, -static_cast<int>(i));
  }
  return f;
}

}  // namespace srmpc::rnmpc::test
