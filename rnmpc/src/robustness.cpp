#include "srmpc/rnmpc/robustness.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "srmpc/common/error.h"
#include "srmpc/common/format.h"
#include "srmpc/common/json_io.h"
#include "srmpc/common/json_reader.h"
#include "srmpc/common/random.h"
#include "srmpc/common/validation.h"
#include "srmpc/esp_model/envelope.h"
#include "srmpc/esp_model/steady_state.h"
#include "srmpc/esp_model/zones.h"
#include "srmpc/rnmpc/closed_loop.h"
#include "srmpc/rnmpc/metrics.h"

namespace srmpc::rnmpc {
namespace {

constexpr double kBar = 1e5;

// The keys of the campaign JSON file, each bound to a field.
struct Key {
  const char* name;
  double CampaignConfig::*d = nullptr;
  int CampaignConfig::*i = nullptr;
};

const std::vector<Key>& Keys() {
  using C = CampaignConfig;
  static const std::vector<Key> keys = {
      {"wear_min", &C::wear_min},
      {"wear_max", &C::wear_max},
      {"mu_scale_min", &C::mu_scale_min},
      {"mu_scale_max", &C::mu_scale_max},
      {"rho_scale_min", &C::rho_scale_min},
      {"rho_scale_max", &C::rho_scale_max},
      {"IP_scale_min", &C::IP_scale_min},
      {"IP_scale_max", &C::IP_scale_max},
      {"kc_scale_min", &C::kc_scale_min},
      {"kc_scale_max", &C::kc_scale_max},
      {"pr_offset_bar", &C::pr_offset_bar},
      {"pr_step_bar", &C::pr_step_bar},
      {"pm_offset_bar", &C::pm_offset_bar},
      {"pm_step_bar", &C::pm_step_bar},
      {"bias_probability", &C::bias_probability},
      {"bias_f_Hz", &C::bias_f_Hz},
      {"bias_zc", &C::bias_zc},
      {"noise_probability", &C::noise_probability},
      {"noise_sigma_H_m", &C::noise_sigma_H_m},
      {"noise_sigma_qc_m3h", &C::noise_sigma_qc_m3h},
      {"setpoints_min", nullptr, &C::setpoints_min},
      {"setpoints_max", nullptr, &C::setpoints_max},
      {"hold_min", nullptr, &C::hold_min},
      {"hold_max", nullptr, &C::hold_max},
      {"sp_f_min_Hz", &C::sp_f_min_Hz},
      {"sp_f_max_Hz", &C::sp_f_max_Hz},
      {"sp_zc_min", &C::sp_zc_min},
      {"sp_zc_max", &C::sp_zc_max},
      {"near_limit_min_m", &C::near_limit_min_m},
      {"near_limit_max_m", &C::near_limit_max_m},
      {"near_limit_share", &C::near_limit_share},
      {"tight_probability", &C::tight_probability},
      {"event_margin", nullptr, &C::event_margin},
      {"max_redraws", nullptr, &C::max_redraws},
      {"start_margin_min_m", &C::start_margin_min_m},
      {"envelope_backoff_m", &C::envelope_backoff_m},
  };
  return keys;
}

// "campaign_config.<field>: <rule>", through the one validation helper.
bool FailField(std::string* error, const std::string& field, const std::string& rule) {
  return srmpc::Fail(error, "campaign_config." + field + ": " + rule);
}

// Round-trip numbers in the episode rows and the messages (the one formatter).
std::string Num(double v) { return FormatNumber(v); }

double ParseDouble(const std::string& s, const std::string& where) {
  if (s == "nan") return std::nan("");
  if (s == "inf") return INFINITY;
  if (s == "-inf") return -INFINITY;
  size_t pos = 0;
  double v = 0;
  try {
    v = std::stod(s, &pos);
  } catch (const std::exception&) {
    throw Error(where + ": '" + s + "' is not a number");
  }
  if (pos != s.size()) throw Error(where + ": '" + s + "' is not a number");
  return v;
}

int ParseInt(const std::string& s, const std::string& where) {
  size_t pos = 0;
  long v = 0;
  try {
    v = std::stol(s, &pos);
  } catch (const std::exception&) {
    throw Error(where + ": '" + s + "' is not an integer");
  }
  if (pos != s.size()) throw Error(where + ": '" + s + "' is not an integer");
  return static_cast<int>(v);
}

std::vector<std::string> SplitOn(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string item;
  std::stringstream in(s);
  while (std::getline(in, item, sep)) out.push_back(item);
  if (!s.empty() && s.back() == sep) out.push_back("");
  return out;
}

template <typename T, typename F>
std::string JoinList(const std::vector<T>& v, F fmt) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) {
    if (i) s += ' ';
    s += fmt(v[i]);
  }
  return s;
}

}  // namespace

