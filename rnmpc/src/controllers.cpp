#include "srmpc/rnmpc/controllers.h"

#include <algorithm>
#include <functional>
#include <set>

#include "srmpc/common/error.h"
#include "srmpc/common/json_reader.h"
#include "srmpc/esp_model/steady_state.h"
#include "srmpc/rnmpc/mechanistic_predictor.h"
#include "srmpc/rnmpc/sr_predictor.h"

namespace srmpc::rnmpc {
namespace {

const narx::ManifestController& ManifestEntry(const narx::ModelsManifest& manifest,
                                              const std::string& controller) {
  const auto it = manifest.controllers.find(controller);
  if (it == manifest.controllers.end()) {
    throw Error(manifest.source + ": controllers." + controller + " is missing");
  }
  return it->second;
}

std::unique_ptr<SrPredictor> LoadSrPredictor(const narx::ModelsManifest& manifest,
                                             const std::string& pair) {
  return std::make_unique<SrPredictor>(narx::LoadPair(manifest, pair), pair);
}

// The zone (1..4) that holds a set-point: the zone of its steady-state inputs.
int SetpointZone(const esp::Model& plant_model, const SetpointChange& sp) {
  const esp::InverseSolution inv = esp::SolveInverse(plant_model, sp.H_m, sp.qc_m3h);
  if (!inv.IsSolutionUsable()) {
    throw Error("RNMPC_MZ: no steady state holds the set-point (" + std::to_string(sp.H_m) +
                " m, " + std::to_string(sp.qc_m3h) + " m3/h): " + inv.message);
  }
  return inv.zone;
}

}  // namespace

const char* ToString(ControllerKind kind) {
  switch (kind) {
    case ControllerKind::kNmpcMm:
      return "NMPC_MM";
    case ControllerKind::kNmpcSrm:
      return "NMPC_SRM";
    case ControllerKind::kRnmpcSz:
      return "RNMPC_SZ";
    case ControllerKind::kRnmpcMz:
      return "RNMPC_MZ";
  }
  return "unknown";
}

ControllerKind ParseControllerKind(const std::string& name) {
  for (ControllerKind k : {ControllerKind::kNmpcMm, ControllerKind::kNmpcSrm,
                           ControllerKind::kRnmpcSz, ControllerKind::kRnmpcMz}) {
    if (name == ToString(k)) return k;
  }
  throw Error("unknown controller '" + name + "' (use NMPC_MM, NMPC_SRM, RNMPC_SZ or RNMPC_MZ)");
}

bool NeedsModels(ControllerKind kind) { return kind != ControllerKind::kNmpcMm; }

ControllerConfig ParseControllerSpec(const std::string& spec) {
  ControllerConfig c;
  const std::size_t colon = spec.find(':');
  c.kind = ParseControllerKind(spec.substr(0, colon));
  if (colon != std::string::npos) {
    c.entry = spec.substr(colon + 1);
    if (c.entry.empty()) throw Error("'" + spec + "': empty manifest entry after ':'");
    if (!NeedsModels(c.kind)) {
      if (c.entry != "oracle") {
        throw Error("'" + spec + "': NMPC_MM reads no manifest entry (only NMPC_MM:oracle)");
      }
      c.oracle = true;
    }
  }
  return c;
}

namespace {

std::array<double, 2> PairOfFinite(const JsonReader& r, const std::string& key) {
  const JsonReader a = r.Array(key);
  if (a.size() != 2) a.Fail("must hold two numbers (H, qc)");
  return {a[0].AsFiniteNumber(), a[1].AsFiniteNumber()};
}

}  // namespace

void ApplyManifestControllerOptions(const narx::ModelsManifest& manifest, NmpcOptions* options) {
  if (manifest.controller_options.is_null()) return;
  const JsonReader r(manifest.controller_options, manifest.source, "controller_options");
  r.RequireObject();
  for (const auto& [key, value] : r.Members()) {
    if (key != "offset_filter" && key != "kalman" && key != "backoff_m" && key != "calibration") {
      r.Fail("unknown key '" + key + "'");
    }
  }
  if (r.Has("offset_filter") && !Parse(r.String("offset_filter"), &options->tuning.offset_filter)) {
    r.Fail("offset_filter", "must be \"paper\" or \"kalman\"");
  }
  if (const auto k = r.OptionalObject("kalman")) {
    for (const auto& [key, value] : k->Members()) {
      if (key != "sigma_v" && key != "sigma_w") k->Fail("unknown key '" + key + "'");
    }
    if (k->Has("sigma_v")) options->tuning.kalman.sigma_v = PairOfFinite(*k, "sigma_v");
    if (k->Has("sigma_w")) options->tuning.kalman.sigma_w = PairOfFinite(*k, "sigma_w");
  }
  if (r.Has("backoff_m")) {
    options->backoff_table = BackoffTableFromJson(r.Object("backoff_m").json(),
                                                  manifest.source + ": controller_options");
  }
  std::string error;
  if (!options->IsValid(&error)) throw Error(manifest.source + ": controller_options: " + error);
}

namespace {

// The controller's options: the caller's, with the scenario's tuning, envelope, back-off,
// constraint form and cost scaling (one scaling for every controller, so that costs compare).
NmpcOptions ScenarioOptions(const ScenarioSpec& spec, const NmpcOptions& base) {
  NmpcOptions options = base;
  options.tuning = spec.tuning;
  options.envelope = spec.envelope;
  options.envelope_backoff_m = spec.envelope_backoff_m;
  options.constraint_correction = spec.constraint_correction;
  options.y_scale = Eigen::Vector2d(spec.tuning.y_scale[0], spec.tuning.y_scale[1]);
  options.u_scale = Eigen::Vector2d(spec.tuning.u_scale[0], spec.tuning.u_scale[1]);
  return options;
}

// The models of the controller being built; `nominal` indexes the cost model and the last
// `extra` models are RNMPC_MZ's extra constraint pairs.
struct ModelSet {
  std::vector<std::unique_ptr<Predictor>> models;
  int nominal = 0;
  int extra = 0;
};

// NMPC_SRM and RNMPC_SZ: the nominal pair first, then the entry's (or the caller's) constraint
// pairs; NMPC_SRM keeps its own pair only.
void SingleZoneModels(const ControllerConfig& config, const narx::ModelsManifest& manifest,
                      Controller* c, ModelSet* set) {
  const std::string entry_name = config.entry.empty() ? ToString(config.kind) : config.entry;
  const narx::ManifestController& entry = ManifestEntry(manifest, entry_name);
  const std::string nominal_pair =
      config.nominal_pair.empty() ? entry.nominal : config.nominal_pair;
  if (nominal_pair.empty()) {
    throw Error(manifest.source + ": controllers." + entry_name + ".nominal is empty");
  }
  std::vector<std::string> pairs = {nominal_pair};
  const auto& extra = config.constraint_pairs.empty() ? entry.constraints : config.constraint_pairs;
  for (const auto& p : extra) {
    if (std::find(pairs.begin(), pairs.end(), p) == pairs.end()) pairs.push_back(p);
  }
  if (config.kind == ControllerKind::kNmpcSrm) pairs.resize(1);  // its own pair only
  for (const auto& p : pairs) {
    set->models.push_back(LoadSrPredictor(manifest, p));
    c->model_names.push_back(p);
  }
}

void CheckEnsemble(const std::vector<int>& ensemble) {
  if (ensemble.empty()) throw Error("RNMPC_MZ: the ensemble has no zone");
  std::set<int> seen;
  for (int z : ensemble) {
    if (z < 1 || z > 4)
      throw Error("RNMPC_MZ: ensemble zone " + std::to_string(z) + " is not 1..4");
    if (!seen.insert(z).second)
      throw Error("RNMPC_MZ: zone " + std::to_string(z) + " is listed twice");
  }
}

// RNMPC_MZ's nominal model at each set-point change: the model of the set-point's zone, looked
// up by the change's first sample (every zone was solved when the models were loaded, so the
// closed loop itself cannot fail here); an unknown change keeps the first nominal.
std::function<int(const SetpointChange&)> NominalSchedule(const ScenarioSpec& spec,
                                                          const std::vector<int>& zones,
                                                          const std::vector<int>& setpoint_zone,
                                                          int nominal) {
  std::vector<std::pair<int, int>> k_to_model;
  for (size_t i = 0; i < spec.setpoints.size(); ++i) {
    const int index =
        static_cast<int>(std::find(zones.begin(), zones.end(), setpoint_zone[i]) - zones.begin());
    k_to_model.emplace_back(spec.setpoints[i].k, index);
  }
  return [k_to_model, nominal](const SetpointChange& sp) {
    for (const auto& [k, index] : k_to_model) {
      if (k == sp.k) return index;
    }
    return nominal;
  };
}

// RNMPC_MZ: the ensemble zones' pairs, then any zone a set-point schedules as nominal that is
// not in the ensemble (needed for the cost), then the extra constraint pairs: the caller's,
// else the entry's "constraints" (none in the shipped RNMPC_MZ entry; RNMPC_SEL_MZ lists the
// pairs ensemble select chose).
void MultiZoneModels(const esp::Model& plant_model, const ScenarioSpec& spec,
                     const ControllerConfig& config, const narx::ModelsManifest& manifest,
                     Controller* c, ModelSet* set) {
  const narx::ManifestController& entry =
      ManifestEntry(manifest, config.entry.empty() ? "RNMPC_MZ" : config.entry);
  CheckEnsemble(config.ensemble);
  std::vector<int> zones = config.ensemble;
  std::vector<int> setpoint_zone;
  for (const auto& sp : spec.setpoints) {
    const int z = SetpointZone(plant_model, sp);
    setpoint_zone.push_back(z);
    if (std::find(zones.begin(), zones.end(), z) == zones.end()) zones.push_back(z);
  }
  for (int z : zones) {
    const auto it = entry.zones.find(z);
    if (it == entry.zones.end()) {
      throw Error(manifest.source + ": controllers.RNMPC_MZ.zones has no pair for zone " +
                  std::to_string(z));
    }
    set->models.push_back(LoadSrPredictor(manifest, it->second));
    c->model_names.push_back(it->second);
  }
  const auto& extra = config.constraint_pairs.empty() ? entry.constraints : config.constraint_pairs;
  for (const auto& p : extra) {
    set->models.push_back(LoadSrPredictor(manifest, p));
    c->model_names.push_back(p);
  }
  set->extra = static_cast<int>(extra.size());
  const int first_zone = setpoint_zone.empty() ? zones[0] : setpoint_zone[0];
  set->nominal =
      static_cast<int>(std::find(zones.begin(), zones.end(), first_zone) - zones.begin());
  c->schedule_nominal = NominalSchedule(spec, zones, setpoint_zone, set->nominal);
  c->ensemble = config.ensemble;
}

}  // namespace

Controller MakeController(const esp::Model& plant_model, const ScenarioSpec& spec,
                          const ControllerConfig& config, const narx::ModelsManifest* manifest,
                          const NmpcOptions& base) {
  Controller c;
  c.kind = config.kind;
  NmpcOptions options = ScenarioOptions(spec, base);
  if (manifest != nullptr) ApplyManifestControllerOptions(*manifest, &options);
  if (NeedsModels(config.kind) && manifest == nullptr) {
    throw Error(std::string(ToString(config.kind)) + " needs the models manifest (--models)");
  }
  ModelSet set;
  switch (config.kind) {
    case ControllerKind::kNmpcMm:
      if (config.oracle) {
        if (config.oracle_model == nullptr) throw Error("NMPC_MM:oracle needs the plant's model");
        set.models.push_back(
            std::make_unique<MechanisticPredictor>(*config.oracle_model, esp::SimulatorOptions(),
                                                   spec.sample_time_s, config.oracle_disturbances));
        c.model_names.push_back("mechanistic_oracle");
      } else {
        set.models.push_back(std::make_unique<MechanisticPredictor>(plant_model));
        c.model_names.push_back("mechanistic");
      }
      break;
    case ControllerKind::kNmpcSrm:
    case ControllerKind::kRnmpcSz:
      SingleZoneModels(config, *manifest, &c, &set);
      break;
    case ControllerKind::kRnmpcMz:
      MultiZoneModels(plant_model, spec, config, *manifest, &c, &set);
      break;
  }
  const int num_models = static_cast<int>(set.models.size());
  c.nmpc =
      std::make_unique<MultiModelNmpc>(plant_model, options, std::move(set.models), set.nominal);
  if (config.kind == ControllerKind::kRnmpcMz) {
    // Constraint models: the ensemble zones' pairs (first) and any extra pairs (last); the
    // scheduled zones outside the ensemble only enter the cost while they are nominal.
    std::vector<bool> constrained(num_models, true);
    for (int i = static_cast<int>(config.ensemble.size()); i < num_models - set.extra; ++i) {
      constrained[i] = false;
    }
    c.nmpc->SetConstrained(constrained);
    c.constrained = constrained;
  } else {
    c.constrained.assign(num_models, true);
  }
  return c;
}

}  // namespace srmpc::rnmpc
