// The model runtime: one NARX model y(t) = F(regressors) taken from a Pareto front (or typed by
// hand), evaluated in PHYSICAL units. The front's expression works on scaled regressors
// (the dataset's scaler, copied into the front JSON); NarxModel applies the scaler on the way in
// and out, so callers pass H in m, f in Hz, ... and get dF/d(regressor) in physical units too.
//
// Regressor names follow the dataset convention "<variable>_t<lag>" (narx_builder.h): for the
// model of target y(t), "H_t1" = H(t-1), "f_t0" = the input in force over the interval that
// ends at t (the one that produced y(t)), "zc_t1" = the one before.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "srmpc/narx/scaler.h"
#include "srmpc/sr_engine/expression.h"
#include "srmpc/sr_engine/pareto.h"

namespace srmpc::narx {

using sr::MemberSelection;  // rule / complexity / index (sr_engine/pareto.h)

// Fixed sizes that keep Evaluate/ValueAndGradient off the heap (stack arrays); models beyond
// them are rejected when loaded. The gradient is computed kJetWidth regressors per pass.
inline constexpr int kMaxRegressors = 64;
inline constexpr int kMaxConstants = 64;
inline constexpr int kJetWidth = 8;

// Splits "H_t1" into ("H", 1). False unless the name ends in "_t<digits>" after a non-empty
// variable name.
bool ParseRegressorName(const std::string& name, std::string* variable, int* lag);

struct NarxRegressor {
  std::string name;      // "H_t1"
  std::string variable;  // "H"
  int lag = 0;           // 0 only for inputs (the input in force over the target's interval)
  bool is_output = false;
  // A cache of the data set's narx::Scaler entry for `variable` (identity for raw data sets),
  // copied when the model is built so that Evaluate needs no look-up by name; the map itself is
  // VariableScale::Scale / Unscale, the one place it is written out.
  VariableScale scaling;
};

class NarxModel {
 public:
  NarxModel() = default;

  // Member `member` of `front`; the front must carry the dataset metadata (target output,
  // outputs, scaler) that `srmpc fit --dataset` writes. Throws srmpc::Error naming `source`.
  static NarxModel FromFront(const sr::ParetoFront& front, int member, const std::string& source);
  // Reads a front file and selects a member.
  static NarxModel FromFile(const std::filesystem::path& front_file,
                            const MemberSelection& selection = {});
  // A hand-typed equation (sr::ParseInfix syntax) over the regressor names of a data set's
  // dataset.json `dataset_meta`, for its target output. `scaled` says whether the equation is
  // written on scaled variables (as the SR engine fits them; the paper's tables) or on
  // physical ones. Throws srmpc::Error pointing at the offending character.
  static NarxModel FromInfix(const std::string& equation, const nlohmann::json& dataset_meta,
                             bool scaled, const std::string& source);

  const std::string& output() const { return output_; }  // short name of the target ("H")
  const std::string& source() const { return source_; }  // "file.json#complexity=9"
  const std::vector<NarxRegressor>& regressors() const { return regressors_; }
  int num_regressors() const { return static_cast<int>(regressors_.size()); }
  int RegressorIndex(const std::string& name) const;  // -1 if absent
  int max_output_lag() const;                         // largest lag over output regressors
  int max_input_lag() const;                          // largest lag over input regressors
  // True when the expression reads at least one input regressor: a model without one predicts
  // the same whatever the inputs do, so a constraint row on it constrains no move.
  bool DependsOnInputs() const;
  int complexity() const { return complexity_; }
  const sr::Expression& expression() const { return expr_; }  // on scaled regressors
  // The Scaler's entry of the output (a cache, like NarxRegressor::scaling).
  const VariableScale& output_scaling() const { return y_scaling_; }
  double output_offset() const { return y_scaling_.offset; }
  double output_scale() const { return y_scaling_.scale; }

  // y(t) [physical] for physical regressors x[num_regressors()]. Non-finite when the
  // expression cannot be evaluated there. No allocation.
  double Evaluate(const double* x) const;
  // Value and dy/dx[i] in physical units (grad has num_regressors() entries). No allocation.
  double ValueAndGradient(const double* x, double* grad) const;

  // Infix string (physical variable names; constants in the scaled form the model uses).
  std::string Infix() const;

 private:
  // Shared by FromFront and FromInfix: `front_dataset` is the front's "dataset" object (or a
  // dataset.json); errors start with `where`.
  static NarxModel Build(const sr::Expression& expr, int complexity,
                         const std::vector<std::string>& features, const std::string& target,
                         const nlohmann::json& front_dataset, const std::string& where,
                         const std::string& source);

  std::string output_, source_;
  std::vector<NarxRegressor> regressors_;  // one per expression feature, in feature order
  sr::Expression expr_;
  int complexity_ = 0;
  VariableScale y_scaling_;  // identity for raw data sets
  int stack_depth_ = 0;
};

}  // namespace srmpc::narx
