// The closed-loop scenarios (docs/scenarios.md) with every number fixed, the controller tuning
// they share, and a JSON file format that overrides any of them.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "srmpc/esp_model/envelope.h"
#include "srmpc/esp_model/plant.h"
#include "srmpc/rnmpc/offset_free_filter.h"

namespace srmpc::rnmpc {

struct SetpointChange {
  int k = 0;          // first sample of the new set-point
  double H_m = 0;     // head set-point [m]
  double qc_m3h = 0;  // flow set-point [m3/h]
};

// The scaling of the cost, the same for every controller so that costs compare across them:
// the standard deviations of the single-zone NARX data set's training rows (the z-score scaler
// of `srmpc narx` on `srmpc datagen --campaign single` with its defaults), to five digits.
inline constexpr double kCostScaleH = 32.243;    // [m]
inline constexpr double kCostScaleQc = 0.86035;  // [m3/h]
inline constexpr double kCostScaleF = 9.2232;    // [Hz]
inline constexpr double kCostScaleZc = 0.14408;  // [-]

// Which offset correction the envelope rows of a constraint model carry. The paper constrains
// each ensemble model's own prediction y^p and uses the corrected nominal only in the cost.
enum class ConstraintCorrection {
  kNone,     // "none": each model's own prediction (the paper's form; default)
  kOwn,      // "own": each model shifted by its own offset-free correction
  kNominal,  // "nominal": every model shifted by the nominal model's correction
};
const char* ToString(ConstraintCorrection c);  // "none", "own", "nominal"
// "none" / "own" / "nominal" -> *out; false (and *out untouched) for anything else.
bool Parse(const std::string& text, ConstraintCorrection* out);

// The MPC tuning common to every controller (docs/scenarios.md "Common settings").
struct ControllerTuning {
  int Np = 8;                                  // prediction horizon [samples], >= 1
  int Nc = 6;                                  // control horizon (moves; blocked after), 1..Np
  std::array<double, 2> Q = {250.0, 800.0};    // weights on scaled (H, q_c) errors, >= 0
  std::array<double, 2> R = {1.0, 1.0};        // weights on scaled (f, Zc) moves, > 0
  std::array<double, 2> du_max = {1.0, 0.03};  // rate limits per sample [Hz, -], > 0
  std::array<double, 2> u_min = {30.0, 0.10};  // input bounds [Hz, -]
  std::array<double, 2> u_max = {60.0, 0.58};
  // Scales Q and R act on (cost = sum Q_i ((y_i - r_i) / y_scale_i)^2 + R_i (du_i / u_scale_i)^2).
  std::array<double, 2> y_scale = {kCostScaleH, kCostScaleQc};  // [m, m3/h], > 0
  std::array<double, 2> u_scale = {kCostScaleF, kCostScaleZc};  // [Hz, -], > 0
  OffsetFreeFilterOptions filter;                               // omega = 0, K = 1
  // The correction every controller uses: the paper's filter (above) or the Kalman
  // disturbance estimator (offset_free_filter.h) with `kalman`'s variances.
  OffsetFilterKind offset_filter = OffsetFilterKind::kPaper;
  KalmanFilterOptions kalman;
  double time_limit_s = 30.0;  // wall-clock budget per controller iteration, > 0

  bool IsValid(std::string* error) const;
};

// Size limits of a run file, checked before anything is stored (docs/reliability.md): samples
// (and every integer field) at most 10^6 in magnitude, at most 10^4 entries in each of
// setpoints, disturbance_steps and bias_steps.
inline constexpr long long kMaxScenarioSamples = 1000000;
inline constexpr std::size_t kMaxScenarioEvents = 10000;

struct ScenarioSpec {
  std::string id;   // "1", "1n", "2", "3", "3t" or a user's name
  int samples = 0;  // closed-loop samples of Ts = 30 s
  double sample_time_s = 30.0;
  std::vector<SetpointChange> setpoints;  // sorted by k; the first one has k = 0
  esp::EnvelopeSpec envelope;             // the envelope in force (violations are counted on it)
  std::vector<esp::DisturbanceStep> disturbance_steps;  // unmeasured p_m / p_r steps
  std::vector<esp::InputBiasStep> bias_steps;           // implementation errors (measured)
  double noise_sigma_H_m = 0.0;
  double noise_sigma_qc_m3h = 0.0;
  std::uint64_t noise_seed = 20240101;
  // Plant start; by default the steady-state inputs of the first set-point.
  std::optional<esp::Inputs> initial_inputs;
  ControllerTuning tuning;
  // The constraint form and the envelope back-off [m] (finite, >= 0) of every controller.
  ConstraintCorrection constraint_correction = ConstraintCorrection::kNone;
  double envelope_backoff_m = 0.0;

  // Also the physics rule of docs/scenarios.md: the initial inputs inside the tuning's input
  // box; every set-point reachable at steady state by the nominal plant with inputs in that box
  // and inside the envelope band in force.
  bool IsValid(std::string* error) const;
  // The set-point in force at sample k.
  const SetpointChange& SetpointAt(int k) const;

  // The built-in scenarios: "1" (disturbance rejection), "1n" (the same with noise), "2"
  // (tight envelope), "3" (all zones), "3t" (scenario 3's schedule on the tight envelope, last
  // set-point under its H_max). Throws srmpc::Error for another id.
  static ScenarioSpec Builtin(const std::string& id);
};

// SP1: the nearest set-point to the paper's first one that 30-60 Hz can hold.
inline constexpr SetpointChange kSetpoint1{0, 38.0, 1.2};

// The ids ScenarioSpec::Builtin knows, in table order.
const std::vector<std::string>& BuiltinScenarioIds();

// The built-in scenario `id`, with every key present in `config` (a JSON file, may be empty)
// replacing its value. Unknown keys and bad values are errors that name the file and the key.
ScenarioSpec LoadScenario(const std::string& id, const std::filesystem::path& config = {});

// Applies the keys of a scenario JSON object to `spec`; `source` names it in errors.
void ApplyScenarioJson(const nlohmann::json& j, const std::string& source, ScenarioSpec* spec);

// The full scenario as JSON (the same keys ApplyScenarioJson reads).
nlohmann::json ScenarioToJson(const ScenarioSpec& spec);

}  // namespace srmpc::rnmpc
