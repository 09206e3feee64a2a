// The closed-loop scenarios of ../shared/esp/SCENARIOS.md with every number fixed, the
// controller tuning they share, and a JSON file format that overrides any of them.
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
  int k = 0;            // first sample of the new set-point
  double H_m = 0;       // head set-point [m]
  double qc_m3h = 0;    // flow set-point [m3/h]
};

// The MPC tuning common to every controller (SCENARIOS.md "Common settings").
struct ControllerTuning {
  int Np = 8;                                // prediction horizon [samples], >= 1
  int Nc = 6;                                // control horizon (moves; blocked after), 1..Np
  std::array<double, 2> Q = {250.0, 800.0};  // weights on scaled (H, q_c) errors, >= 0
  std::array<double, 2> R = {1.0, 1.0};      // weights on scaled (f, Zc) moves, > 0
  std::array<double, 2> du_max = {1.0, 0.03};   // rate limits per sample [Hz, -], > 0
  std::array<double, 2> u_min = {30.0, 0.10};   // input bounds [Hz, -]
  std::array<double, 2> u_max = {60.0, 0.58};
  OffsetFreeFilterOptions filter;            // omega = 0, K = 1
  double time_limit_s = 30.0;                // wall-clock budget per controller iteration, > 0

  bool IsValid(std::string* error) const;
};

struct ScenarioSpec {
  std::string id;                        // "1", "1n", "2", "3" or a user's name
  int samples = 0;                       // closed-loop samples of Ts = 30 s
  double sample_time_s = 30.0;
  std::vector<SetpointChange> setpoints;  // sorted by k; the first one has k = 0
  esp::EnvelopeSpec envelope;            // the envelope in force (violations are counted on it)
  std::vector<esp::DisturbanceStep> disturbance_steps;  // unmeasured p_m / p_r steps
  std::vector<esp::InputBiasStep> bias_steps;           // implementation errors (measured)
  double noise_sigma_H_m = 0.0;
  double noise_sigma_qc_m3h = 0.0;
  std::uint64_t noise_seed = 20240101;
  // Plant start; by default the steady-state inputs of the first set-point.
  std::optional<esp::Inputs> initial_inputs;
  ControllerTuning tuning;

  bool IsValid(std::string* error) const;
  // The set-point in force at sample k.
  const SetpointChange& SetpointAt(int k) const;

  // The scenarios of SCENARIOS.md: "1" (disturbance rejection), "1n" (the same with noise),
  // "2" (tight envelope), "3" (all zones). Throws srmpc::Error for another id.
  static ScenarioSpec Builtin(const std::string& id);
};

// SCENARIOS.md's SP1: the nearest set-point to the paper's first one that 30-60 Hz can hold.
inline constexpr SetpointChange kSetpoint1{0, 38.0, 1.2};

// The built-in scenario `id`, with every key present in `config` (a JSON file, may be empty)
// replacing its value. Unknown keys and bad values are errors that name the file and the key.
ScenarioSpec LoadScenario(const std::string& id, const std::filesystem::path& config = {});

// Applies the keys of a scenario JSON object to `spec`; `source` names it in errors.
void ApplyScenarioJson(const nlohmann::json& j, const std::string& source, ScenarioSpec* spec);

// The full scenario as JSON (the same keys ApplyScenarioJson reads).
nlohmann::json ScenarioToJson(const ScenarioSpec& spec);

}  // namespace srmpc::rnmpc