bool CampaignConfig::IsValid(std::string* error) const {
  for (const Key& k : Keys()) {
    if (k.d && !std::isfinite(this->*k.d)) return FailField(error, k.name, "must be finite");
  }
  const auto range = [&](const char* name, double lo, double hi, double min_allowed,
                         double max_allowed) {
    if (!(lo <= hi && lo >= min_allowed && hi <= max_allowed)) {
      return FailField(error, std::string(name) + "_min, " + name + "_max",
                       "must satisfy " + Num(min_allowed) + " <= min <= max <= " +
                           Num(max_allowed) + " (got " + Num(lo) + ", " + Num(hi) + ")");
    }
    return true;
  };
  if (!range("wear", wear_min, wear_max, 1e-3, 1.0)) return false;
  if (!range("mu_scale", mu_scale_min, mu_scale_max, 1e-3, 1e3)) return false;
  if (!range("rho_scale", rho_scale_min, rho_scale_max, 1e-3, 1e3)) return false;
  if (!range("IP_scale", IP_scale_min, IP_scale_max, 1e-3, 1e3)) return false;
  if (!range("kc_scale", kc_scale_min, kc_scale_max, 1e-3, 1e3)) return false;
  // Set-points are steady states of inputs in this box; outside the controllers' input box
  // (30-60 Hz, Zc 0.10-0.58) they would be unreachable (docs/scenarios.md).
  if (!range("sp_f", sp_f_min_Hz, sp_f_max_Hz, esp::kFMin, esp::kFMax)) return false;
  if (!range("sp_zc", sp_zc_min, sp_zc_max, esp::kZcMin, esp::kZcMax)) return false;
  if (!range("near_limit", near_limit_min_m, near_limit_max_m, 0.0, 1e6)) return false;
  for (const auto& [name, v] : {std::pair{"pr_offset_bar", pr_offset_bar},
                                {"pr_step_bar", pr_step_bar},
                                {"pm_offset_bar", pm_offset_bar},
                                {"pm_step_bar", pm_step_bar},
                                {"bias_f_Hz", bias_f_Hz},
                                {"bias_zc", bias_zc},
                                {"noise_sigma_H_m", noise_sigma_H_m},
                                {"noise_sigma_qc_m3h", noise_sigma_qc_m3h},
                                {"envelope_backoff_m", envelope_backoff_m},
                                {"start_margin_min_m", start_margin_min_m}}) {
    if (!(v >= 0)) return FailField(error, name, "must be >= 0");
  }
  // Offsets, steps and biases that would leave the model's physical domain (p_r <= 0, f <= 0,
  // Zc <= 0 at the box's corners; docs/plant.md section 6) are refused here rather than failing
  // episode by episode. The p_r offset and step may add up: together below the nominal p_r.
  const double pr_nominal_bar = esp::kNominalPr / kBar;
  if (!(pr_offset_bar + pr_step_bar < pr_nominal_bar)) {
    return FailField(error, "pr_offset_bar + pr_step_bar",
                     "must be below the nominal p_r of " + Num(pr_nominal_bar) + " bar (got " +
                         Num(pr_offset_bar + pr_step_bar) + ")");
  }
  if (!(pm_offset_bar + pm_step_bar <= 1.0)) {
    return FailField(
        error, "pm_offset_bar + pm_step_bar",
        "must be <= 1 bar (p_m stays above vacuum; got " + Num(pm_offset_bar + pm_step_bar) + ")");
  }
  if (!(bias_f_Hz < esp::kFMin))
    return FailField(error, "bias_f_Hz", "must be below " + Num(esp::kFMin) + " Hz");
  if (!(bias_zc < esp::kZcMin))
    return FailField(error, "bias_zc", "must be below " + Num(esp::kZcMin));
  if (!(noise_sigma_H_m <= 1000 && noise_sigma_qc_m3h <= 1000)) {
    return FailField(error, "noise_sigma_H_m, noise_sigma_qc_m3h", "must be <= 1000");
  }
  for (const auto& [name, v] : {std::pair{"bias_probability", bias_probability},
                                {"noise_probability", noise_probability},
                                {"near_limit_share", near_limit_share},
                                {"tight_probability", tight_probability}}) {
    if (!(v >= 0 && v <= 1)) return FailField(error, name, "must be in [0, 1]");
  }
  if (!(setpoints_min >= 1 && setpoints_min <= setpoints_max && setpoints_max <= 100)) {
    return FailField(error, "setpoints_min, setpoints_max", "must satisfy 1 <= min <= max <= 100");
  }
  if (!(hold_min >= 1 && hold_min <= hold_max && hold_max <= 100000)) {
    return FailField(error, "hold_min, hold_max",
                     "must satisfy 1 <= hold_min <= hold_max <= 100000");
  }
  if (!(event_margin >= 1 && 2 * event_margin < setpoints_min * hold_min)) {
    return FailField(error, "event_margin",
                     "must satisfy 1 <= event_margin < (setpoints_min hold_min) / 2");
  }
  if (!(max_redraws >= 0)) return FailField(error, "max_redraws", "must be >= 0");
  return true;
}

CampaignConfig LoadCampaignConfig(const std::filesystem::path& path) {
  CampaignConfig c;
  if (path.empty()) return c;
  const nlohmann::json j = ReadJsonFile(path);
  const std::string src = path.string();
  if (!j.is_object()) throw Error(src + ": a campaign config must be a JSON object");
  const JsonReader r(j, src);
  for (const auto& [name, value] : r.Members()) {
    if (name == "constraint_correction") {
      if (!Parse(value.AsString(), &c.constraint_correction)) {
        value.Fail("must be \"none\", \"own\" or \"nominal\"");
      }
      continue;
    }
    // A copy: clang 14 cannot capture a structured binding in a lambda.
    const std::string key = name;
    const auto it =
        std::find_if(Keys().begin(), Keys().end(), [&key](const Key& k) { return key == k.name; });
    if (it == Keys().end()) r.Fail("unknown key '" + name + "'");
    if (it->d) {
      c.*(it->d) = value.AsNumber();
    } else {
      c.*(it->i) = static_cast<int>(value.AsInteger(-1000000000LL, 1000000000LL));
    }
  }
  std::string error;
  if (!c.IsValid(&error)) throw Error(src + ": " + error);
  return c;
}

nlohmann::json CampaignConfigToJson(const CampaignConfig& c) {
  nlohmann::json j = nlohmann::json::object();
  for (const Key& k : Keys()) {
    if (k.d) {
      j[k.name] = c.*(k.d);
    } else {
      j[k.name] = c.*(k.i);
    }
  }
  j["constraint_correction"] = ToString(c.constraint_correction);
  return j;
}

std::uint64_t EpisodeSeed(std::uint64_t seed, int episode) {
  return DeriveSeed(seed, "robustness/episode/" + std::to_string(episode));
}

