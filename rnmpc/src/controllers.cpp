#include "srmpc/rnmpc/controllers.h"

#include <algorithm>
#include <set>

#include "srmpc/common/error.h"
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
  if (!inv.ok()) {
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
    if (!NeedsModels(c.kind)) throw Error("'" + spec + "': NMPC_MM reads no manifest entry");
  }
  return c;
}

Controller MakeController(const esp::Model& plant_model, const ScenarioSpec& spec,
                          const ControllerConfig& config, const narx::ModelsManifest* manifest,
                          const NmpcOptions& base) {
  Controller c;
  c.kind = config.kind;
  NmpcOptions options = base;
  options.tuning = spec.tuning;
  options.envelope = spec.envelope;
  options.envelope_backoff_m = spec.envelope_backoff_m;
  options.constraint_correction = spec.constraint_correction;
  options.y_scale = Eigen::Vector2d(spec.tuning.y_scale[0], spec.tuning.y_scale[1]);
  options.u_scale = Eigen::Vector2d(spec.tuning.u_scale[0], spec.tuning.u_scale[1]);
  std::vector<std::unique_ptr<Predictor>> models;
  int nominal = 0;
  int mz_extra = 0;  // RNMPC_MZ: extra constraint pairs, the last models
  if (NeedsModels(config.kind) && manifest == nullptr) {
    throw Error(std::string(ToString(config.kind)) + " needs the models manifest (--models)");
  }

  switch (config.kind) {
    case ControllerKind::kNmpcMm:
      models.push_back(std::make_unique<MechanisticPredictor>(plant_model));
      c.model_names.push_back("mechanistic");
      break;

    case ControllerKind::kNmpcSrm:
    case ControllerKind::kRnmpcSz: {
      const std::string entry_name = config.entry.empty() ? ToString(config.kind) : config.entry;
      const narx::ManifestController& entry = ManifestEntry(*manifest, entry_name);
      const std::string nominal_pair =
          config.nominal_pair.empty() ? entry.nominal : config.nominal_pair;
      if (nominal_pair.empty()) {
        throw Error(manifest->source + ": controllers." + entry_name + ".nominal is empty");
      }
      std::vector<std::string> pairs = {nominal_pair};
      const auto& extra =
          config.constraint_pairs.empty() ? entry.constraints : config.constraint_pairs;
      for (const auto& p : extra) {
        if (std::find(pairs.begin(), pairs.end(), p) == pairs.end()) pairs.push_back(p);
      }
      if (config.kind == ControllerKind::kNmpcSrm) pairs.resize(1);  // its own pair only
      for (const auto& p : pairs) {
        models.push_back(LoadSrPredictor(*manifest, p));
        c.model_names.push_back(p);
      }
      break;
    }

    case ControllerKind::kRnmpcMz: {
      const narx::ManifestController& entry =
          ManifestEntry(*manifest, config.entry.empty() ? "RNMPC_MZ" : config.entry);
      if (config.ensemble.empty()) throw Error("RNMPC_MZ: the ensemble has no zone");
      std::set<int> seen;
      for (int z : config.ensemble) {
        if (z < 1 || z > 4)
          throw Error("RNMPC_MZ: ensemble zone " + std::to_string(z) + " is not 1..4");
        if (!seen.insert(z).second)
          throw Error("RNMPC_MZ: zone " + std::to_string(z) + " is listed twice");
      }
      // The models: the ensemble zones, then any zone a set-point schedules as nominal that is
      // not in the ensemble (needed for the cost).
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
          throw Error(manifest->source + ": controllers.RNMPC_MZ.zones has no pair for zone " +
                      std::to_string(z));
        }
        models.push_back(LoadSrPredictor(*manifest, it->second));
        c.model_names.push_back(it->second);
      }
      // Extra constraint pairs: the caller's, else the entry's "constraints" (none in the
      // shipped RNMPC_MZ entry; RNMPC_SEL_MZ lists the pairs ensemble select chose).
      const auto& extra =
          config.constraint_pairs.empty() ? entry.constraints : config.constraint_pairs;
      for (const auto& p : extra) {
        models.push_back(LoadSrPredictor(*manifest, p));
        c.model_names.push_back(p);
      }
      mz_extra = static_cast<int>(extra.size());
      const int first_zone = setpoint_zone.empty() ? zones[0] : setpoint_zone[0];
      nominal = static_cast<int>(std::find(zones.begin(), zones.end(), first_zone) - zones.begin());
      // Scheduling looks the set-point up by its first sample (every zone was solved above, so
      // the closed loop itself cannot fail here); an unknown change keeps the first nominal.
      std::vector<std::pair<int, int>> k_to_model;
      for (size_t i = 0; i < spec.setpoints.size(); ++i) {
        const int index = static_cast<int>(std::find(zones.begin(), zones.end(), setpoint_zone[i]) -
                                           zones.begin());
        k_to_model.emplace_back(spec.setpoints[i].k, index);
      }
      c.schedule_nominal = [k_to_model, nominal](const SetpointChange& sp) {
        for (const auto& [k, index] : k_to_model) {
          if (k == sp.k) return index;
        }
        return nominal;
      };
      c.ensemble = config.ensemble;
      break;
    }
  }
  const int num_models = static_cast<int>(models.size());
  c.nmpc = std::make_unique<MultiModelNmpc>(plant_model, options, std::move(models), nominal);
  if (config.kind == ControllerKind::kRnmpcMz) {
    // Constraint models: the ensemble zones' pairs (first) and any extra pairs (last); the
    // scheduled zones outside the ensemble only enter the cost while they are nominal.
    std::vector<bool> constrained(num_models, true);
    for (int i = static_cast<int>(config.ensemble.size()); i < num_models - mz_extra; ++i) {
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
