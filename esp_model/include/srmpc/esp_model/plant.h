// The plant as a controller sees it: sampled every Ts, with disturbance steps in p_m and p_r,
// input implementation errors (bias between commanded and applied inputs) and seeded Gaussian
// measurement noise on H and q_c. Built on Simulator; used by the scenario runner and datagen.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "srmpc/common/random.h"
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

  bool IsValid(std::string* error) const;
};

struct PlantSample {
  int k = 0;         // sample index; t = k Ts
  Inputs commanded;  // what the controller asked for over [t_k, t_k+1)
  Inputs applied;    // commanded + bias (what the pump actually got)
  Disturbances disturbances;
  Outputs true_outputs;  // y_{k+1} without noise
  Outputs measured;      // y_{k+1} with noise
  StepSummary integration;
};

class Plant {
 public:
  // Starts at the steady state of `u0` with the nominal disturbances; throws srmpc::Error
  // if the options are invalid or that steady state does not exist.
  Plant(const Model& model, const PlantOptions& options, const Inputs& u0);

  int k() const { return k_; }
  double time_s() const { return k_ * options_.sample_time_s; }
  const State& state() const { return x_; }
  // Outputs at the current sample with the input of the previous interval (noise-free).
  const Outputs& outputs() const { return y_; }
  Disturbances DisturbancesAt(int k) const;
  Inputs Applied(const Inputs& commanded, int k) const;

  // Applies `commanded` (plus bias) over one sample and advances to k + 1. On an integrator
  // failure the state is kept and the sample's integration summary says so.
  PlantSample Step(const Inputs& commanded);

 private:
  Simulator sim_;
  PlantOptions options_;
  MeasurementNoise noise_;
  State x_;
  Outputs y_;
  int k_ = 0;
};

}  // namespace srmpc::esp