namespace {

// Uniform draws from one of an episode's streams.
struct Draw {
  Rng rng;
  double U(double lo, double hi) { return lo + (hi - lo) * rng.Uniform(); }
  int Int(int lo, int hi) {
    return lo + static_cast<int>(rng.Below(static_cast<std::uint64_t>(hi - lo + 1)));
  }
};

// The envelope in force and the set-points, on the nominal plant (stream "setpoints"). Returns
// the first set-point's nominal inputs.
esp::Inputs DrawSetpoints(const CampaignConfig& cfg, const esp::Model& nominal, int episode,
                          Draw* sp, EpisodeDraw* d, std::optional<esp::Envelope>* envelope) {
  ScenarioSpec& s = d->spec;
  d->tight = sp->rng.Uniform() < cfg.tight_probability;
  const esp::EnvelopeSpec env_spec =
      d->tight ? esp::EnvelopeSpec::Tight() : esp::EnvelopeSpec::Standard();
  envelope->emplace(nominal, env_spec);
  const int n_sp = sp->Int(cfg.setpoints_min, cfg.setpoints_max);
  const double want = cfg.near_limit_share * n_sp;
  int n_near = static_cast<int>(std::floor(want));
  if (sp->rng.Uniform() < want - n_near) ++n_near;
  std::vector<int> near(n_sp, 0);
  for (int j = 0; j < n_near; ++j) near[j] = 1;
  sp->rng.Shuffle(&near);
  d->near_limit_setpoints = n_near;
  d->spec = ScenarioSpec();
  s.id = "robustness-" + std::to_string(episode);
  s.envelope = env_spec;
  s.constraint_correction = cfg.constraint_correction;
  s.envelope_backoff_m = cfg.envelope_backoff_m;
  esp::Inputs u_first;
  int k = 0;
  for (int j = 0; j < n_sp; ++j) {
    const int hold = sp->Int(cfg.hold_min, cfg.hold_max);
    bool found = false;
    for (int attempt = 0; attempt < 100000 && !found; ++attempt) {
      const esp::Inputs u{sp->U(cfg.sp_f_min_Hz, cfg.sp_f_max_Hz),
                          sp->U(cfg.sp_zc_min, cfg.sp_zc_max)};
      const esp::SteadyState ss = esp::SolveSteadyState(nominal, u);
      if (!ss.IsSolutionUsable()) continue;
      const double margin = (*envelope)->BandMargin(ss.y.qc_m3h, ss.y.H_m);
      if (margin < cfg.near_limit_min_m) continue;
      if (near[j] && margin > cfg.near_limit_max_m) continue;
      s.setpoints.push_back({k, ss.y.H_m, ss.y.qc_m3h});
      if (j == 0) u_first = u;
      found = true;
    }
    if (!found) {
      throw Error("episode " + std::to_string(episode) +
                  ": no set-point found in the input box with the margin asked for");
    }
    k += hold;
  }
  s.samples = k;
  s.initial_inputs = u_first;  // the first set-point's NOMINAL inputs
  return u_first;
}

// The perturbed plant (stream "plant"), drawn again until it can hold the first set-point within
// 30-60 Hz and its start lies inside the band; false when max_redraws draws in a row failed.
bool DrawPlant(const CampaignConfig& cfg, const esp::Model& nominal, const esp::Inputs& u_first,
               const esp::Envelope& envelope, Draw* pl, EpisodeDraw* d) {
  const esp::Parameters p0 = nominal.params();
  const esp::Disturbances d0;
  for (int plant_draws = 0;;) {
    esp::Perturbation& p = d->perturbation;
    p.wear = pl->U(cfg.wear_min, cfg.wear_max);
    p.mu_scale = std::exp(pl->U(std::log(cfg.mu_scale_min), std::log(cfg.mu_scale_max)));
    p.rho_scale = pl->U(cfg.rho_scale_min, cfg.rho_scale_max);
    p.IP_scale = pl->U(cfg.IP_scale_min, cfg.IP_scale_max);
    p.kc_scale = pl->U(cfg.kc_scale_min, cfg.kc_scale_max);
    p.dpr_Pa = pl->U(-cfg.pr_offset_bar, cfg.pr_offset_bar) * kBar;
    p.dpm_Pa = pl->U(-cfg.pm_offset_bar, cfg.pm_offset_bar) * kBar;
    bool ok = p.IsValid(p0, d0, nullptr);
    if (ok) {
      const esp::Model plant(p.Apply(p0));
      const esp::Disturbances dp = p.Apply(d0);
      const auto& sp = d->spec.setpoints.front();
      const esp::InverseSolution inv = esp::SolveInverse(plant, sp.H_m, sp.qc_m3h, dp);
      const esp::SteadyState start = esp::SolveSteadyState(plant, u_first, dp);
      // ... and starts inside the band in force: a violation at k = 0 is no controller's doing.
      ok = inv.IsSolutionUsable() && inv.u.f_Hz >= 30.0 && inv.u.f_Hz <= 60.0 &&
           start.IsSolutionUsable() &&
           envelope.BandMargin(start.y.qc_m3h, start.y.H_m) >= cfg.start_margin_min_m;
    }
    if (ok) return true;
    ++d->redraws;
    if (++plant_draws > cfg.max_redraws) return false;  // this first set-point is too hard
  }
}

// Unmeasured steps, implementation bias, noise (stream "events").
void DrawEvents(const CampaignConfig& cfg, Draw* ev, EpisodeDraw* d) {
  ScenarioSpec& s = d->spec;
  const auto EventK = [&] { return ev->Int(cfg.event_margin, s.samples - cfg.event_margin - 1); };
  d->pr_step.k = EventK();
  d->pr_step.dpr_Pa = ev->U(-cfg.pr_step_bar, cfg.pr_step_bar) * kBar;
  d->pm_step.k = EventK();
  d->pm_step.dpm_Pa = ev->U(-cfg.pm_step_bar, cfg.pm_step_bar) * kBar;
  s.disturbance_steps = {d->pr_step, d->pm_step};
  std::stable_sort(s.disturbance_steps.begin(), s.disturbance_steps.end(),
                   [](const auto& a, const auto& b) { return a.k < b.k; });
  if (ev->rng.Uniform() < cfg.bias_probability) {
    const bool on_f = ev->rng.Uniform() < 0.5;
    d->bias.k = EventK();
    if (on_f) {
      d->bias_input = "f";
      d->bias.df_Hz = ev->U(-cfg.bias_f_Hz, cfg.bias_f_Hz);
    } else {
      d->bias_input = "zc";
      d->bias.dzc = ev->U(-cfg.bias_zc, cfg.bias_zc);
    }
    s.bias_steps = {d->bias};
  }
  d->noise = ev->rng.Uniform() < cfg.noise_probability;
  if (d->noise) {
    s.noise_sigma_H_m = cfg.noise_sigma_H_m;
    s.noise_sigma_qc_m3h = cfg.noise_sigma_qc_m3h;
  }
  s.noise_seed = DeriveSeed(d->seed, "noise");
}

}  // namespace

EpisodeDraw DrawEpisode(const CampaignConfig& cfg, const esp::Model& nominal, std::uint64_t seed,
                        int episode) {
  std::string error;
  if (!cfg.IsValid(&error)) throw Error(error);
  EpisodeDraw d;
  d.episode = episode;
  d.seed = EpisodeSeed(seed, episode);
  // Three independent streams of the episode's generator: the set-points and the envelope, the
  // perturbed plant, and the events (steps, bias, noise). A campaign that changes only the
  // plant's ranges (e.g. no mismatch at all) therefore meets the same set-points and events,
  // episode by episode.
  Draw sp{Rng(DeriveSeed(d.seed, "setpoints"))};
  Draw pl{Rng(DeriveSeed(d.seed, "plant"))};
  Draw ev{Rng(DeriveSeed(d.seed, "events"))};
  std::optional<esp::Envelope> envelope;
  // When max_redraws perturbed plants in a row cannot hold the first set-point, the set-points
  // (and the envelope) are drawn again too; the plant redraws are counted in d.redraws.
  for (int restarts = 0;;) {
    const esp::Inputs u_first = DrawSetpoints(cfg, nominal, episode, &sp, &d, &envelope);
    if (DrawPlant(cfg, nominal, u_first, *envelope, &pl, &d)) break;
    if (++restarts > 20) {
      throw Error("episode " + std::to_string(episode) +
                  ": no perturbed plant holds the first "
                  "set-point of 20 set-point draws in a row");
    }
  }
  const esp::Parameters p0 = nominal.params();
  d.plant_params = d.perturbation.Apply(p0);
  d.plant_disturbances = d.perturbation.Apply(esp::Disturbances());
  DrawEvents(cfg, &ev, &d);
  if (!d.spec.IsValid(&error)) throw Error("episode " + std::to_string(episode) + ": " + error);
  return d;
}

