// The four controllers of docs/scenarios.md, assembled from their models:
//   NMPC_MM   the mechanistic model of docs/plant.md as predictor and constraint model;
//   NMPC_SRM  one SR pair (the manifest's NMPC_SRM nominal) as predictor and constraint model;
//   RNMPC_SZ  the nominal single-zone pair plus structurally different single-zone pairs, every
//             one of them constrained (the manifest's RNMPC_SZ constraints);
//   RNMPC_MZ  the zone pair of the active set-point as nominal (re-scheduled at every set-point
//             change by the zone that holds the set-point's steady-state inputs), the pairs of
//             the ensemble zones as constraint models. A scheduled zone outside the ensemble
//             enters the cost only (while nominal) and is not constrained.
// The model pairs come from the models manifest (narx/manifest.h, models/manifest.json).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "srmpc/esp_model/model.h"
#include "srmpc/narx/manifest.h"
#include "srmpc/rnmpc/nmpc.h"
#include "srmpc/rnmpc/scenario.h"

namespace srmpc::rnmpc {

enum class ControllerKind { kNmpcMm, kNmpcSrm, kRnmpcSz, kRnmpcMz };

const char* ToString(ControllerKind kind);  // "NMPC_MM", "NMPC_SRM", "RNMPC_SZ", "RNMPC_MZ"
// Throws srmpc::Error naming the accepted names.
ControllerKind ParseControllerKind(const std::string& name);
// True for the controllers that need SR models (a manifest).
bool NeedsModels(ControllerKind kind);

struct ControllerConfig {
  ControllerKind kind = ControllerKind::kNmpcMm;
  // RNMPC_MZ: the zones whose pairs are constraint models (ignored by the other controllers).
  std::vector<int> ensemble = {1, 2, 3, 4};
  // NMPC_SRM / RNMPC_SZ: replace the manifest's nominal pair (srmpc select-nominal uses it).
  std::string nominal_pair;
  // NMPC_SRM / RNMPC_SZ: replace the manifest's constraint pairs (the nominal is always one).
  // RNMPC_MZ: extra constraint pairs appended to the ensemble zones' pairs (larger ensembles);
  // empty: the manifest entry's "constraints", if any.
  std::vector<std::string> constraint_pairs;
  // The manifest's controllers entry the SR controllers read; empty: the kind's own name. Lets
  // one manifest hold several variants of a controller, e.g. "RNMPC_SEL" (the constraint
  // ensemble `srmpc ensemble select --fronts` writes) run with RNMPC_SZ's machinery.
  std::string entry;
  // NMPC_MM only ("NMPC_MM:oracle"): the mechanistic model the predictor runs is the plant's
  // own (its perturbed parameters and base disturbances, not its unmeasured steps), set by the
  // caller in `oracle_model` / `oracle_disturbances`; the floor no identified model can beat.
  bool oracle = false;
  const esp::Model* oracle_model = nullptr;
  esp::Disturbances oracle_disturbances;
};

// "KIND" or "KIND:ENTRY" (a --controller / --controllers item): the kind, and for an SR
// controller the manifest entry to read (ControllerConfig::entry), e.g. "RNMPC_SZ:RNMPC_SEL";
// "NMPC_MM:oracle" is the mechanistic controller on the true plant (ControllerConfig::oracle).
// Throws srmpc::Error for an unknown kind, an empty entry, or another entry for NMPC_MM.
ControllerConfig ParseControllerSpec(const std::string& spec);

struct Controller {
  ControllerKind kind = ControllerKind::kNmpcMm;
  std::unique_ptr<MultiModelNmpc> nmpc;
  // RNMPC_MZ: the model index to make nominal at a set-point change; empty otherwise.
  std::function<int(const SetpointChange&)> schedule_nominal;
  std::vector<std::string> model_names;  // one per model of the controller, in order
  std::vector<bool> constrained;         // per model: a constraint model (else cost only)
  std::vector<int> ensemble;             // RNMPC_MZ's constraint zones (empty otherwise)
};

// Builds the controller for `spec`: its tuning (with the cost scaling y_scale / u_scale, the
// same for every controller), envelope, constraint form and envelope back-off go into
// NmpcOptions; `base` gives every other option, e.g. the solver. No controller has settings of
// its own. `manifest` may be null for NMPC_MM.
// Throws srmpc::Error for a missing manifest, unknown pairs or zones, or models that do not load.
// Applies a manifest's "controller_options" (narx::ModelsManifest::controller_options) to
// `options`: {"offset_filter": "paper"|"kalman", "kalman": {"sigma_v": [H, qc], "sigma_w":
// [H, qc]}, "backoff_m": {...} (backoff.h), "calibration": {...} (provenance, not read)}. Every
// key is optional; unknown keys and bad values are errors naming the manifest and the key.
void ApplyManifestControllerOptions(const narx::ModelsManifest& manifest, NmpcOptions* options);

Controller MakeController(const esp::Model& plant_model, const ScenarioSpec& spec,
                          const ControllerConfig& config, const narx::ModelsManifest* manifest,
                          const NmpcOptions& base = NmpcOptions());

}  // namespace srmpc::rnmpc
