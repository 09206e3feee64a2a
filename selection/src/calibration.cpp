#include "srmpc/selection/calibration.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include <tbb/global_control.h>

#include "srmpc/common/error.h"
#include "srmpc/common/json_reader.h"
#include "srmpc/common/parallel.h"
#include "srmpc/common/validation.h"
#include "srmpc/esp_model/envelope.h"
#include "srmpc/esp_model/plant.h"
#include "srmpc/rnmpc/closed_loop.h"
#include "srmpc/rnmpc/controllers.h"
#include "srmpc/rnmpc/nmpc_problem.h"
#include "srmpc/selection/conformal.h"

namespace srmpc::selection {
namespace {

namespace fs = std::filesystem;
using rnmpc::kNumEnvelopeLimits;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr const char* kMethod = "split_conformal_episode_max";

// The margins of (H, q_c) to the limits of `env` (upthrust, downthrust, H_max); H_max is
// +infinity without an H_max row.
std::array<double, kNumEnvelopeLimits> LimitMargins(const esp::Envelope& env, double H_max,
                                                    double H, double qc) {
  return {H - env.k_ut() * qc * qc, env.k_dt() * qc * qc - H,
          std::isfinite(H_max) ? H_max - H : kInf};
}

// The controller under calibration as a campaign controller.
rnmpc::CampaignController CalibratedController(const CalibrationOptions& o) {
  std::string ensemble;
  for (int z : o.ensemble) ensemble += (ensemble.empty() ? "" : ",") + std::to_string(z);
  const auto list = rnmpc::ParseCampaignControllers(o.controller, ensemble);
  if (list.size() != 1) throw Error("calibrate: --controller must name one controller");
  if (!rnmpc::NeedsModels(list[0].config.kind)) {
    throw Error("calibrate: " + o.controller + " runs no identified model; calibrate an SR one");
  }
  return list[0];
}

// The manifest with the estimator set and no back-off table (the predictions calibrated are the
// un-backed-off controller's).
narx::ModelsManifest WithEstimator(const narx::ModelsManifest& m, rnmpc::OffsetFilterKind kind,
                                   const rnmpc::KalmanFilterOptions& kalman) {
  narx::ModelsManifest out = m;
  out.controller_options = EstimatorOptions(kind, kalman);
  return out;
}

// Sums of squared prior errors of the dead-beat filter in one episode, per output (the eta of
// sample k is y_measured - y_nominal; a set-point change, where RNMPC_MZ may switch its nominal
// model, starts the differences anew).
// The dead-beat filter's prior errors of a noise-free episode's closed loop (a set-point
// change, where RNMPC_MZ may switch its nominal model, starts the differences anew).
void AddPriorErrors(const rnmpc::EpisodeDraw& draw, const rnmpc::ClosedLoopResult& run,
                    FilterSamples* s) {
  for (std::size_t k = 1; k < run.records.size(); ++k) {
    const auto& b = run.records[k - 1];
    const auto& c = run.records[k];
    if (&draw.spec.SetpointAt(c.k) != &draw.spec.SetpointAt(b.k)) continue;
    for (int i = 0; i < 2; ++i) {
      const double e = (c.y_measured[i] - c.y_nominal[i]) - (b.y_measured[i] - b.y_nominal[i]);
      if (std::isfinite(e)) s->prior_error[i].push_back(e);
    }
  }
}

// A steady recording of a noisy episode's sensors: the perturbed plant held at its start for
// kSteadySamples samples, without the episode's events.
constexpr int kSteadySamples = 60;

void AddSteadyRecording(const rnmpc::EpisodeDraw& draw, FilterSamples* s) {
  esp::PlantOptions po;
  po.sample_time_s = draw.spec.sample_time_s;
  po.nominal = draw.plant_disturbances;
  po.noise_sigma_H_m = draw.spec.noise_sigma_H_m;
  po.noise_sigma_qc_m3h = draw.spec.noise_sigma_qc_m3h;
  po.noise_seed = draw.spec.noise_seed ^ 0x5eed5eedULL;  // not the episode's own noise
  const esp::Model plant_model(draw.plant_params);
  const esp::Inputs u0 = rnmpc::InitialInputs(plant_model, draw.spec);
  esp::Plant plant(plant_model, po, u0);
  std::array<std::vector<double>, 2> y;
  plant.Run(kSteadySamples, [&](const esp::PlantMeasurement& m) {
    if (m.k > 0) {  // sample 0 (the steady start) carries no noise
      y[0].push_back(m.measured.H_m);
      y[1].push_back(m.measured.qc_m3h);
    }
    return u0;
  });
  for (int i = 0; i < 2; ++i) {
    if (y[i].empty()) continue;
    double mean = 0;
    for (double v : y[i]) mean += v;
    mean /= static_cast<double>(y[i].size());
    for (double v : y[i]) s->steady_deviation[i].push_back(v - mean);
  }
}

// Per sample k, the least predicted margin over the constraint models for limit c at step j
// (NaN where the Step fell back and predicted nothing).
using PredictedMargins = std::vector<std::array<std::vector<double>, kNumEnvelopeLimits>>;

void RecordPredictedMargins(int k, const rnmpc::MultiModelNmpc& nmpc, const esp::Envelope& env,
                            double H_max, PredictedMargins* out) {
  const rnmpc::NmpcProblem& problem = nmpc.problem();
  const int np = problem.horizon();
  auto& row = (*out)[k];
  for (auto& v : row) v.assign(np, std::numeric_limits<double>::quiet_NaN());
  for (int p = 0; p < nmpc.num_models(); ++p) {
    if (!nmpc.constrained(p) || !nmpc.constraint_next(p).allFinite()) continue;
    const Eigen::MatrixXd& Y = problem.prediction(p).Y;
    const Eigen::Vector2d e = problem.constraint_offset(p);
    for (int j = 0; j < np && j < Y.rows(); ++j) {
      const auto g = LimitMargins(env, H_max, Y(j, 0) + e[0], Y(j, 1) + e[1]);
      for (int c = 0; c < kNumEnvelopeLimits; ++c) {
        if (std::isnan(row[c][j]) || g[c] < row[c][j]) row[c][j] = g[c];
      }
    }
  }
}

// The episode's worst errors e[k][c][j] = predicted - realised margin.
EpisodeResiduals WorstErrors(const rnmpc::EpisodeDraw& draw, const rnmpc::ClosedLoopResult& run,
                             const PredictedMargins& predicted, const esp::Envelope& env, int np,
                             double relevant_margin_m) {
  EpisodeResiduals r;
  r.episode = draw.episode;
  r.finished = true;
  for (auto& v : r.worst) v.assign(np, -kInf);
  const int n = static_cast<int>(run.records.size());
  const double H_max = draw.spec.envelope.H_max_m;
  for (int k = 0; k < n; ++k) {
    for (int j = 0; j < np && k + j + 1 < n; ++j) {
      const auto& y = run.records[k + j + 1].y_plant;
      const auto realised = LimitMargins(env, H_max, y[0], y[1]);
      for (int c = 0; c < kNumEnvelopeLimits; ++c) {
        const double pred = predicted[k][c][j];
        if (!std::isfinite(pred) || !std::isfinite(realised[c])) continue;
        // Far from the limit an error counts only when it reaches the limit (file comment).
        if (pred >= relevant_margin_m && realised[c] >= 0) continue;
        r.worst[c][j] = std::max(r.worst[c][j], pred - realised[c]);
      }
    }
  }
  return r;
}

// Phase 2 for one episode: the closed loop with the predicted margins recorded.
EpisodeResiduals CalibrationEpisode(const rnmpc::EpisodeDraw& draw, const esp::Model& nominal,
                                    const rnmpc::CampaignController& controller,
                                    const narx::ModelsManifest& manifest, int np,
                                    double relevant_margin_m) {
  const esp::Envelope env(nominal, draw.spec.envelope);
  PredictedMargins predicted(draw.spec.samples);
  rnmpc::ClosedLoopCallbacks cb;
  cb.on_step = [&](int k, const rnmpc::MultiModelNmpc& nmpc) {
    if (k >= 0 && k < draw.spec.samples) {
      RecordPredictedMargins(k, nmpc, env, draw.spec.envelope.H_max_m, &predicted);
    }
  };
  try {
    const auto run = rnmpc::RunEpisodeLoop(draw, nominal, controller, &manifest, cb);
    return WorstErrors(draw, run, predicted, env, np, relevant_margin_m);
  } catch (const std::exception& e) {
    EpisodeResiduals r;
    r.episode = draw.episode;
    r.error = e.what();
    return r;
  }
}

// sigma[c][j]: the mean positive worst error of the first-half episodes, floored.
void ScaleProfile(Calibration* cal) {
  const int np = cal->horizon;
  for (int c = 0; c < kNumEnvelopeLimits; ++c) {
    cal->scale[c].assign(np, cal->options.scale_floor_m);
    for (int j = 0; j < np; ++j) {
      double sum = 0;
      int count = 0;
      for (int i = 0; i < cal->n_scale; ++i) {
        const auto& ep = cal->episodes[i];
        if (!ep.finished || !std::isfinite(ep.worst[c][j])) continue;
        sum += std::max(0.0, ep.worst[c][j]);
        ++count;
      }
      if (count > 0) cal->scale[c][j] = std::max(cal->options.scale_floor_m, sum / count);
    }
  }
}

// s_i for the second-half episodes (NaN, i.e. +infinity, for one that did not finish).
void Scores(Calibration* cal) {
  cal->scores.clear();
  for (std::size_t i = cal->n_scale; i < cal->episodes.size(); ++i) {
    const auto& ep = cal->episodes[i];
    // 0 when no counted error was positive (a score below 0 gives the same back-off, 0).
    double s = ep.finished ? 0.0 : std::numeric_limits<double>::quiet_NaN();
    for (int c = 0; ep.finished && c < kNumEnvelopeLimits; ++c) {
      for (int j = 0; j < std::min(cal->horizon, cal->options.scored_steps); ++j) {
        if (std::isfinite(ep.worst[c][j])) s = std::max(s, ep.worst[c][j] / cal->scale[c][j]);
      }
    }
    cal->scores.push_back(s);
  }
}

rnmpc::KalmanFilterOptions EstimateFromFirstPass(const esp::Model& nominal,
                                                 const narx::ModelsManifest& manifest,
                                                 const rnmpc::CampaignController& controller,
                                                 const std::vector<rnmpc::EpisodeDraw>& draws) {
  const narx::ModelsManifest paper =
      WithEstimator(manifest, rnmpc::OffsetFilterKind::kPaper, rnmpc::KalmanFilterOptions());
  std::vector<FilterSamples> per(draws.size());
  ParallelFor(std::size_t{0}, draws.size(), [&](std::size_t i) {
    try {
      if (draws[i].noise) {
        AddSteadyRecording(draws[i], &per[i]);
      } else {
        AddPriorErrors(draws[i], rnmpc::RunEpisodeLoop(draws[i], nominal, controller, &paper),
                       &per[i]);
      }
    } catch (const std::exception&) {
      per[i] = FilterSamples();  // an episode that cannot run adds nothing
    }
  });
  FilterSamples all;
  for (const FilterSamples& p : per) {  // in episode order: the same for any thread count
    for (int i = 0; i < 2; ++i) {
      all.prior_error[i].insert(all.prior_error[i].end(), p.prior_error[i].begin(),
                                p.prior_error[i].end());
      all.steady_deviation[i].insert(all.steady_deviation[i].end(), p.steady_deviation[i].begin(),
                                     p.steady_deviation[i].end());
    }
  }
  return EstimateKalmanVariances(all);
}

nlohmann::json TableJson(const std::array<std::vector<double>, kNumEnvelopeLimits>& t) {
  nlohmann::json j = nlohmann::json::object();
  for (int c = 0; c < kNumEnvelopeLimits; ++c) j[rnmpc::ToString(rnmpc::EnvelopeLimit(c))] = t[c];
  return j;
}

}  // namespace

nlohmann::json EstimatorOptions(rnmpc::OffsetFilterKind kind,
                                const rnmpc::KalmanFilterOptions& kalman) {
  nlohmann::json j = {{"offset_filter", rnmpc::ToString(kind)}};
  if (kind == rnmpc::OffsetFilterKind::kKalman) {
    j["kalman"] = {{"sigma_v", kalman.sigma_v}, {"sigma_w", kalman.sigma_w}};
  }
  return j;
}

bool CalibrationOptions::IsValid(std::string* error) const {
  if (!(risk > 0 && risk < 1)) return Fail(error, "calibration.risk: must be in (0, 1)");
  if (episodes < 4) return Fail(error, "calibration.episodes: must be >= 4");
  if (!(std::isfinite(scale_floor_m) && scale_floor_m > 0)) {
    return Fail(error, "calibration.scale_floor_m: must be finite and > 0");
  }
  if (threads < 0) return Fail(error, "calibration.threads: must be >= 0");
  if (scored_steps < 1) return Fail(error, "calibration.scored_steps: must be >= 1");
  if (!(std::isfinite(relevant_margin_m) && relevant_margin_m > 0)) {
    return Fail(error, "calibration.relevant_margin_m: must be finite and > 0");
  }
  return config.IsValid(error);
}

rnmpc::KalmanFilterOptions EstimateKalmanVariances(const FilterSamples& samples) {
  const auto mean_square = [](const std::vector<double>& v) {
    double sum = 0;
    for (double x : v) sum += x * x;
    return v.empty() ? 0.0 : sum / static_cast<double>(v.size());
  };
  rnmpc::KalmanFilterOptions k;
  for (int i = 0; i < 2; ++i) {
    if (samples.prior_error[i].empty()) {
      throw Error("kalman variances: no noise-free episode to estimate sigma_w from");
    }
    k.sigma_w[i] = std::sqrt(std::max(mean_square(samples.prior_error[i]), 1e-12));
    k.sigma_v[i] = std::sqrt(mean_square(samples.steady_deviation[i]));
  }
  return k;
}

Calibration Calibrate(const esp::Model& nominal, const narx::ModelsManifest& manifest,
                      const CalibrationOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw Error(error);
  const rnmpc::CampaignController controller = CalibratedController(options);
  Calibration cal;
  cal.options = options;
  cal.horizon = rnmpc::ControllerTuning().Np;
  std::vector<rnmpc::EpisodeDraw> draws(options.episodes);
  for (int i = 0; i < options.episodes; ++i) {
    draws[i] = rnmpc::DrawEpisode(options.config, nominal, options.seed, i);
    cal.horizon = draws[i].spec.tuning.Np;
  }
  std::optional<tbb::global_control> threads;  // 0: TBB's default, all cores
  if (options.threads > 0) {
    threads.emplace(tbb::global_control::max_allowed_parallelism, options.threads);
  }
  if (options.offset_filter == rnmpc::OffsetFilterKind::kKalman) {
    cal.kalman = EstimateFromFirstPass(nominal, manifest, controller, draws);
  }
  const narx::ModelsManifest run = WithEstimator(manifest, options.offset_filter, cal.kalman);
  cal.episodes.resize(draws.size());
  ParallelFor(std::size_t{0}, draws.size(), [&](std::size_t i) {
    cal.episodes[i] = CalibrationEpisode(draws[i], nominal, controller, run, cal.horizon,
                                         options.relevant_margin_m);
  });
  cal.n_scale = options.episodes / 2;
  ScaleProfile(&cal);
  Scores(&cal);
  return cal;
}

rnmpc::BackoffTable BackoffAtRisk(const Calibration& cal, double risk) {
  const double q = ConformalQuantile(cal.scores, risk);
  if (!std::isfinite(q)) {
    throw Error("calibrate: " + std::to_string(cal.scores.size()) + " scores cannot certify risk " +
                std::to_string(risk) + " (need at least " +
                std::to_string(static_cast<int>(std::ceil(1 / risk)) - 1) +
                " finished episodes in the second half)");
  }
  rnmpc::BackoffTable t;
  for (int c = 0; c < kNumEnvelopeLimits; ++c) {
    for (int j = 0; j < cal.horizon; ++j) {
      const int scored = std::min(j, std::min(cal.horizon, cal.options.scored_steps) - 1);
      const double b = std::max(0.0, q) * cal.scale[c][scored];
      t.meters[c].push_back(b);
    }
  }
  return t;
}

nlohmann::json CalibratedControllerOptions(const Calibration& cal, double risk) {
  const CalibrationOptions& o = cal.options;
  nlohmann::json j = EstimatorOptions(o.offset_filter, cal.kalman);
  j["backoff_m"] = rnmpc::BackoffTableToJson(BackoffAtRisk(cal, risk));
  nlohmann::json scores = nlohmann::json::array();
  for (double s : cal.scores) scores.push_back(std::isfinite(s) ? nlohmann::json(s) : nullptr);
  int failed = 0;
  for (const auto& ep : cal.episodes) failed += ep.finished ? 0 : 1;
  j["calibration"] = {{"method", kMethod},
                      {"risk", risk},
                      {"seed", o.seed},
                      {"episodes", o.episodes},
                      {"failed_episodes", failed},
                      {"controller", o.controller},
                      {"ensemble", o.ensemble},
                      {"n_scale", cal.n_scale},
                      {"n", static_cast<int>(cal.scores.size())},
                      {"rank", ConformalRank(static_cast<int>(cal.scores.size()), risk)},
                      {"q", ConformalQuantile(cal.scores, risk)},
                      {"scale_floor_m", o.scale_floor_m},
                      {"relevant_margin_m", o.relevant_margin_m},
                      {"scored_steps", o.scored_steps},
                      {"scale_m", TableJson(cal.scale)},
                      {"scores", scores},
                      {"config", rnmpc::CampaignConfigToJson(o.config)}};
  return j;
}

Calibration CalibrationFromManifest(const narx::ModelsManifest& manifest) {
  if (manifest.controller_options.is_null()) {
    throw Error(manifest.source + ": no controller_options.calibration (run srmpc calibrate)");
  }
  const JsonReader r(manifest.controller_options, manifest.source, "controller_options");
  const JsonReader c = r.Object("calibration");
  if (c.String("method") != kMethod) c.Fail("method", std::string("must be \"") + kMethod + "\"");
  Calibration cal;
  cal.options.risk = c.FiniteNumber("risk");
  cal.options.seed = c.Unsigned("seed");
  cal.options.episodes = c.Int("episodes", 4, 1000000000);
  cal.options.controller = c.String("controller");
  cal.options.ensemble.clear();
  for (const JsonReader& z : c.Array("ensemble").Elements()) {
    cal.options.ensemble.push_back(static_cast<int>(z.AsInteger(1, 4)));
  }
  cal.n_scale = c.Int("n_scale", 0, 1000000000);
  cal.options.relevant_margin_m = c.FiniteNumber("relevant_margin_m");
  cal.options.scored_steps = c.Int("scored_steps", 1, 1000);
  const JsonReader scale = c.Object("scale_m");
  for (int k = 0; k < kNumEnvelopeLimits; ++k) {
    cal.scale[k] = scale.FiniteNumberArray(rnmpc::ToString(rnmpc::EnvelopeLimit(k)));
    for (double s : cal.scale[k]) {
      if (!(s > 0)) scale.Fail(rnmpc::ToString(rnmpc::EnvelopeLimit(k)), "must be > 0");
    }
  }
  cal.horizon = static_cast<int>(cal.scale[0].size());
  for (const JsonReader& s : c.Array("scores").Elements()) {
    cal.scores.push_back(s.json().is_null() ? std::numeric_limits<double>::quiet_NaN()
                                            : s.AsFiniteNumber());
  }
  // The estimator through the controllers' own reader of controller_options (one reader).
  rnmpc::NmpcOptions applied;
  rnmpc::ApplyManifestControllerOptions(manifest, &applied);
  cal.options.offset_filter = applied.tuning.offset_filter;
  cal.kalman = applied.tuning.kalman;
  return cal;
}

narx::ModelsManifest RebasedManifest(const narx::ModelsManifest& manifest, const fs::path& out_path,
                                     const nlohmann::json& controller_options) {
  narx::ModelsManifest out = manifest;
  const fs::path out_dir = fs::absolute(out_path).parent_path().lexically_normal();
  for (auto& [name, pair] : out.pairs) {
    for (auto& [output, model] : pair.models) {
      const fs::path front = fs::absolute(manifest.ResolveFront(model.front)).lexically_normal();
      model.front = front.lexically_relative(out_dir).generic_string();
    }
  }
  out.base_dir = out_dir;
  out.controller_options = controller_options;
  return out;
}

}  // namespace srmpc::selection