std::vector<CampaignController> ParseCampaignControllers(const std::string& controllers,
                                                         const std::string& ensembles) {
  std::vector<std::vector<int>> ens;
  for (const std::string& e : SplitOn(ensembles, ';')) {
    std::vector<int> zones;
    for (const std::string& z : SplitOn(e, ',')) {
      if (z != "1" && z != "2" && z != "3" && z != "4") {
        throw Error("--ensembles: '" + z +
                    "' is not a zone (use lists of 1, 2, 3, 4 separated by ';')");
      }
      const int zi = z[0] - '0';
      if (std::find(zones.begin(), zones.end(), zi) != zones.end()) {
        throw Error("--ensembles: zone " + z + " twice in '" + e + "'");
      }
      zones.push_back(zi);
    }
    if (zones.empty()) throw Error("--ensembles: empty ensemble");
    ens.push_back(zones);
  }
  if (ens.empty()) throw Error("--ensembles is empty");
  std::vector<CampaignController> out;
  std::set<std::string> seen;
  for (const std::string& name : SplitOn(controllers, ',')) {
    if (name.empty()) continue;
    CampaignController c;
    try {
      c.config = ParseControllerSpec(name);
    } catch (const Error& e) {
      throw Error(std::string("--controllers: ") + e.what());
    }
    if (c.config.kind == ControllerKind::kRnmpcMz) {
      for (const auto& zones : ens) {
        c.config.ensemble = zones;
        c.key = c.config.entry.empty() ? "RNMPC_MZ_" : c.config.entry + "_";
        for (int z : zones) c.key += static_cast<char>('0' + z);
        if (seen.insert(c.key).second) out.push_back(c);
      }
    } else {
      // "RNMPC_SZ:RNMPC_SEL" is reported as RNMPC_SEL (the manifest entry it runs);
      // "NMPC_MM:oracle" as NMPC_MM_oracle.
      c.key = c.config.entry.empty() ? ToString(c.config.kind)
              : c.config.oracle      ? std::string("NMPC_MM_oracle")
                                     : c.config.entry;
      if (seen.insert(c.key).second) out.push_back(c);
    }
  }
  if (out.empty()) throw Error("--controllers is empty");
  return out;
}

namespace {

// The columns of an episode's row that its draw fixes (the plant, the events, the set-points):
// they are written whatever the run does, so a failed run still says what it was given.
EpisodeRow DrawnColumns(const EpisodeDraw& draw, const CampaignController& controller) {
  EpisodeRow row;
  row.episode = draw.episode;
  row.controller = controller.key;
  row.envelope = draw.tight ? "tight" : "standard";
  row.wear = draw.plant_params.wear;
  row.mu_Pa_s = draw.plant_params.mu;
  row.rho_kg_m3 = draw.plant_params.rho;
  row.IP = draw.plant_params.IP;
  row.k_c = draw.plant_params.k_c;
  row.pr_Pa = draw.plant_disturbances.pr_Pa;
  row.pm_Pa = draw.plant_disturbances.pm_Pa;
  row.pr_step_k = draw.pr_step.k;
  row.pr_step_Pa = draw.pr_step.dpr_Pa;
  row.pm_step_k = draw.pm_step.k;
  row.pm_step_Pa = draw.pm_step.dpm_Pa;
  row.bias_input = draw.bias_input;
  row.bias_k = draw.bias_input == "none" ? 0 : draw.bias.k;
  row.bias_value = draw.bias_input == "f"    ? draw.bias.df_Hz
                   : draw.bias_input == "zc" ? draw.bias.dzc
                                             : 0.0;
  row.noise = draw.noise;
  row.setpoints = draw.spec.setpoints;
  row.near_limit_setpoints = draw.near_limit_setpoints;
  row.redraws = draw.redraws;
  return row;
}

// The run's metrics and integrated absolute errors; the trajectory points when asked for.
void RecordRun(const ClosedLoopResult& r, int planned_samples, EpisodeRow* row,
               std::vector<TrajectoryPoint>* trajectory) {
  const RunMetrics& m = r.metrics;
  row->samples = static_cast<int>(r.records.size());
  row->finished = row->samples == planned_samples;
  row->violation_samples = m.violation_samples;
  row->worst_violation_m = m.worst_violation_m;
  row->min_margin_m = m.min_margin_m;
  row->fallbacks = m.fallbacks;
  row->solve_mean_ms = m.solve_time_mean_ms;
  row->solve_p99_ms = m.solve_time_p99_ms;
  row->solve_max_ms = m.solve_time_max_ms;
  for (const SampleRecord& rec : r.records) {
    row->iae_H += std::abs(rec.setpoint[0] - rec.y_plant[0]);
    row->iae_qc += std::abs(rec.setpoint[1] - rec.y_plant[1]);
    if (trajectory) {
      trajectory->push_back(
          {rec.k, rec.y_plant[0], rec.y_plant[1], rec.margin_m, rec.applied.f_Hz, rec.applied.zc});
    }
  }
}

// Per set-point segment and output: the offset at the segment's last recorded sample, and the
// 2 % settling time (samples from the segment's start until the output stays within 2 % of the
// set-point to the segment's end; -1 when it ends outside).
void RecordSettling(const ScenarioSpec& spec, const std::vector<SampleRecord>& records,
                    EpisodeRow* row) {
  const auto& sps = spec.setpoints;
  for (size_t j = 0; j < sps.size(); ++j) {
    const int a = sps[j].k;
    const int b = std::min<int>(j + 1 < sps.size() ? sps[j + 1].k : spec.samples, row->samples) - 1;
    if (b < a) break;
    for (int o = 0; o < 2; ++o) {
      const double ref = o == 0 ? sps[j].H_m : sps[j].qc_m3h;
      const auto y = [&](int kk) { return records[kk].y_plant[o]; };
      const double offset = ref - y(b);
      int settle = -1;
      if (std::abs(offset) <= 0.02 * std::abs(ref)) {
        int kk = b;
        while (kk > a && std::abs(ref - y(kk - 1)) <= 0.02 * std::abs(ref)) --kk;
        settle = kk - a;
      }
      (o == 0 ? row->final_offset_H : row->final_offset_qc).push_back(offset);
      (o == 0 ? row->settling_H : row->settling_qc).push_back(settle);
    }
  }
}

}  // namespace

ClosedLoopResult RunEpisodeLoop(const EpisodeDraw& draw, const esp::Model& nominal,
                                const CampaignController& controller,
                                const narx::ModelsManifest* manifest,
                                ClosedLoopCallbacks callbacks) {
  // The episode is one closed-loop run (RunClosedLoop, on the one sampled-simulation loop)
  // on the perturbed plant, its band measured on the nominal model the controllers enforce.
  const esp::Model plant(draw.plant_params);
  ControllerConfig config = controller.config;
  if (config.oracle) {
    config.oracle_model = &plant;
    config.oracle_disturbances = draw.plant_disturbances;
  }
  Controller c = MakeController(nominal, draw.spec, config, manifest);
  callbacks.schedule_nominal = c.schedule_nominal;
  PlantSetup setup;
  setup.envelope_model = &nominal;
  setup.disturbances = draw.plant_disturbances;
  return RunClosedLoop(plant, draw.spec, c.nmpc.get(), callbacks, setup);
}

EpisodeRow RunEpisode(const EpisodeDraw& draw, const esp::Model& nominal,
                      const CampaignController& controller, const narx::ModelsManifest* manifest,
                      std::vector<TrajectoryPoint>* trajectory) {
  EpisodeRow row = DrawnColumns(draw, controller);
  if (trajectory) trajectory->clear();
  try {
    const ClosedLoopResult r = RunEpisodeLoop(draw, nominal, controller, manifest);
    RecordRun(r, draw.spec.samples, &row, trajectory);
    RecordSettling(draw.spec, r.records, &row);
  } catch (const std::exception& e) {
    row.finished = false;
    row.error = e.what();
    // The message is one field of episodes.csv: no separators, quotes or line breaks in it.
    for (char& ch : row.error) {
      if (ch == ',' || ch == '\n' || ch == '\r' || ch == '"') ch = ';';
    }
  }
  return row;
}

