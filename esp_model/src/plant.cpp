#include "srmpc/esp_model/plant.h"

#include <cmath>

#include "srmpc/common/error.h"
#include "srmpc/common/validation.h"
#include "srmpc/esp_model/steady_state.h"
#include "srmpc/esp_model/zones.h"

namespace srmpc::esp {
namespace {

// The disturbances in force from every step on, and the inputs the bias makes of the corners of
// the operating box, must stay in the model's physical domain (ValidateInputs): a p_r step that
// empties the reservoir or a bias that drives f below 0 is a bad scenario, not a plant.
bool StepsInDomain(const PlantOptions& o, std::string* error) {
  std::vector<int> ks = {0};
  for (const auto& s : o.disturbance_steps) ks.push_back(s.k);
  for (const auto& s : o.bias_steps) ks.push_back(s.k);
  for (int k : ks) {
    Disturbances d = o.nominal;
    for (const auto& s : o.disturbance_steps) {
      if (k >= s.k) d.pm_Pa += s.dpm_Pa, d.pr_Pa += s.dpr_Pa;
    }
    Inputs bias{0.0, 0.0};
    for (const auto& s : o.bias_steps) {
      if (k >= s.k) bias.f_Hz += s.df_Hz, bias.zc += s.dzc;
    }
    std::string e;
    bool ok = ValidateInputs(Inputs(), d, &e);
    for (double f : {kFMin, kFMax}) {
      for (double zc : {kZcMin, kZcMax}) {
        if (ok) ok = ValidateInputs({f + bias.f_Hz, zc + bias.zc}, d, &e);
      }
    }
    if (!ok) {
      if (error) {
        *error = "plant options: from sample k = " + std::to_string(k) +
                 " on, the disturbance and input-bias steps leave the model's domain: " + e;
      }
      return false;
    }
  }
  return true;
}

}  // namespace

MeasurementNoise::MeasurementNoise(double sigma_H_m, double sigma_qc_m3h, std::uint64_t seed)
    : sigma_H_(sigma_H_m), sigma_qc_(sigma_qc_m3h), rng_(seed) {}

double MeasurementNoise::Normal() { return rng_.Normal(); }

void MeasurementNoise::Apply(Outputs* y) {
  if (sigma_H_ == 0 && sigma_qc_ == 0) return;
  y->H_m += sigma_H_ * Normal();
  y->qc_m3h += sigma_qc_ * Normal();
}

bool PlantOptions::IsValid(std::string* error) const {
  if (!(std::isfinite(sample_time_s) && sample_time_s > 0))
    return Fail(error, "plant.sample_time_s: must be > 0");
  if (!std::isfinite(nominal.pm_Pa) || !std::isfinite(nominal.pr_Pa))
    return Fail(error, "plant.nominal: must be finite");
  if (!(noise_sigma_H_m >= 0 && std::isfinite(noise_sigma_H_m)))
    return Fail(error, "plant.noise_sigma_H_m: must be finite and >= 0");
  if (!(noise_sigma_qc_m3h >= 0 && std::isfinite(noise_sigma_qc_m3h)))
    return Fail(error, "plant.noise_sigma_qc_m3h: must be finite and >= 0");
  for (const auto& s : disturbance_steps) {
    if (s.k < 0 || !std::isfinite(s.dpm_Pa) || !std::isfinite(s.dpr_Pa)) {
      return Fail(error,
                  "plant.disturbance_steps: must have k >= 0 and finite steps (step at k = " +
                      std::to_string(s.k) + ")");
    }
  }
  for (const auto& s : bias_steps) {
    if (s.k < 0 || !std::isfinite(s.df_Hz) || !std::isfinite(s.dzc)) {
      return Fail(error, "plant.bias_steps: must have k >= 0 and finite steps (step at k = " +
                             std::to_string(s.k) + ")");
    }
  }
  if (!StepsInDomain(*this, error)) return false;
  return simulator.IsValid(error);
}

Plant::Plant(const Model& model, const PlantOptions& options, const Inputs& u0)
    : sim_(model, options.simulator), options_(options) {
  std::string error;
  if (!options_.IsValid(&error)) throw Error(error);
  const SteadyState ss = SolveSteadyState(model, u0, DisturbancesAt(0));
  if (!ss.IsSolutionUsable())
    throw Error("plant start: no steady state at the initial inputs: " + ss.message);
  x0_ = ss.x;
  y0_ = ss.y;
}

Disturbances Plant::DisturbancesAt(int k) const {
  Disturbances d = options_.nominal;
  for (const auto& s : options_.disturbance_steps) {
    if (k >= s.k) {
      d.pm_Pa += s.dpm_Pa;
      d.pr_Pa += s.dpr_Pa;
    }
  }
  return d;
}

Inputs Plant::Applied(const Inputs& commanded, int k) const {
  Inputs u = commanded;
  for (const auto& s : options_.bias_steps) {
    if (k >= s.k) {
      u.f_Hz += s.df_Hz;
      u.zc += s.dzc;
    }
  }
  return u;
}

SampledRunSummary Plant::Run(int n, const PlantController& decide) {
  MeasurementNoise noise(options_.noise_sigma_H_m, options_.noise_sigma_qc_m3h,
                         options_.noise_seed);
  SampledRunOptions run_options;
  run_options.continue_after_failure = options_.continue_after_failure;
  State x = x0_;
  const auto on_sample = [&](int k, const Outputs& y) {
    PlantMeasurement m{k, y, y};
    // The start is the steady state the experiment was set up at, known exactly; every later
    // sample is a measurement (one H draw, then one q_c draw, per sample from k = 1 on).
    if (k > 0) noise.Apply(&m.measured);
    const Inputs commanded = decide(m);
    return SampleInterval{Applied(commanded, k), DisturbancesAt(k), options_.sample_time_s};
  };
  return SimulateSampled(&sim_, &x, y0_, n, on_sample, run_options);
}

}  // namespace srmpc::esp
