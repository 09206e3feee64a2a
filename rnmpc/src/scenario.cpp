#include "srmpc/rnmpc/scenario.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>

#include "srmpc/common/error.h"
#include "srmpc/common/format.h"
#include "srmpc/common/json_io.h"
#include "srmpc/common/json_reader.h"
#include "srmpc/common/timing.h"
#include "srmpc/common/validation.h"
#include "srmpc/esp_model/steady_state.h"
#include "srmpc/esp_model/zones.h"

namespace srmpc::rnmpc {
namespace {

constexpr const char* kSchema = "srmpc.scenario";
constexpr int kSchemaVersion = 1;

// An array of at most kMaxScenarioEvents entries (checked before anything is stored).
std::vector<JsonReader> Events(const JsonReader& j, const std::string& key) {
  const JsonReader a = j.Array(key);
  if (a.size() > kMaxScenarioEvents) {
    a.Fail("has " + std::to_string(a.size()) + " entries (at most " +
           std::to_string(kMaxScenarioEvents) + ")");
  }
  return a.Elements();
}

// A sample index or count: an integer within +-kMaxScenarioSamples (get<int>() would wrap).
int SampleIndex(const JsonReader& j, const std::string& key) {
  return j.Int(key, -kMaxScenarioSamples, kMaxScenarioSamples);
}

// Scenario messages print numbers with 10 significant digits.
std::string Num(double v) { return FormatNumberDigits(v, 10); }

// The physics rule of docs/scenarios.md ("What a run file may ask for"): the plant must start
// inside the controller's input box, and every set-point must be a steady state of the nominal
// plant (nominal disturbances) whose inputs lie in that box and whose (q_c, H) lies inside the
// envelope band in force. Anything else is a target no controller can reach: a run with it would
// "succeed" while tracking nothing.
bool CheckPhysics(const ScenarioSpec& s, std::string* error) {
  const std::string where = "scenario '" + s.id + "': ";
  const ControllerTuning& t = s.tuning;
  esp::InputBox box{t.u_min[0], t.u_max[0], t.u_min[1], t.u_max[1]};
  const auto box_text = "the input box f in [" + Num(box.f_min_Hz) + ", " + Num(box.f_max_Hz) +
                        "] Hz, Zc in [" + Num(box.zc_min) + ", " + Num(box.zc_max) + "]";
  if (s.initial_inputs) {
    const esp::Inputs& u = *s.initial_inputs;
    if (!(u.f_Hz >= box.f_min_Hz && u.f_Hz <= box.f_max_Hz)) {
      return Fail(error,
                  where + "initial_inputs.f_Hz = " + Num(u.f_Hz) + " Hz is outside " + box_text);
    }
    if (!(u.zc >= box.zc_min && u.zc <= box.zc_max)) {
      return Fail(error, where + "initial_inputs.zc = " + Num(u.zc) + " is outside " + box_text);
    }
  }
  const esp::Model model;
  const esp::Envelope envelope(model, s.envelope);
  for (size_t i = 0; i < s.setpoints.size(); ++i) {
    const SetpointChange& sp = s.setpoints[i];
    const std::string field = where + "setpoints[" + std::to_string(i) + "] (H_m = " + Num(sp.H_m) +
                              ", qc_m3h = " + Num(sp.qc_m3h) + ")";
    const esp::InverseSolution inv = esp::SolveInverse(model, sp.H_m, sp.qc_m3h);
    if (!inv.IsSolutionUsable()) return Fail(error, field + " is unreachable: " + inv.message);
    // The inverse lands on a bound only to within rounding.
    if (!box.Contains(inv.u, 1e-9)) {
      return Fail(error, field + " is unreachable: it needs f = " + Num(inv.u.f_Hz) +
                             " Hz, Zc = " + Num(inv.u.zc) + ", outside " + box_text);
    }
    const double margin = envelope.BandMargin(sp.qc_m3h, sp.H_m);
    if (margin < 0) {
      return Fail(error, field + " is outside the '" + s.envelope.name + "' envelope band " +
                             Num(envelope.BandLower(sp.qc_m3h)) +
                             " <= H <= " + Num(envelope.BandUpper(sp.qc_m3h)) + " m at this flow");
    }
  }
  return true;
}

std::array<double, 2> Pair(const JsonReader& j, const std::string& key) {
  const JsonReader a = j.Array(key);
  if (a.size() != 2) a.Fail("must be an array of two numbers");
  return {a[0].AsFiniteNumber(), a[1].AsFiniteNumber()};
}

// Fails on keys that are not in `allowed`, so that a typo does not silently keep a default.
void CheckKeys(const JsonReader& j, const std::set<std::string>& allowed) {
  for (const auto& [key, value] : j.Members()) {
    if (!allowed.count(key)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      j.Fail("unknown key '" + key + "' (allowed: " + list + ")");
    }
  }
}

void ReadSetpoints(const JsonReader& j, ScenarioSpec* s) {
  s->setpoints.clear();
  for (const JsonReader& e : Events(j, "setpoints")) {
    CheckKeys(e, {"k", "H_m", "qc_m3h"});
    s->setpoints.push_back({SampleIndex(e, "k"), e.FiniteNumber("H_m"), e.FiniteNumber("qc_m3h")});
  }
}

// "standard", "tight", or an object overriding fields of the current envelope.
void ReadEnvelope(const JsonReader& e, esp::EnvelopeSpec* env) {
  if (e.json().is_string()) {
    const std::string name = e.AsString();
    if (name == "standard") {
      *env = esp::EnvelopeSpec::Standard();
    } else if (name == "tight") {
      *env = esp::EnvelopeSpec::Tight();
    } else {
      e.Fail("must be \"standard\", \"tight\" or an object");
    }
    return;
  }
  CheckKeys(e, {"name", "q0_min_m3h", "q0_max_m3h", "f_min_Hz", "f_max_Hz", "H_max_m"});
  env->name = e.String("name", env->name);
  env->q0_min_m3h = e.FiniteNumber("q0_min_m3h", env->q0_min_m3h);
  env->q0_max_m3h = e.FiniteNumber("q0_max_m3h", env->q0_max_m3h);
  env->f_min_Hz = e.FiniteNumber("f_min_Hz", env->f_min_Hz);
  env->f_max_Hz = e.FiniteNumber("f_max_Hz", env->f_max_Hz);
  if (e.Has("H_max_m")) {  // null: no head cap
    env->H_max_m = e.At("H_max_m").json().is_null() ? std::numeric_limits<double>::infinity()
                                                    : e.FiniteNumber("H_max_m");
  }
}

void ReadSteps(const JsonReader& j, ScenarioSpec* s) {
  if (j.Has("disturbance_steps")) {
    s->disturbance_steps.clear();
    for (const JsonReader& e : Events(j, "disturbance_steps")) {
      CheckKeys(e, {"k", "dpm_Pa", "dpr_Pa"});
      esp::DisturbanceStep d;
      d.k = SampleIndex(e, "k");
      d.dpm_Pa = e.FiniteNumber("dpm_Pa", d.dpm_Pa);
      d.dpr_Pa = e.FiniteNumber("dpr_Pa", d.dpr_Pa);
      s->disturbance_steps.push_back(d);
    }
  }
  if (j.Has("bias_steps")) {
    s->bias_steps.clear();
    for (const JsonReader& e : Events(j, "bias_steps")) {
      CheckKeys(e, {"k", "df_Hz", "dzc"});
      esp::InputBiasStep b;
      b.k = SampleIndex(e, "k");
      b.df_Hz = e.FiniteNumber("df_Hz", b.df_Hz);
      b.dzc = e.FiniteNumber("dzc", b.dzc);
      s->bias_steps.push_back(b);
    }
  }
}

void ReadNoise(const JsonReader& n, ScenarioSpec* s) {
  n.RequireObject();
  CheckKeys(n, {"sigma_H_m", "sigma_qc_m3h", "seed"});
  s->noise_sigma_H_m = n.FiniteNumber("sigma_H_m", s->noise_sigma_H_m);
  s->noise_sigma_qc_m3h = n.FiniteNumber("sigma_qc_m3h", s->noise_sigma_qc_m3h);
  s->noise_seed = n.Unsigned("seed", s->noise_seed);
}

void ReadTuning(const JsonReader& t, ControllerTuning* c) {
  t.RequireObject();
  CheckKeys(t, {"Np", "Nc", "Q", "R", "du_max", "u_min", "u_max", "y_scale", "u_scale", "omega",
                "K", "time_limit_s", "offset_filter", "kalman_sigma_v", "kalman_sigma_w"});
  if (t.Has("Np")) c->Np = SampleIndex(t, "Np");
  if (t.Has("Nc")) c->Nc = SampleIndex(t, "Nc");
  for (const auto& [key, field] :
       std::initializer_list<std::pair<const char*, std::array<double, 2> ControllerTuning::*>>{
           {"Q", &ControllerTuning::Q},
           {"R", &ControllerTuning::R},
           {"du_max", &ControllerTuning::du_max},
           {"u_min", &ControllerTuning::u_min},
           {"u_max", &ControllerTuning::u_max},
           {"y_scale", &ControllerTuning::y_scale},
           {"u_scale", &ControllerTuning::u_scale}}) {
    if (t.Has(key)) c->*field = Pair(t, key);
  }
  c->filter.omega = t.FiniteNumber("omega", c->filter.omega);
  c->filter.K = t.FiniteNumber("K", c->filter.K);
  c->time_limit_s = t.FiniteNumber("time_limit_s", c->time_limit_s);
  if (t.Has("offset_filter") && !Parse(t.String("offset_filter"), &c->offset_filter)) {
    t.Fail("offset_filter", "must be \"paper\" or \"kalman\"");
  }
  if (t.Has("kalman_sigma_v")) c->kalman.sigma_v = Pair(t, "kalman_sigma_v");
  if (t.Has("kalman_sigma_w")) c->kalman.sigma_w = Pair(t, "kalman_sigma_w");
}

// initial_inputs (null: the steady state of the first set-point), constraint_correction and
// envelope_backoff_m.
void ReadStart(const JsonReader& j, ScenarioSpec* s) {
  if (const auto u = j.Find("initial_inputs")) {
    if (u->json().is_null()) {
      s->initial_inputs.reset();
    } else {
      u->RequireObject();
      CheckKeys(*u, {"f_Hz", "zc"});
      s->initial_inputs = esp::Inputs{u->FiniteNumber("f_Hz"), u->FiniteNumber("zc")};
    }
  }
  if (j.Has("constraint_correction") &&
      !Parse(j.String("constraint_correction"), &s->constraint_correction)) {
    j.Fail("constraint_correction", "must be \"none\", \"own\" or \"nominal\"");
  }
  s->envelope_backoff_m = j.FiniteNumber("envelope_backoff_m", s->envelope_backoff_m);
}

}  // namespace

const char* ToString(ConstraintCorrection c) {
  switch (c) {
    case ConstraintCorrection::kNone:
      return "none";
    case ConstraintCorrection::kOwn:
      return "own";
    case ConstraintCorrection::kNominal:
      return "nominal";
  }
  return "unknown";
}

bool Parse(const std::string& text, ConstraintCorrection* out) {
  for (ConstraintCorrection c :
       {ConstraintCorrection::kNone, ConstraintCorrection::kOwn, ConstraintCorrection::kNominal}) {
    if (text == ToString(c)) {
      *out = c;
      return true;
    }
  }
  return false;
}

const std::vector<std::string>& BuiltinScenarioIds() {
  static const std::vector<std::string> ids = {"1", "1n", "2", "3", "3t"};
  return ids;
}

bool ControllerTuning::IsValid(std::string* error) const {
  if (Np < 1) return Fail(error, "tuning.Np: must be >= 1");
  if (Nc < 1 || Nc > Np) return Fail(error, "tuning.Nc: must be in 1..Np");
  for (int i = 0; i < 2; ++i) {
    if (!(Q[i] >= 0) || !std::isfinite(Q[i])) return Fail(error, "tuning.Q: must be >= 0");
    if (!(R[i] > 0) || !std::isfinite(R[i])) return Fail(error, "tuning.R: must be > 0");
    if (!(du_max[i] > 0) || !std::isfinite(du_max[i])) {
      return Fail(error, "tuning.du_max: must be > 0");
    }
    if (!(y_scale[i] > 0) || !std::isfinite(y_scale[i]) || !(u_scale[i] > 0) ||
        !std::isfinite(u_scale[i])) {
      return Fail(error, "tuning.y_scale and tuning.u_scale must be finite and > 0");
    }
    if (!(u_min[i] < u_max[i]) || !std::isfinite(u_min[i]) || !std::isfinite(u_max[i])) {
      return Fail(error, "tuning.u_min: must be below tuning.u_max");
    }
  }
  if (!(u_min[0] > 0) || !(u_max[0] <= esp::kModelFMaxHz) || !(u_min[1] > 0) || !(u_max[1] <= 1)) {
    return Fail(error, "tuning input bounds must satisfy 0 < f <= " + Num(esp::kModelFMaxHz) +
                           " Hz and 0 < Zc <= 1");
  }
  if (!(time_limit_s > 0) || !std::isfinite(time_limit_s)) {
    return Fail(error, "tuning.time_limit_s: must be > 0");
  }
  return filter.IsValid(error) && kalman.IsValid(error);
}

bool ScenarioSpec::IsValid(std::string* error) const {
  if (samples < 2) return Fail(error, "scenario '" + id + "': samples must be >= 2");
  if (!(sample_time_s > 0)) return Fail(error, "scenario '" + id + "': sample_time_s must be > 0");
  if (setpoints.empty() || setpoints.front().k != 0) {
    return Fail(error, "scenario '" + id + "': the first set-point must start at k = 0");
  }
  for (size_t i = 0; i < setpoints.size(); ++i) {
    const auto& s = setpoints[i];
    if (i > 0 && s.k <= setpoints[i - 1].k) {
      return Fail(error, "scenario '" + id + "': set-points must be in increasing k");
    }
    if (s.k >= samples) {
      return Fail(error, "scenario '" + id + "': set-point at k = " + std::to_string(s.k) +
                             " is after the last sample");
    }
    if (!(s.H_m > 0 && s.qc_m3h > 0) || !std::isfinite(s.H_m) || !std::isfinite(s.qc_m3h)) {
      return Fail(error, "scenario '" + id + "': set-points must be finite and > 0");
    }
  }
  if (samples > kMaxScenarioSamples) {
    return Fail(error,
                "scenario '" + id + "': samples must be <= " + std::to_string(kMaxScenarioSamples));
  }
  if (initial_inputs) {
    std::string e;
    if (!esp::ValidateInputs(*initial_inputs, {}, &e)) {
      return Fail(error, "scenario '" + id + "': initial inputs: " + e);
    }
  }
  esp::PlantOptions plant;
  plant.disturbance_steps = disturbance_steps;
  plant.bias_steps = bias_steps;
  plant.noise_sigma_H_m = noise_sigma_H_m;
  plant.noise_sigma_qc_m3h = noise_sigma_qc_m3h;
  if (!plant.IsValid(error)) return false;
  if (!envelope.IsValid(error)) return false;
  if (!(envelope_backoff_m >= 0) || !std::isfinite(envelope_backoff_m)) {
    return Fail(error, "scenario '" + id + "': envelope_backoff_m must be finite and >= 0");
  }
  if (!tuning.IsValid(error)) return false;
  return CheckPhysics(*this, error);
}

const SetpointChange& ScenarioSpec::SetpointAt(int k) const {
  const SetpointChange* current = &setpoints.front();
  for (const auto& s : setpoints) {
    if (s.k <= k) current = &s;
  }
  return *current;
}

ScenarioSpec ScenarioSpec::Builtin(const std::string& id) {
  ScenarioSpec s;
  s.id = id;
  if (id == "1" || id == "1n") {
    s.samples = 320;
    s.setpoints = {kSetpoint1, {10, 67.19, 2.27}};
    s.bias_steps = {{70, -1.5, 0.0}, {130, 0.0, -0.02}};
    s.disturbance_steps = {{190, 0.5e5, 0.0}, {250, 0.0, -0.2e5}};
    if (id == "1n") {
      s.noise_sigma_H_m = 0.3;
      s.noise_sigma_qc_m3h = 0.02;
    }
  } else if (id == "2") {
    s.samples = 240;
    s.setpoints = {kSetpoint1, {10, 49.4, 2.3}, {120, 108.0, 3.5}};
    s.envelope = esp::EnvelopeSpec::Tight();
  } else if (id == "3") {
    s.samples = 260;
    s.setpoints = {kSetpoint1, {10, 48.3, 2.3}, {80, 97.6, 3.3}, {160, 121.7, 1.4}};
  } else if (id == "3t") {
    // Scenario 3 on the tight envelope. Scenario 3's last set-point (121.7 m) is above the tight
    // H_max of 115 m, so it moves to (108 m, 2.0 m3/h): zone 1, 7 m under H_max.
    s.samples = 260;
    s.setpoints = {kSetpoint1, {10, 48.3, 2.3}, {80, 97.6, 3.3}, {160, 108.0, 2.0}};
    s.envelope = esp::EnvelopeSpec::Tight();
  } else {
    throw Error("unknown scenario id '" + id + "' (built-in: 1, 1n, 2, 3, 3t)");
  }
  return s;
}

void ApplyScenarioJson(const nlohmann::json& j, const std::string& source, ScenarioSpec* s) {
  const JsonReader r(j, source);
  r.RequireObject();
  CheckKeys(r, {"schema", "schema_version", "id", "samples", "sample_time_s", "setpoints",
                "envelope", "disturbance_steps", "bias_steps", "noise", "initial_inputs", "tuning",
                "constraint_correction", "envelope_backoff_m"});
  if (r.Has("schema")) CheckSchema(j, kSchema, kSchemaVersion, source);
  s->id = r.String("id", s->id);
  if (r.Has("samples")) s->samples = SampleIndex(r, "samples");
  s->sample_time_s = r.FiniteNumber("sample_time_s", s->sample_time_s);
  if (r.Has("setpoints")) ReadSetpoints(r, s);
  if (r.Has("envelope")) ReadEnvelope(r.At("envelope"), &s->envelope);
  ReadSteps(r, s);
  if (r.Has("noise")) ReadNoise(r.At("noise"), s);
  ReadStart(r, s);
  if (r.Has("tuning")) ReadTuning(r.At("tuning"), &s->tuning);
  std::string error;
  if (!s->IsValid(&error)) throw Error(source + ": " + error);
}

ScenarioSpec LoadScenario(const std::string& id, const std::filesystem::path& config) {
  ScenarioSpec spec = ScenarioSpec::Builtin(id);
  if (!config.empty()) ApplyScenarioJson(ReadJsonFile(config), config.string(), &spec);
  return spec;
}

nlohmann::json ScenarioToJson(const ScenarioSpec& s) {
  nlohmann::json j;
  j["schema"] = kSchema;
  j["schema_version"] = kSchemaVersion;
  j["id"] = s.id;
  j["samples"] = s.samples;
  j["sample_time_s"] = s.sample_time_s;
  for (const auto& p : s.setpoints) {
    j["setpoints"].push_back({{"k", p.k}, {"H_m", p.H_m}, {"qc_m3h", p.qc_m3h}});
  }
  const auto& e = s.envelope;
  j["envelope"] = {
      {"name", e.name},
      {"q0_min_m3h", e.q0_min_m3h},
      {"q0_max_m3h", e.q0_max_m3h},
      {"f_min_Hz", e.f_min_Hz},
      {"f_max_Hz", e.f_max_Hz},
      {"H_max_m", std::isfinite(e.H_max_m) ? nlohmann::json(e.H_max_m) : nlohmann::json()}};
  j["disturbance_steps"] = nlohmann::json::array();
  for (const auto& d : s.disturbance_steps) {
    j["disturbance_steps"].push_back({{"k", d.k}, {"dpm_Pa", d.dpm_Pa}, {"dpr_Pa", d.dpr_Pa}});
  }
  j["bias_steps"] = nlohmann::json::array();
  for (const auto& b : s.bias_steps) {
    j["bias_steps"].push_back({{"k", b.k}, {"df_Hz", b.df_Hz}, {"dzc", b.dzc}});
  }
  j["noise"] = {{"sigma_H_m", s.noise_sigma_H_m},
                {"sigma_qc_m3h", s.noise_sigma_qc_m3h},
                {"seed", s.noise_seed}};
  j["initial_inputs"] = s.initial_inputs ? nlohmann::json{{"f_Hz", s.initial_inputs->f_Hz},
                                                          {"zc", s.initial_inputs->zc}}
                                         : nlohmann::json();
  const auto& t = s.tuning;
  j["tuning"] = {{"Np", t.Np},
                 {"Nc", t.Nc},
                 {"Q", t.Q},
                 {"R", t.R},
                 {"du_max", t.du_max},
                 {"u_min", t.u_min},
                 {"u_max", t.u_max},
                 {"y_scale", t.y_scale},
                 {"u_scale", t.u_scale},
                 {"omega", t.filter.omega},
                 {"K", t.filter.K},
                 {"time_limit_s", t.time_limit_s},
                 {"offset_filter", ToString(t.offset_filter)},
                 {"kalman_sigma_v", t.kalman.sigma_v},
                 {"kalman_sigma_w", t.kalman.sigma_w}};
  j["constraint_correction"] = ToString(s.constraint_correction);
  j["envelope_backoff_m"] = s.envelope_backoff_m;
  return j;
}

}  // namespace srmpc::rnmpc