const std::vector<std::string>& EpisodeCsvColumns() {
  static const std::vector<std::string> cols = {"episode",
                                                "controller",
                                                "finished",
                                                "samples",
                                                "violation_samples",
                                                "worst_violation_m",
                                                "min_margin_m",
                                                "iae_H",
                                                "iae_qc",
                                                "final_offset_H",
                                                "final_offset_qc",
                                                "settling_H",
                                                "settling_qc",
                                                "fallbacks",
                                                "solve_mean_ms",
                                                "solve_p99_ms",
                                                "solve_max_ms",
                                                "envelope",
                                                "wear",
                                                "mu_Pa_s",
                                                "rho_kg_m3",
                                                "IP",
                                                "k_c",
                                                "pr_Pa",
                                                "pm_Pa",
                                                "pr_step_k",
                                                "pr_step_Pa",
                                                "pm_step_k",
                                                "pm_step_Pa",
                                                "bias_input",
                                                "bias_k",
                                                "bias_value",
                                                "noise",
                                                "setpoints",
                                                "near_limit_setpoints",
                                                "redraws",
                                                "error"};
  return cols;
}

std::string EpisodeCsvHeader() {
  std::string s;
  for (const auto& c : EpisodeCsvColumns()) s += (s.empty() ? "" : ",") + c;
  return s;
}

std::string FormatEpisodeRow(const EpisodeRow& r) {
  const auto I = [](int v) { return std::to_string(v); };
  const std::vector<std::string> f = {
      I(r.episode),
      r.controller,
      I(r.finished ? 1 : 0),
      I(r.samples),
      I(r.violation_samples),
      Num(r.worst_violation_m),
      Num(r.min_margin_m),
      Num(r.iae_H),
      Num(r.iae_qc),
      JoinList(r.final_offset_H, Num),
      JoinList(r.final_offset_qc, Num),
      JoinList(r.settling_H, I),
      JoinList(r.settling_qc, I),
      I(r.fallbacks),
      Num(r.solve_mean_ms),
      Num(r.solve_p99_ms),
      Num(r.solve_max_ms),
      r.envelope,
      Num(r.wear),
      Num(r.mu_Pa_s),
      Num(r.rho_kg_m3),
      Num(r.IP),
      Num(r.k_c),
      Num(r.pr_Pa),
      Num(r.pm_Pa),
      I(r.pr_step_k),
      Num(r.pr_step_Pa),
      I(r.pm_step_k),
      Num(r.pm_step_Pa),
      r.bias_input,
      I(r.bias_k),
      Num(r.bias_value),
      I(r.noise ? 1 : 0),
      JoinList(
          r.setpoints,
          [&](const SetpointChange& s) { return I(s.k) + ":" + Num(s.H_m) + ":" + Num(s.qc_m3h); }),
      I(r.near_limit_setpoints),
      I(r.redraws),
      r.error};
  std::string s;
  for (size_t i = 0; i < f.size(); ++i) s += (i ? "," : "") + f[i];
  return s;
}

namespace {

// Reads the fields of one episodes.csv row in column order; a bad field names the source and
// the column.
class EpisodeFields {
 public:
  EpisodeFields(const std::vector<std::string>& fields, const std::string& source)
      : f_(fields), source_(source) {}

  std::string Where() const { return source_ + ": column '" + EpisodeCsvColumns()[i_] + "'"; }
  double Double() {
    const std::string where = Where();
    return ParseDouble(f_[i_++], where);
  }
  int Int() {
    const std::string where = Where();
    return ParseInt(f_[i_++], where);
  }
  bool Flag() { return Int() != 0; }
  std::string Text() { return f_[i_++]; }
  // A space-separated list (empty fields allowed).
  std::vector<double> Doubles() {
    std::vector<double> v;
    const std::string where = Where();
    for (const auto& t : Items()) v.push_back(ParseDouble(t, where));
    return v;
  }
  std::vector<int> Ints() {
    std::vector<int> v;
    const std::string where = Where();
    for (const auto& t : Items()) v.push_back(ParseInt(t, where));
    return v;
  }
  // The set-points column: space-separated k:H:q_c triples.
  std::vector<SetpointChange> Setpoints() {
    std::vector<SetpointChange> v;
    const std::string where = Where();
    for (const auto& t : Items()) {
      const auto p = SplitOn(t, ':');
      if (p.size() != 3) throw Error(where + ": '" + t + "' is not k:H:q_c");
      v.push_back({ParseInt(p[0], where), ParseDouble(p[1], where), ParseDouble(p[2], where)});
    }
    return v;
  }

 private:
  std::vector<std::string> Items() {
    std::vector<std::string> items;
    for (const auto& t : SplitOn(f_[i_], ' '))
      if (!t.empty()) items.push_back(t);
    ++i_;
    return items;
  }

  const std::vector<std::string>& f_;
  const std::string& source_;
  size_t i_ = 0;
};

// The run's columns: episode .. solve_max_ms.
void ReadRunColumns(EpisodeFields* in, EpisodeRow* r) {
  r->episode = in->Int();
  r->controller = in->Text();
  r->finished = in->Flag();
  r->samples = in->Int();
  r->violation_samples = in->Int();
  r->worst_violation_m = in->Double();
  r->min_margin_m = in->Double();
  r->iae_H = in->Double();
  r->iae_qc = in->Double();
  r->final_offset_H = in->Doubles();
  r->final_offset_qc = in->Doubles();
  r->settling_H = in->Ints();
  r->settling_qc = in->Ints();
  r->fallbacks = in->Int();
  r->solve_mean_ms = in->Double();
  r->solve_p99_ms = in->Double();
  r->solve_max_ms = in->Double();
}

// The draw's columns: envelope .. error.
void ReadDrawColumns(EpisodeFields* in, EpisodeRow* r) {
  r->envelope = in->Text();
  r->wear = in->Double();
  r->mu_Pa_s = in->Double();
  r->rho_kg_m3 = in->Double();
  r->IP = in->Double();
  r->k_c = in->Double();
  r->pr_Pa = in->Double();
  r->pm_Pa = in->Double();
  r->pr_step_k = in->Int();
  r->pr_step_Pa = in->Double();
  r->pm_step_k = in->Int();
  r->pm_step_Pa = in->Double();
  r->bias_input = in->Text();
  r->bias_k = in->Int();
  r->bias_value = in->Double();
  r->noise = in->Flag();
  r->setpoints = in->Setpoints();
  r->near_limit_setpoints = in->Int();
  r->redraws = in->Int();
  r->error = in->Text();
}

}  // namespace

EpisodeRow ParseEpisodeRow(const std::string& line, const std::string& source) {
  const std::vector<std::string> f = SplitOn(line, ',');
  const auto& cols = EpisodeCsvColumns();
  if (f.size() != cols.size()) {
    throw Error(source + ": a row has " + std::to_string(f.size()) + " fields, expected " +
                std::to_string(cols.size()));
  }
  EpisodeFields in(f, source);
  EpisodeRow r;
  ReadRunColumns(&in, &r);
  ReadDrawColumns(&in, &r);
  if (r.controller.empty()) throw Error(source + ": empty controller key");
  return r;
}

