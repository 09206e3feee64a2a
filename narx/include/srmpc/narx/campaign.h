// Data-generation campaigns: an LHS excitation (excitation.h) applied to the mechanistic ESP
// plant (srmpc::esp_model), sampled every 30 s, optionally with seeded measurement noise and
// slowly varying manifold/reservoir pressures. Campaigns run in parallel with TBB; every random
// stream is derived from (seed, campaign name), so results do not depend on the thread count nor
// on which other campaigns run alongside.
//
// Record convention ("input timing: from sample"): row k holds the time t_k = k Ts, the outputs
// y_k measured at t_k (produced by the input held during [t_{k-1}, t_k), docs/plant.md
// section 5), and the input u_k and disturbances d_k applied from t_k over [t_k, t_{k+1}).
// Row 0 is the steady state at the centre of the box. This is how a controller or a plant
// historian logs data, and `srmpc narx --from-csv` reads a campaign.csv exactly like a user's
// file.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "srmpc/esp_model/model.h"
#include "srmpc/esp_model/simulator.h"
#include "srmpc/narx/excitation.h"

namespace srmpc::narx {

enum class DisturbanceMode {
  kNominal,     // p_m, p_r held at `nominal` throughout
  kSlowRandom,  // piecewise-linear between random knots every period_samples (ZOH per sample)
};

const char* ToString(DisturbanceMode mode);

struct DisturbanceOptions {
  DisturbanceMode mode = DisturbanceMode::kNominal;
  esp::Disturbances nominal;  // used by kNominal [Pa g]
  // Knot ranges for kSlowRandom [Pa g]: the span recorded on the LEA rig (docs/plant.md section 6).
  double pm_min_Pa = 3.5e3, pm_max_Pa = 1.76e4;
  double pr_min_Pa = 1.675e5, pr_max_Pa = 2.285e5;
  // Spacing of the random knots [samples], >= 1; 240 samples = 2 h, the plant's settling time.
  int period_samples = 240;

  bool IsValid(std::string* error) const;
};

struct NoiseOptions {
  bool enabled = false;        // add white Gaussian noise to the recorded H and q_c
  double sigma_H_m = 0.1;      // standard deviation on H [m], >= 0
  double sigma_qc_m3h = 0.01;  // standard deviation on q_c [m3/h], >= 0
};

struct CampaignOptions {
  // Campaign name, used for the folder and to derive the random streams; [A-Za-z0-9_-]+.
  std::string name = "single";
  // Levels box, length (num_samples = recorded rows) and hold range.
  ExcitationOptions excitation;
  double sample_time_s = 30.0;  // Ts [s], > 0
  NoiseOptions noise;
  DisturbanceOptions disturbances;
  esp::SimulatorOptions simulator;
  std::uint64_t seed = 1;  // the user's seed; streams derive from (seed, name)

  bool IsValid(std::string* error) const;
};

// "single", "zone1", "zone2", "zone3", "zone4".
const std::vector<std::string>& DefaultCampaignNames();
// Default options of a named campaign: single = f 30-60 Hz, Zc 0.10-0.60 (the paper's data
// generation range); zoneN = esp::ZoneBox(N). 40,000 samples, holds 1-150. Throws srmpc::Error
// for another name.
CampaignOptions DefaultCampaignOptions(const std::string& name);

struct CampaignSample {
  double t_s = 0;       // k Ts [s]
  esp::Inputs u;        // applied over [t_k, t_{k+1})
  esp::Disturbances d;  // applied over [t_k, t_{k+1})
  esp::Outputs y;       // at t_k, with measurement noise on H and q_c when enabled
  esp::Outputs y_true;  // at t_k, noise-free
};

enum class CampaignStatus {
  kNotRun,
  kSuccess,
  kInvalidOptions,
  kNoSteadyState,      // the start point (box centre) has no steady state
  kIntegratorFailure,  // CVODES failed on some interval (message names the sample)
};

const char* ToString(CampaignStatus status);

struct CampaignSummary {
  CampaignStatus status = CampaignStatus::kNotRun;
  std::string message = "RunCampaign was not called";
  long samples = 0;           // rows recorded
  long integrator_steps = 0;  // internal BDF steps, all intervals
  long rhs_evaluations = 0;
  long jacobian_evaluations = 0;
  double wall_time_s = 0;
  bool IsSolutionUsable() const { return status == CampaignStatus::kSuccess; }
  // One line for logs: status, message and the main counts.
  std::string BriefReport() const;
};

struct Campaign {
  CampaignOptions options;
  Excitation excitation;
  std::vector<CampaignSample> samples;  // num_samples rows on success
  CampaignSummary summary;
};

// Called from worker threads with the number of samples just simulated (thread-safe callers
// only); used for progress lines.
using ProgressCallback = std::function<void(long new_samples)>;

// Runs one campaign; never throws, the summary tells the outcome.
Campaign RunCampaign(const esp::Model& model, const CampaignOptions& options,
                     const ProgressCallback& progress = {});

// Runs campaigns in parallel on at most `threads` TBB workers (0 = TBB's default). The result
// is independent of `threads`.
std::vector<Campaign> RunCampaigns(const esp::Model& model,
                                   const std::vector<CampaignOptions>& options, int threads,
                                   const ProgressCallback& progress = {});

// campaign.csv: t_s,f_Hz,zc,pm_Pa,pr_Pa,H_m,qc_m3h,p_in_Pa,p_c_Pa,h_m,q_m_m3s,p_bh_Pa and, with
// noise, H_true_m,qc_true_m3h. Numbers are written in shortest round-trip form.
std::string CampaignCsv(const Campaign& campaign);
// campaign.json: schema "srmpc.campaign" v1 (options, stream seeds, box, column units, the
// record convention). No timings, so that files are byte-identical across runs.
nlohmann::json CampaignJson(const Campaign& campaign);

inline constexpr const char* kCampaignSchema = "srmpc.campaign";
// Version 2: the LHS, noise and disturbance streams come from srmpc::Rng (xoshiro256**; version
// 1 used std::mt19937_64), recorded as "rng". Version 1 files still load.
inline constexpr int kCampaignSchemaVersion = 2;

}  // namespace srmpc::narx
