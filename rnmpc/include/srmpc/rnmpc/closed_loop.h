// The closed-loop experiment: the sampled plant (with the scenario's disturbances, input bias
// and noise) under a MultiModelNmpc, recorded sample by sample.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "srmpc/esp_model/model.h"
#include "srmpc/esp_model/sampled.h"
#include "srmpc/rnmpc/metrics.h"
#include "srmpc/rnmpc/nmpc.h"
#include "srmpc/rnmpc/scenario.h"

namespace srmpc::rnmpc {

struct ClosedLoopResult {
  std::vector<SampleRecord> records;
  // Names of the controller's constraint models, in the order of the records' traces.
  std::vector<std::string> trace_models;
  RunMetrics metrics;
  // The plant's run of the sampled-simulation loop: an interval that failed to integrate kept
  // the state it started from and the loop went on (failed_intervals, failed_sample say which).
  esp::SampledRunSummary plant_run;
};

struct ClosedLoopCallbacks {
  // Called at each set-point change (and at k = 0) to pick the nominal model (RNMPC_MZ's
  // scheduling); empty keeps the nominal fixed.
  std::function<int(const SetpointChange&)> schedule_nominal;
  // Called after each sample, e.g. for a progress line.
  std::function<void(const SampleRecord&)> on_sample;
  // Called right after the controller's Step at sample k, while its problem still holds that
  // Step's predictions (calibration reads the predicted margins over the horizon).
  std::function<void(int k, const MultiModelNmpc& controller)> on_step;
};

// How the plant of a run differs from the model the controller was built on (robustness
// campaigns, docs/robustness.md). The defaults give the plain scenario run.
struct PlantSetup {
  // The model whose envelope band the violations and margins are measured on (the band the
  // controllers enforce); null: the plant model itself.
  const esp::Model* envelope_model = nullptr;
  // The plant's disturbances before any step (the perturbed p_m, p_r); default: nominal.
  esp::Disturbances disturbances;
};

// Runs `spec` with `controller` on the plant model. The plant starts at the steady state of
// spec.initial_inputs, or of the inputs that hold the first set-point. Throws srmpc::Error only
// for a start that does not exist; the loop itself never throws.
ClosedLoopResult RunClosedLoop(const esp::Model& plant_model, const ScenarioSpec& spec,
                               MultiModelNmpc* controller,
                               const ClosedLoopCallbacks& callbacks = {},
                               const PlantSetup& setup = {});

// The plant's initial inputs for a scenario (see RunClosedLoop).
esp::Inputs InitialInputs(const esp::Model& plant_model, const ScenarioSpec& spec);

}  // namespace srmpc::rnmpc