std::pair<double, double> WilsonInterval(int k, int n, double z) {
  if (n <= 0) return {0.0, 1.0};
  const double p = static_cast<double>(k) / n;
  const double z2 = z * z;
  const double denom = 1 + z2 / n;
  const double centre = (p + z2 / (2.0 * n)) / denom;
  const double half = z * std::sqrt(p * (1 - p) / n + z2 / (4.0 * n * n)) / denom;
  // k = 0 and k = n have the exact bounds 0 and 1 (the formula leaves a rounding residue).
  return {k <= 0 ? 0.0 : std::max(0.0, centre - half), k >= n ? 1.0 : std::min(1.0, centre + half)};
}

double McNemarExactP(int b, int c) {
  const int n = b + c;
  if (n <= 0) return 1.0;
  const int m = std::min(b, c);
  // sum_{i <= m} C(n, i) / 2^n in logs (n can be in the thousands)
  double sum = 0;
  for (int i = 0; i <= m; ++i) {
    sum += std::exp(std::lgamma(n + 1.0) - std::lgamma(i + 1.0) - std::lgamma(n - i + 1.0) -
                    n * std::log(2.0));
  }
  return std::min(1.0, 2 * sum);
}

namespace {

// Episode order, then controller order; rows of other episodes / controllers and duplicates
// (the first one wins) are dropped.
std::vector<EpisodeRow> CampaignRows(const CampaignInfo& info, std::vector<EpisodeRow> rows) {
  std::map<std::string, int> order;
  for (size_t i = 0; i < info.controllers.size(); ++i)
    order[info.controllers[i]] = static_cast<int>(i);
  rows.erase(std::remove_if(rows.begin(), rows.end(),
                            [&](const EpisodeRow& r) {
                              return r.episode < 0 || r.episode >= info.episodes ||
                                     !order.count(r.controller);
                            }),
             rows.end());
  std::stable_sort(rows.begin(), rows.end(), [&](const EpisodeRow& a, const EpisodeRow& b) {
    if (a.episode != b.episode) return a.episode < b.episode;
    return order[a.controller] < order[b.controller];
  });
  rows.erase(std::unique(rows.begin(), rows.end(),
                         [](const EpisodeRow& a, const EpisodeRow& b) {
                           return a.episode == b.episode && a.controller == b.controller;
                         }),
             rows.end());
  return rows;
}

// The two envelopes' constants on the nominal plant.
nlohmann::json EnvelopesJson() {
  using nlohmann::json;
  const esp::Model nominal;
  json envs = json::object();
  for (const auto& spec : {esp::EnvelopeSpec::Standard(), esp::EnvelopeSpec::Tight()}) {
    const esp::Envelope e(nominal, spec);
    envs[spec.name] = {
        {"k_dt", e.k_dt()},
        {"k_ut", e.k_ut()},
        {"H_max_m", std::isfinite(spec.H_max_m) ? json(spec.H_max_m) : json(nullptr)}};
  }
  return envs;
}

// How often the draws perturbed the episodes (one row per episode counts).
nlohmann::json DrawsJson(const std::vector<EpisodeRow>& rows) {
  std::map<int, const EpisodeRow*> first_row;
  for (const EpisodeRow& r : rows) first_row.emplace(r.episode, &r);
  int redraws = 0, tight = 0, biased = 0, noisy = 0;
  for (const auto& [e, r] : first_row) {
    redraws += r->redraws;
    tight += r->envelope == "tight";
    biased += r->bias_input != "none";
    noisy += r->noise;
  }
  return {{"episodes_present", first_row.size()},
          {"redraws", redraws},
          {"tight_envelope", tight},
          {"input_bias", biased},
          {"noise", noisy}};
}

// Sums over one controller's finished episodes.
struct ControllerTally {
  int n = 0, unfinished = 0, viol_eps = 0, viol_samples = 0, samples = 0, fallbacks = 0;
  double worst = 0, iae_H = 0, iae_qc = 0, time_sum = 0, p99 = 0, tmax = 0;
  std::vector<double> margins;
  std::map<std::string, std::pair<int, int>> by_env;  // envelope -> (violating, episodes)
  // factor -> level -> (violating, episodes): where the violations come from (CauseLevels)
  std::map<std::string, std::map<std::string, std::pair<int, int>>> by_cause;
};

// The level of a step size |x| against its draw's half-range a: "small" below a / 3, "large"
// from 2 a / 3, "medium" between ("none" when a = 0).
std::string ThirdOf(double x, double a) {
  if (!(a > 0)) return "none";
  const double r = std::abs(x) / a;
  return r < 1.0 / 3 ? "small" : r < 2.0 / 3 ? "medium" : "large";
}

// The size of the parameter mismatch of a draw: the largest of its parameters' distances from
// nominal, each as a share of the default draw's half-range (docs/robustness.md): wear from 1
// over 0.15, mu's log-ratio over log 3, rho over 3 %, IP over 30 %, k_c over 10 %.
double MismatchIndex(const EpisodeRow& r, const esp::Parameters& nominal) {
  const double w = (1 - r.wear) / 0.15;
  const double mu = std::abs(std::log(r.mu_Pa_s / nominal.mu)) / std::log(3.0);
  const double rho = std::abs(r.rho_kg_m3 / nominal.rho - 1) / 0.03;
  const double ip = std::abs(r.IP / nominal.IP - 1) / 0.3;
  const double kc = std::abs(r.k_c / nominal.k_c - 1) / 0.1;
  return std::max({w, mu, rho, ip, kc});
}

// The factor levels of one row (noise, input bias, the unmeasured steps, envelope, mismatch).
std::vector<std::pair<std::string, std::string>> CauseLevels(const EpisodeRow& r,
                                                             const CampaignConfig& config) {
  static const esp::Parameters nominal;
  const double m = MismatchIndex(r, nominal);
  return {{"noise", r.noise ? "on" : "off"},
          {"input_bias", r.bias_input},
          {"pm_step", ThirdOf(r.pm_step_Pa, config.pm_step_bar * 1e5)},
          {"pr_step", ThirdOf(r.pr_step_Pa, config.pr_step_bar * 1e5)},
          {"envelope", r.envelope},
          {"mismatch", m < 1.0 / 3   ? "small"
                       : m < 2.0 / 3 ? "medium"
                                     : "large"}};
}

// Tallies controller `key`; violated[episode] becomes 0 / 1 for each finished episode.
ControllerTally Tally(const std::string& key, const std::vector<EpisodeRow>& rows,
                      const CampaignConfig& config, std::vector<int>* violated) {
  ControllerTally t;
  for (const EpisodeRow& r : rows) {
    if (r.controller != key) continue;
    if (!r.finished) {
      ++t.unfinished;
      continue;
    }
    ++t.n;
    const bool v = r.violation_samples > 0;
    (*violated)[r.episode] = v ? 1 : 0;
    t.viol_eps += v;
    t.viol_samples += r.violation_samples;
    t.samples += r.samples;
    t.worst = std::max(t.worst, r.worst_violation_m);
    t.margins.push_back(r.min_margin_m);
    t.iae_H += r.iae_H;
    t.iae_qc += r.iae_qc;
    t.time_sum += r.solve_mean_ms * r.samples;
    t.p99 = std::max(t.p99, r.solve_p99_ms);
    t.tmax = std::max(t.tmax, r.solve_max_ms);
    t.fallbacks += r.fallbacks;
    auto& e = t.by_env[r.envelope];
    e.first += v;
    e.second += 1;
    for (const auto& [factor, level] : CauseLevels(r, config)) {
      auto& f = t.by_cause[factor][level];
      f.first += v;
      f.second += 1;
    }
  }
  return t;
}

nlohmann::json ControllerJson(const std::string& key, const ControllerTally& t, int episodes) {
  using nlohmann::json;
  const int n = t.n, samples = t.samples;
  const auto ci95 = WilsonInterval(t.viol_eps, n);
  json c;
  c["episodes"] = n;
  c["unfinished"] = t.unfinished;
  c["missing"] = episodes - n - t.unfinished;
  c["violation_episodes"] = t.viol_eps;
  c["violation_episode_rate"] = n ? static_cast<double>(t.viol_eps) / n : 0.0;
  c["violation_episode_rate_ci95"] = {ci95.first, ci95.second};
  c["violation_samples"] = t.viol_samples;
  c["samples"] = samples;
  c["violation_samples_per_1000"] = samples ? 1000.0 * t.viol_samples / samples : 0.0;
  c["worst_violation_m"] = t.worst;
  c["min_margin_m_quantiles"] = {{"p5", Percentile(t.margins, 5)},
                                 {"p50", Percentile(t.margins, 50)},
                                 {"p95", Percentile(t.margins, 95)}};
  c["iae_mean"] = {{"H_m", n ? t.iae_H / n : 0.0}, {"qc_m3h", n ? t.iae_qc / n : 0.0}};
  c["solve_time_ms"] = {
      {"mean", samples ? t.time_sum / samples : 0.0}, {"p99", t.p99}, {"max", t.tmax}};
  c["fallbacks"] = t.fallbacks;
  json env = json::object();
  for (const auto& [name, vn] : t.by_env) {
    const auto ci_e = WilsonInterval(vn.first, vn.second);
    env[name] = {{"episodes", vn.second},
                 {"violation_episode_rate", static_cast<double>(vn.first) / vn.second},
                 {"violation_episode_rate_ci95", {ci_e.first, ci_e.second}}};
  }
  c["by_envelope"] = env;
  json causes = json::object();
  for (const auto& [factor, levels] : t.by_cause) {
    json f = json::object();
    for (const auto& [level, vn] : levels) {
      const auto ci_l = WilsonInterval(vn.first, vn.second);
      f[level] = {{"episodes", vn.second},
                  {"violation_episodes", vn.first},
                  {"violation_episode_rate", static_cast<double>(vn.first) / vn.second},
                  {"violation_episode_rate_ci95", {ci_l.first, ci_l.second}}};
    }
    causes[factor] = f;
  }
  c["by_cause"] = causes;
  if (key.rfind("RNMPC_MZ_", 0) == 0) {
    std::vector<int> zones;
    for (size_t i = 9; i < key.size(); ++i) zones.push_back(key[i] - '0');
    c["ensemble"] = zones;
  }
  return c;
}

// McNemar comparison of every pair of controllers on the episodes both finished.
nlohmann::json PairedJson(const CampaignInfo& info, const std::vector<std::vector<int>>& violated) {
  nlohmann::json paired = nlohmann::json::array();
  for (size_t a = 0; a < info.controllers.size(); ++a) {
    for (size_t b = a + 1; b < info.controllers.size(); ++b) {
      int both = 0, only_a = 0, only_b = 0, neither = 0;
      for (int e = 0; e < info.episodes; ++e) {
        const int va = violated[a][e], vb = violated[b][e];
        if (va < 0 || vb < 0) continue;
        both += va && vb;
        only_a += va && !vb;
        only_b += !va && vb;
        neither += !va && !vb;
      }
      paired.push_back({{"a", info.controllers[a]},
                        {"b", info.controllers[b]},
                        {"episodes", both + only_a + only_b + neither},
                        {"both_violate", both},
                        {"only_a_violates", only_a},
                        {"only_b_violates", only_b},
                        {"neither_violates", neither},
                        {"mcnemar_p", McNemarExactP(only_a, only_b)}});
    }
  }
  return paired;
}

}  // namespace

