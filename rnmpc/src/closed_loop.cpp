#include "srmpc/rnmpc/closed_loop.h"

#include <limits>
#include <vector>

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

namespace {

esp::PlantOptions PlantOptionsFor(const ScenarioSpec& spec, const PlantSetup& setup) {
  esp::PlantOptions po;
  po.sample_time_s = spec.sample_time_s;
  po.nominal = setup.disturbances;
  po.disturbance_steps = spec.disturbance_steps;
  po.bias_steps = spec.bias_steps;
  po.noise_sigma_H_m = spec.noise_sigma_H_m;
  po.noise_sigma_qc_m3h = spec.noise_sigma_qc_m3h;
  po.noise_seed = spec.noise_seed;
  return po;
}

// What the loop carries from one sample to the next.
struct LoopState {
  Eigen::Vector2d y_true, y_meas;  // plant outputs at t_k, without and with noise
  esp::Inputs applied_prev, commanded_prev;
  std::vector<int> traced;              // the constraint models, whose predictions records keep
  std::vector<double> next_H, next_qc;  // their one-step predictions made at the last sample
};

// The record of sample k (before the plant moves), given the controller's move u.
SampleRecord MakeRecord(int k, const ScenarioSpec& spec, const Eigen::Vector2d& r,
                        const esp::Inputs& u, const SqpSummary& summary, const esp::Plant& plant,
                        const esp::Envelope& envelope, const MultiModelNmpc& controller,
                        const LoopState& st) {
  SampleRecord rec;
  rec.k = k;
  rec.t_s = k * spec.sample_time_s;
  rec.setpoint[0] = r[0];
  rec.setpoint[1] = r[1];
  rec.commanded = u;
  rec.applied = plant.Applied(u, k);
  rec.y_plant[0] = st.y_true[0];
  rec.y_plant[1] = st.y_true[1];
  rec.y_measured[0] = st.y_meas[0];
  rec.y_measured[1] = st.y_meas[1];
  rec.y_nominal[0] = controller.nominal_one_step()[0];
  rec.y_nominal[1] = controller.nominal_one_step()[1];
  rec.band_lower_m = envelope.BandLower(st.y_true[1]);
  rec.band_upper_m = envelope.BandUpper(st.y_true[1]);
  rec.margin_m = envelope.BandMargin(st.y_true[1], st.y_true[0]);
  rec.solve_time_ms = summary.time_ms;
  rec.sqp_iterations = summary.iterations;
  rec.qp_iterations = summary.qp_iterations;
  rec.status = ToString(summary.status);
  rec.fallback = summary.fallback;
  rec.stage_cost = controller.StageCost(
      st.y_true, r, {u.f_Hz - st.commanded_prev.f_Hz, u.zc - st.commanded_prev.zc});
  rec.trace_H_m = st.next_H;
  rec.trace_qc_m3h = st.next_qc;
  return rec;
}

// The controller's constraint models, whose one-step predictions the records keep, in the order
// of the records' traces.
void InitTraces(const MultiModelNmpc& controller, LoopState* st, ClosedLoopResult* result) {
  for (int p = 0; p < controller.num_models(); ++p) {
    if (!controller.constrained(p)) continue;
    st->traced.push_back(p);
    result->trace_models.push_back(controller.model_name(p));
  }
  // No prediction was made before sample 0.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  st->next_H.assign(st->traced.size(), nan);
  st->next_qc.assign(st->traced.size(), nan);
}

// What the closed loop needs at every sample besides the measurement.
struct LoopContext {
  const ScenarioSpec& spec;
  const ClosedLoopCallbacks& cb;
  const esp::Plant& plant;
  const esp::Envelope& envelope;
  MultiModelNmpc* controller;
  ClosedLoopResult* result;
};

// Sample k of the loop: the controller decides u from the measurement (after a change of
// set-point, RNMPC_MZ first picks its nominal model), the record of sample k is kept, and u is
// what the plant gets over [t_k, t_{k+1}).
esp::Inputs ControlSample(const esp::PlantMeasurement& m, const LoopContext& c,
                          const SetpointChange** current, LoopState* st) {
  const int k = m.k;
  st->y_true = {m.true_outputs.H_m, m.true_outputs.qc_m3h};
  st->y_meas = {m.measured.H_m, m.measured.qc_m3h};
  const SetpointChange& sp = c.spec.SetpointAt(k);
  if (&sp != *current) {
    *current = &sp;
    if (c.cb.schedule_nominal) c.controller->SetNominal(c.cb.schedule_nominal(sp));
  }
  const Eigen::Vector2d r(sp.H_m, sp.qc_m3h);
  SqpSummary summary;
  const esp::Inputs u = c.controller->Step(st->applied_prev, st->y_meas, r, &summary);
  if (c.cb.on_step) c.cb.on_step(k, *c.controller);
  c.result->records.push_back(
      MakeRecord(k, c.spec, r, u, summary, c.plant, c.envelope, *c.controller, *st));
  for (size_t i = 0; i < st->traced.size(); ++i) {
    const Eigen::Vector2d y_next = c.controller->constraint_next(st->traced[i]);
    st->next_H[i] = y_next[0];
    st->next_qc[i] = y_next[1];
  }
  if (c.cb.on_sample) c.cb.on_sample(c.result->records.back());
  st->applied_prev = c.plant.Applied(u, k);
  st->commanded_prev = u;
  return u;
}

}  // namespace

ClosedLoopResult RunClosedLoop(const esp::Model& plant_model, const ScenarioSpec& spec,
                               MultiModelNmpc* controller, const ClosedLoopCallbacks& cb,
                               const PlantSetup& setup) {
  std::string error;
  if (!spec.IsValid(&error)) throw Error(error);
  const esp::Inputs u0 = InitialInputs(plant_model, spec);
  esp::Plant plant(plant_model, PlantOptionsFor(spec, setup), u0);
  const esp::Envelope envelope(setup.envelope_model ? *setup.envelope_model : plant_model,
                               spec.envelope);

  LoopState st;
  const esp::Outputs& y0 = plant.initial_outputs();
  controller->Reset(u0, {y0.H_m, y0.qc_m3h});
  st.applied_prev = st.commanded_prev = u0;
  ClosedLoopResult result;
  result.records.reserve(spec.samples);
  InitTraces(*controller, &st, &result);
  const LoopContext context{spec, cb, plant, envelope, controller, &result};
  const SetpointChange* current = nullptr;
  // The plant runs the one sampled-simulation loop; it keeps going past an interval that fails
  // to integrate (PlantOptions::continue_after_failure), which plant_run reports.
  result.plant_run = plant.Run(spec.samples, [&](const esp::PlantMeasurement& m) {
    return ControlSample(m, context, &current, &st);
  });
  result.metrics = ComputeMetrics(spec, result.records);
  return result;
}

}  // namespace srmpc::rnmpc
