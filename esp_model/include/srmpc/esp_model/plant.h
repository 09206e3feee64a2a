// The plant as a controller sees it: sampled every Ts, with disturbance steps in p_m and p_r,
// input implementation errors (bias between commanded and applied inputs) and seeded Gaussian
// measurement noise on H and q_c. It is a thin layer over the one sampled-simulation loop
// (SimulateSampled, sampled.h): Run's per-sample callback asks the controller for its input from
// the measurement and hands the loop the interval with the bias, the disturbance steps and Ts
// applied. Used by the closed loop (scenario runner, robustness episodes).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "srmpc/common/random.h"
#include "srmpc/esp_model/sampled.h"
#include "srmpc/esp_model/simulator.h"

namespace srmpc::esp {

// A sustained step that starts at sample `k` (t = k Ts) and adds to what came before.
struct DisturbanceStep {
  int k = 0;
  double dpm_Pa = 0;  // added to the manifold pressure [Pa]
  double dpr_Pa = 0;  // added to the reservoir pressure [Pa]
};

struct InputBiasStep {
  int k = 0;
  double df_Hz = 0;  // applied f = commanded f + df [Hz]
  double dzc = 0;    // applied Zc = commanded Zc + dzc
};

// Seeded white Gaussian noise on the measured outputs, drawn from srmpc::Rng (xoshiro256** with
// our own Box-Muller transform), so the same seed gives the same noise with any standard library.
// Per sample: one draw for H, then one for q_c.
class MeasurementNoise {
 public:
  MeasurementNoise(double sigma_H_m = 0, double sigma_qc_m3h = 0, std::uint64_t seed = 1);
  // Adds noise to H_m and qc_m3h (no-op when both sigmas are 0).
  void Apply(Outputs* y);
  // One standard normal draw.
  double Normal();

 private:
  double sigma_H_, sigma_qc_;
  Rng rng_;
};

struct PlantOptions {
  double sample_time_s = 30.0;  // Ts [s], > 0
  Disturbances nominal;         // disturbances before any step
  std::vector<DisturbanceStep> disturbance_steps;
  std::vector<InputBiasStep> bias_steps;
  double noise_sigma_H_m = 0.0;     // measurement noise on H [m], >= 0
  double noise_sigma_qc_m3h = 0.0;  // measurement noise on q_c [m3/h], >= 0
  std::uint64_t noise_seed = 1;
  SimulatorOptions simulator;
  // true (default): a sample interval that fails to integrate keeps the state it started from
  // and the run goes on (the controller still gets a measurement, as from a real plant); false:
  // the run stops there. See SampledRunOptions.
  bool continue_after_failure = true;

  bool IsValid(std::string* error) const;
};

// What the plant reports at sample k (t = k Ts), before the input of [t_k, t_{k+1}) is applied.
struct PlantMeasurement {
  int k = 0;
  Outputs true_outputs;  // y_k without noise
  Outputs measured;      // y_k with noise; sample 0 (the steady start) has none
};

// Decides the commanded input over [t_k, t_{k+1}) from sample k's measurement.
using PlantController = std::function<Inputs(const PlantMeasurement&)>;

class Plant {
 public:
  // Starts at the steady state of `u0` with the nominal disturbances; throws srmpc::Error
  // if the options are invalid or that steady state does not exist.
  Plant(const Model& model, const PlantOptions& options, const Inputs& u0);

  const State& initial_state() const { return x0_; }
  // Outputs at sample 0 (the steady state of u0, noise-free).
  const Outputs& initial_outputs() const { return y0_; }
  Disturbances DisturbancesAt(int k) const;
  Inputs Applied(const Inputs& commanded, int k) const;

  // Runs samples 0..n-1 from the start through SimulateSampled: decide(k) is called in order,
  // and its input, plus the bias in force at k, is held over [t_k, t_{k+1}) with the
  // disturbances in force at k. Every call starts again from the steady start with the noise
  // generator at its seed, so a run is a function of the options and of `decide` alone.
  SampledRunSummary Run(int n, const PlantController& decide);

 private:
  Simulator sim_;
  PlantOptions options_;
  State x0_;
  Outputs y0_;
};

}  // namespace srmpc::esp