nlohmann::json AggregateCampaign(const CampaignInfo& info, std::vector<EpisodeRow> rows) {
  using nlohmann::json;
  rows = CampaignRows(info, std::move(rows));
  // violated[c][episode]: -1 missing / unfinished, 0 / 1
  std::vector<std::vector<int>> violated(info.controllers.size(),
                                         std::vector<int>(info.episodes, -1));
  json report;
  report["schema"] = "srmpc.robustness";
  report["schema_version"] = kRobustnessSchemaVersion;
  report["seed"] = info.seed;
  report["rng"] = kRngName;
  report["episodes"] = info.episodes;
  report["controllers"] = info.controllers;
  report["models"] = info.models;
  report["config"] = CampaignConfigToJson(info.config);
  report["envelopes"] = EnvelopesJson();
  report["draws"] = DrawsJson(rows);
  json per = json::object();
  for (size_t ci = 0; ci < info.controllers.size(); ++ci) {
    const std::string& key = info.controllers[ci];
    per[key] = ControllerJson(key, Tally(key, rows, info.config, &violated[ci]), info.episodes);
  }
  report["per_controller"] = per;
  report["paired"] = PairedJson(info, violated);
  return report;
}

// The by_cause split: one table per factor, a column per level (rate [Wilson 95 %] (n)).
std::string CauseMarkdown(const nlohmann::json& r) {
  std::ostringstream s;
  if (r["controllers"].empty()) return "";
  const auto& first = r["per_controller"][r["controllers"][0].get<std::string>()];
  if (!first.contains("by_cause")) return "";
  s << "\nWhere the violations come from (violating-episode rate [95 % Wilson] (episodes)):\n";
  for (const auto& item : first["by_cause"].items()) {
    const std::string factor = item.key();
    std::vector<std::string> levels;
    for (const auto& key : r["controllers"]) {
      for (const auto& level :
           r["per_controller"][key.get<std::string>()]["by_cause"][factor].items()) {
        if (std::find(levels.begin(), levels.end(), level.key()) == levels.end()) {
          levels.push_back(level.key());
        }
      }
    }
    s << "\n| " << factor << " |";
    for (const auto& l : levels) s << " " << l << " |";
    s << "\n|---|";
    for (std::size_t i = 0; i < levels.size(); ++i) s << "---|";
    s << "\n";
    for (const auto& key : r["controllers"]) {
      const auto& f = r["per_controller"][key.get<std::string>()]["by_cause"][factor];
      s << "| " << key.get<std::string>();
      for (const auto& l : levels) {
        if (!f.contains(l)) {
          s << " | –";
          continue;
        }
        const auto& e = f[l];
        s << " | " << FormatNumberDigits(e["violation_episode_rate"].get<double>(), 3) << " ["
          << FormatNumberDigits(e["violation_episode_rate_ci95"][0].get<double>(), 3) << ", "
          << FormatNumberDigits(e["violation_episode_rate_ci95"][1].get<double>(), 3) << "] ("
          << e["episodes"].get<int>() << ")";
      }
      s << " |\n";
    }
  }
  return s.str();
}

