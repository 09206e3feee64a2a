// Robustness campaigns (docs/robustness.md): many short episodes, each on a perturbed plant with
// set-points near the envelope's limits, unmeasured disturbance steps and optional input bias
// and noise, run by every controller with its NOMINAL models; the per-episode metrics
// (episodes.csv) and the aggregates with Wilson intervals and exact McNemar comparisons
// (robustness.json, robustness.md). The thread pool and the files of a campaign folder are in
// the CLI (apps/srmpc/cmd_robustness.cpp); everything here is deterministic and single-threaded.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "srmpc/esp_model/model.h"
#include "srmpc/esp_model/perturbation.h"
#include "srmpc/narx/manifest.h"
#include "srmpc/rnmpc/closed_loop.h"
#include "srmpc/rnmpc/controllers.h"
#include "srmpc/rnmpc/scenario.h"

namespace srmpc::rnmpc {

// Schema version of a campaign folder's campaign.json (srmpc.robustness_campaign) and of its
// report.json (srmpc.robustness). Version 2: episodes draw from srmpc::Rng (xoshiro256**, named in
// their "rng" field); version 1 drew from std::mt19937_64. Version 1 reports still load; a
// version 1 folder cannot be resumed (its episodes came from the other streams).
inline constexpr int kRobustnessSchemaVersion = 2;

// What an episode draws (docs/robustness.md, "One episode"); every field is a key of the
// campaign JSON file (--config). Draws are uniform unless stated otherwise.
struct CampaignConfig {
  double wear_min = 0.85, wear_max = 1.0;             // pump wear w
  double mu_scale_min = 0.5, mu_scale_max = 3.0;      // x 0.012 Pa s, log-uniform
  double rho_scale_min = 0.97, rho_scale_max = 1.03;  // x 836.8898 kg/m3
  double IP_scale_min = 0.7, IP_scale_max = 1.3;      // x 2.7e-8 m3/(s Pa)
  double kc_scale_min = 0.9, kc_scale_max = 1.1;      // x k_c
  double pr_offset_bar = 0.3;                         // p_r = nominal + U(-a, a)
  double pr_step_bar = 0.2;  // one unmeasured p_r step of U(-a, a) at a random sample
  double pm_offset_bar = 0.5;
  double pm_step_bar = 0.5;
  double bias_probability = 0.5;  // a sustained input bias, on f or on Zc (even odds)
  double bias_f_Hz = 1.5;         // f bias U(-a, a) [Hz]
  double bias_zc = 0.02;          // Zc bias U(-a, a)
  double noise_probability = 0.5;
  double noise_sigma_H_m = 0.3;
  double noise_sigma_qc_m3h = 0.02;
  int setpoints_min = 3, setpoints_max = 5;
  int hold_min = 40, hold_max = 80;  // samples each set-point is held
  // Set-points are the nominal steady states of inputs drawn uniformly in this box that lie in
  // the envelope band in force with a margin >= near_limit_min_m; a share near_limit_share of
  // them (randomised rounding) also have margin <= near_limit_max_m.
  double sp_f_min_Hz = 30, sp_f_max_Hz = 60, sp_zc_min = 0.10, sp_zc_max = 0.58;
  double near_limit_min_m = 2.0, near_limit_max_m = 15.0;
  double near_limit_share = 0.5;
  double tight_probability = 0.5;  // the tight envelope (scenario 2's), else the standard one
  // Events (the steps and the bias) start at a random sample in [event_margin, L - event_margin).
  int event_margin = 10;
  // Perturbed plants drawn in a row for one first set-point; then the set-points (and the
  // envelope) are drawn again too (at most 20 times before the episode is an error).
  int max_redraws = 200;
  // A perturbed plant is drawn again unless its start (the steady state of the first
  // set-point's nominal inputs) lies inside the band in force with at least this margin [m].
  double start_margin_min_m = 0.0;
  // The controllers' constraint form and back-off (docs/scenarios.md), the same for all.
  ConstraintCorrection constraint_correction = ConstraintCorrection::kNone;
  double envelope_backoff_m = 0.0;

