#include "srmpc/rnmpc/closed_loop.h"

#include <limits>

#include "srmpc/common/error.h"
#include "srmpc/esp_model/plant.h"
#include "srmpc/esp_model/steady_state.h"

namespace srmpc::rnmpc {

esp::Inputs InitialInputs(const esp::Model& plant_model, const ScenarioSpec& spec) {
  if (spec.initial_inputs) return *spec.initial_inputs;
  const auto& sp = spec.setpoints.front();
  const auto inv = esp::SolveInverse(plant_model, sp.H_m, sp.qc_m3h);
  if (!inv.IsSolutionUsable())
    throw Error("scenario '" + spec.id + "': first set-point: " + inv.message);
  return inv.u;
}

ClosedLoopResult RunClosedLoop(const esp::Model& plant_model, const ScenarioSpec& spec,
                               MultiModelNmpc* controller, const ClosedLoopCallbacks& cb,
                               const PlantSetup& setup) {
  std::string error;
  if (!spec.IsValid(&error)) throw Error(error);
  esp::PlantOptions po;
  po.sample_time_s = spec.sample_time_s;
  po.nominal = setup.disturbances;
  po.disturbance_steps = spec.disturbance_steps;
  po.bias_steps = spec.bias_steps;
  po.noise_sigma_H_m = spec.noise_sigma_H_m;
  po.noise_sigma_qc_m3h = spec.noise_sigma_qc_m3h;
  po.noise_seed = spec.noise_seed;
  const esp::Inputs u0 = InitialInputs(plant_model, spec);
  esp::Plant plant(plant_model, po, u0);
  const esp::Envelope envelope(setup.envelope_model ? *setup.envelope_model : plant_model,
                               spec.envelope);

  Eigen::Vector2d y_true(plant.outputs().H_m, plant.outputs().qc_m3h);
  Eigen::Vector2d y_meas = y_true;
  controller->Reset(u0, y_meas);
  esp::Inputs applied_prev = u0, commanded_prev = u0;
  const SetpointChange* current = nullptr;

  ClosedLoopResult result;
  result.records.reserve(spec.samples);
  std::vector<int> traced;  // the constraint models, whose predictions the records keep
  for (int p = 0; p < controller->num_models(); ++p) {
    if (!controller->constrained(p)) continue;
    traced.push_back(p);
    result.trace_models.push_back(controller->model_name(p));
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> next_H(traced.size(), nan), next_qc(traced.size(), nan);
  for (int k = 0; k < spec.samples; ++k) {
    const SetpointChange& sp = spec.SetpointAt(k);
    if (&sp != current) {
      current = &sp;
      if (cb.schedule_nominal) controller->SetNominal(cb.schedule_nominal(sp));
    }
    const Eigen::Vector2d r(sp.H_m, sp.qc_m3h);
    SqpSummary summary;
    const esp::Inputs u = controller->Step(applied_prev, y_meas, r, &summary);

    SampleRecord rec;
    rec.k = k;
    rec.t_s = k * spec.sample_time_s;
    rec.setpoint[0] = r[0];
    rec.setpoint[1] = r[1];
    rec.commanded = u;
    rec.applied = plant.Applied(u, k);
    rec.y_plant[0] = y_true[0];
    rec.y_plant[1] = y_true[1];
    rec.y_measured[0] = y_meas[0];
    rec.y_measured[1] = y_meas[1];
    rec.y_nominal[0] = controller->nominal_one_step()[0];
    rec.y_nominal[1] = controller->nominal_one_step()[1];
    rec.band_lower_m = envelope.BandLower(y_true[1]);
    rec.band_upper_m = envelope.BandUpper(y_true[1]);
    rec.margin_m = envelope.BandMargin(y_true[1], y_true[0]);
    rec.solve_time_ms = summary.time_ms;
    rec.sqp_iterations = summary.iterations;
    rec.qp_iterations = summary.qp_iterations;
    rec.status = ToString(summary.status);
    rec.fallback = summary.fallback;
    rec.stage_cost =
        controller->StageCost(y_true, r, {u.f_Hz - commanded_prev.f_Hz, u.zc - commanded_prev.zc});
    rec.trace_H_m = next_H;
    rec.trace_qc_m3h = next_qc;
    for (size_t i = 0; i < traced.size(); ++i) {
      const Eigen::Vector2d y_next = controller->constraint_next(traced[i]);
      next_H[i] = y_next[0];
      next_qc[i] = y_next[1];
    }
    result.records.push_back(rec);
    if (cb.on_sample) cb.on_sample(rec);

    const esp::PlantSample s = plant.Step(u);
    applied_prev = s.applied;
    commanded_prev = u;
    y_true = {s.true_outputs.H_m, s.true_outputs.qc_m3h};
    y_meas = {s.measured.H_m, s.measured.qc_m3h};
  }
  result.metrics = ComputeMetrics(spec, result.records);
  return result;
}

}  // namespace srmpc::rnmpc