std::string CampaignMarkdown(const nlohmann::json& r) {
  std::ostringstream s;
  const auto F = [](double v, int digits) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", digits, v);
    return std::string(buf);
  };
  const auto P = [&](double p) {  // p-values: 4 decimals, small ones in scientific notation
    if (p >= 1e-4) return F(p, 4);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2g", p);
    return std::string(buf);
  };
  s << "# Robustness campaign\n\n";
  s << "seed " << r["seed"].get<std::uint64_t>() << ", " << r["episodes"].get<int>()
    << " episodes; perturbed plants drawn again: " << r["draws"]["redraws"].get<int>()
    << "; tight envelope in " << r["draws"]["tight_envelope"].get<int>() << ", input bias in "
    << r["draws"]["input_bias"].get<int>() << ", noise in " << r["draws"]["noise"].get<int>()
    << " episodes.";
  if (r.contains("wall_time_s"))
    s << " Wall time " << F(r["wall_time_s"].get<double>(), 1) << " s.";
  s << "\n\n";
  s << "| controller | episodes | violating episodes | rate | 95 % Wilson | viol. samples / 1000 | "
       "worst m | min margin p5 / p50 / p95 m | IAE H | IAE q_c | solve ms mean / p99 / max | "
       "fallbacks | unfinished |\n";
  s << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& key : r["controllers"]) {
    const auto& c = r["per_controller"][key.get<std::string>()];
    const auto& q = c["min_margin_m_quantiles"];
    const auto& t = c["solve_time_ms"];
    s << "| " << key.get<std::string>() << " | " << c["episodes"].get<int>() << " | "
      << c["violation_episodes"].get<int>() << " | "
      << F(c["violation_episode_rate"].get<double>(), 3) << " | ["
      << F(c["violation_episode_rate_ci95"][0].get<double>(), 3) << ", "
      << F(c["violation_episode_rate_ci95"][1].get<double>(), 3) << "] | "
      << F(c["violation_samples_per_1000"].get<double>(), 2) << " | "
      << F(c["worst_violation_m"].get<double>(), 3) << " | " << F(q["p5"].get<double>(), 2) << " / "
      << F(q["p50"].get<double>(), 2) << " / " << F(q["p95"].get<double>(), 2) << " | "
      << F(c["iae_mean"]["H_m"].get<double>(), 1) << " | "
      << F(c["iae_mean"]["qc_m3h"].get<double>(), 2) << " | " << F(t["mean"].get<double>(), 3)
      << " / " << F(t["p99"].get<double>(), 3) << " / " << F(t["max"].get<double>(), 3) << " | "
      << c["fallbacks"].get<int>() << " | " << c["unfinished"].get<int>() << " |\n";
  }
  s << "\nBy envelope (violating-episode rate, 95 % Wilson interval):\n\n";
  s << "| controller | standard | tight |\n|---|---|---|\n";
  for (const auto& key : r["controllers"]) {
    const auto& env = r["per_controller"][key.get<std::string>()]["by_envelope"];
    s << "| " << key.get<std::string>();
    for (const char* name : {"standard", "tight"}) {
      if (env.contains(name)) {
        const auto& e = env[name];
        s << " | " << F(e["violation_episode_rate"].get<double>(), 3) << " ["
          << F(e["violation_episode_rate_ci95"][0].get<double>(), 3) << ", "
          << F(e["violation_episode_rate_ci95"][1].get<double>(), 3)
          << "] (n = " << e["episodes"].get<int>() << ")";
      } else {
        s << " | –";
      }
    }
    s << " |\n";
  }
  s << CauseMarkdown(r);
  s << "\nPaired comparisons over the same episodes (exact two-sided McNemar test):\n\n";
  s << "| A | B | episodes | both violate | only A | only B | neither | McNemar p |\n";
  s << "|---|---|---|---|---|---|---|---|\n";
  for (const auto& p : r["paired"]) {
    s << "| " << p["a"].get<std::string>() << " | " << p["b"].get<std::string>() << " | "
      << p["episodes"].get<int>() << " | " << p["both_violate"].get<int>() << " | "
      << p["only_a_violates"].get<int>() << " | " << p["only_b_violates"].get<int>() << " | "
      << p["neither_violates"].get<int>() << " | " << P(p["mcnemar_p"].get<double>()) << " |\n";
  }
  return s.str();
}

EnsembleChoice SelectEnsemble(const nlohmann::json& report_json, double alpha,
                              const std::string& source) {
  if (!(alpha > 0 && alpha < 1)) throw Error("ensemble selection: alpha must be in (0, 1)");
  const JsonReader report(report_json, source);
  const JsonReader per_controller = report.RequireObject().Object("per_controller");
  EnsembleChoice choice;
  for (const std::string& key : report.StringArray("controllers")) {
    const JsonReader c = per_controller.Object(key);
    if (!c.Has("ensemble")) continue;
    EnsembleCandidate e;
    e.key = key;
    for (const JsonReader& z : c.Array("ensemble").Elements()) {
      e.ensemble.push_back(static_cast<int>(z.AsInteger(1, 64)));
    }
    e.rate = c.Number("violation_episode_rate");
    const JsonReader ci = c.Array("violation_episode_rate_ci95");
    if (ci.size() != 2) ci.Fail("must be [low, high]");
    e.ci95 = {ci[0].AsNumber(), ci[1].AsNumber()};
    e.solve_mean_ms = c.Object("solve_time_ms").Number("mean");
    choice.candidates.push_back(e);
  }
  if (choice.candidates.empty()) {
    throw Error("ensemble selection: the campaign ran no RNMPC_MZ ensemble (use --ensembles)");
  }
  const auto better = [](const EnsembleCandidate& a, const EnsembleCandidate& b) {
    if (a.rate != b.rate) return a.rate < b.rate;
    if (a.ensemble.size() != b.ensemble.size()) return a.ensemble.size() < b.ensemble.size();
    return a.solve_mean_ms < b.solve_mean_ms;
  };
  const EnsembleCandidate* best = &choice.candidates.front();
  for (const auto& e : choice.candidates) {
    if (better(e, *best)) best = &e;
  }
  choice.best = best->key;
  const EnsembleCandidate* chosen = nullptr;
  for (auto& e : choice.candidates) {
    e.p_vs_best = 1.0;
    if (e.key != choice.best) {
      for (const JsonReader& p : report.Array("paired").Elements()) {
        const std::string a = p.String("a"), b = p.String("b");
        if ((a == e.key && b == choice.best) || (a == choice.best && b == e.key)) {
          e.p_vs_best = p.Number("mcnemar_p");
        }
      }
    }
    e.acceptable = e.rate <= best->rate || e.p_vs_best >= alpha;
    if (!e.acceptable) continue;
    if (!chosen || e.ensemble.size() < chosen->ensemble.size() ||
        (e.ensemble.size() == chosen->ensemble.size() && better(e, *chosen))) {
      chosen = &e;
    }
  }
  choice.chosen = chosen->key;
  return choice;
}

}  // namespace srmpc::rnmpc