  bool IsValid(std::string* error) const;
};

// The defaults with every key of `path` (a JSON object; empty path: none) replacing its value.
// Unknown keys and bad values are errors naming the file and the key.
CampaignConfig LoadCampaignConfig(const std::filesystem::path& path);
nlohmann::json CampaignConfigToJson(const CampaignConfig& c);

// One episode: the perturbed plant and the scenario the controllers run on it.
struct EpisodeDraw {
  int episode = 0;
  std::uint64_t seed = 0;  // the episode's generator seed (from the campaign seed and i)
  esp::Perturbation perturbation;
  esp::Parameters plant_params;          // perturbation applied to the nominal parameters
  esp::Disturbances plant_disturbances;  // the perturbed p_m, p_r before the steps
  bool tight = false;
  esp::DisturbanceStep pr_step, pm_step;
  std::string bias_input = "none";  // "none", "f" or "zc"
  esp::InputBiasStep bias;
  bool noise = false;
  int near_limit_setpoints = 0;
  int redraws = 0;    // perturbed plants rejected before this one
  ScenarioSpec spec;  // set-points, steps, bias, noise, envelope, initial inputs
};

// The episode seed of episode i: a hash of (seed, i), independent of everything else.
std::uint64_t EpisodeSeed(std::uint64_t seed, int episode);

// Draws episode `episode` of a campaign seeded with `seed`, from one generator seeded with
// EpisodeSeed(seed, episode). Throws srmpc::Error when 20 draws of the set-points in a row
// each see max_redraws + 1 perturbed plants rejected.
EpisodeDraw DrawEpisode(const CampaignConfig& config, const esp::Model& nominal, std::uint64_t seed,
                        int episode);

// A controller of the campaign: its key in the reports ("NMPC_MM", "NMPC_SRM", "RNMPC_SZ",
// "RNMPC_MZ_1234" for RNMPC_MZ with the ensemble {1, 2, 3, 4}) and how to build it.
struct CampaignController {
  std::string key;
  ControllerConfig config;
};
// "NMPC_SRM,RNMPC_MZ" and "1;1,2" -> the controllers, RNMPC_MZ once per ensemble, in order.
std::vector<CampaignController> ParseCampaignControllers(const std::string& controllers,
                                                         const std::string& ensembles);

// One row of episodes.csv: the per-episode metrics of one controller and the drawn parameters.
struct EpisodeRow {
  int episode = 0;
  std::string controller;
  bool finished = false;  // the run went through all its samples
  int samples = 0;
  int violation_samples = 0;
  double worst_violation_m = 0, min_margin_m = 0;
  double iae_H = 0, iae_qc = 0;  // sum over the run of |r - y_plant|
  // Per set-point (in order): r - y at the last sample before the next set-point, and the
  // samples to settle into the 2 % band (-1: not settled).
  std::vector<double> final_offset_H, final_offset_qc;
  std::vector<int> settling_H, settling_qc;
  int fallbacks = 0;
  double solve_mean_ms = 0, solve_p99_ms = 0, solve_max_ms = 0;
  // the draw
  std::string envelope;  // "standard" or "tight"
  double wear = 1, mu_Pa_s = 0, rho_kg_m3 = 0, IP = 0, k_c = 0, pr_Pa = 0, pm_Pa = 0;
  int pr_step_k = 0, pm_step_k = 0;
  double pr_step_Pa = 0, pm_step_Pa = 0;
  std::string bias_input = "none";
  int bias_k = 0;
  double bias_value = 0;
  bool noise = false;
  std::vector<SetpointChange> setpoints;
  int near_limit_setpoints = 0;
  int redraws = 0;
  std::string error;  // why the run did not finish (commas and newlines replaced)
};

// The plant trajectory of one run, for the envelope-plane figure (trajectories.csv).
struct TrajectoryPoint {
  int k = 0;
  double H_m = 0, qc_m3h = 0, margin_m = 0, f_Hz = 0, zc = 0;
};

// Runs one episode with one controller: the PLANT is the perturbed model, the controller (and
// NMPC_MM's predictor) keeps `nominal`; violations are counted on the nominal model's band of
// the envelope in force (the band the controllers enforce). Never throws: a failure gives a row
// with finished = false and the message.
EpisodeRow RunEpisode(const EpisodeDraw& draw, const esp::Model& nominal,
                      const CampaignController& controller, const narx::ModelsManifest* manifest,
                      std::vector<TrajectoryPoint>* trajectory = nullptr);

// The closed-loop run of RunEpisode itself (the same plant, controller and band), with the
// caller's callbacks (schedule_nominal is the controller's own); throws srmpc::Error where
// RunEpisode reports an unfinished row. For NMPC_MM:oracle the predictor gets the episode's
// perturbed parameters and base disturbances.
ClosedLoopResult RunEpisodeLoop(const EpisodeDraw& draw, const esp::Model& nominal,
                                const CampaignController& controller,
                                const narx::ModelsManifest* manifest,
                                ClosedLoopCallbacks callbacks = {});

// episodes.csv: the header line, one row per line (round-trip precision), and the reader.
const std::vector<std::string>& EpisodeCsvColumns();
std::string EpisodeCsvHeader();
std::string FormatEpisodeRow(const EpisodeRow& row);
// Throws srmpc::Error naming `source` and the column for a malformed line.
EpisodeRow ParseEpisodeRow(const std::string& line, const std::string& source);

// Wilson score interval for k successes in n trials at z (1.959963984540054: 95 %); n = 0
// gives [0, 1].
std::pair<double, double> WilsonInterval(int k, int n, double z = 1.959963984540054);
// Exact two-sided McNemar p-value for b and c discordant pairs: min(1, 2 P(X <= min(b, c)))
// with X ~ Binomial(b + c, 1/2); 1 when b + c = 0.
double McNemarExactP(int b, int c);

struct CampaignInfo {
  std::uint64_t seed = 0;
  int episodes = 0;
  std::vector<std::string> controllers;  // keys, in report order
  CampaignConfig config;
  std::string models;  // the manifest used ("" when no SR controller)
};

// robustness.json from the rows (aggregated in episode order, whatever order they came in;
// a controller's episodes missing from `rows` are reported as missing). wall_time_s is added
// by the caller.
nlohmann::json AggregateCampaign(const CampaignInfo& info, std::vector<EpisodeRow> rows);
// robustness.md: the same numbers as tables.
std::string CampaignMarkdown(const nlohmann::json& report);

// Automatic ensemble selection from a campaign that ran several RNMPC_MZ ensembles
// (`srmpc ensemble select`): among the ensembles whose violating-episode rate is not
// significantly worse than the best one's (the paired exact McNemar p >= alpha, or a rate no
// higher), the smallest; ties by rate, then by mean solve time.
struct EnsembleCandidate {
  std::string key;
  std::vector<int> ensemble;
  double rate = 0;
  std::pair<double, double> ci95;
  double solve_mean_ms = 0;
  double p_vs_best = 1;  // McNemar p against the best ensemble (1 for the best itself)
  bool acceptable = false;
};
struct EnsembleChoice {
  std::string best;    // the key with the lowest rate (ties: smaller ensemble)
  std::string chosen;  // the selected key
  std::vector<EnsembleCandidate> candidates;  // in the report's controller order
};
// Throws srmpc::Error when the report holds no RNMPC_MZ ensemble, or for a missing or ill-typed
// field (the message names `source`, e.g. the robustness.json file, and the JSON path).
EnsembleChoice SelectEnsemble(const nlohmann::json& report, double alpha = 0.05,
                              const std::string& source = "robustness report");

}  // namespace srmpc::rnmpc
