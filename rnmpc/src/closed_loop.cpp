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
  st.y_true = {plant.outputs().H_m, plant.outputs().qc_m3h};
  st.y_meas = st.y_true;
  controller->Reset(u0, st.y_meas);
  st.applied_prev = st.commanded_prev = u0;
  const SetpointChange* current = nullptr;

  ClosedLoopResult result;
  result.records.reserve(spec.samples);
  for (int p = 0; p < controller->num_models(); ++p) {
    if (!controller->constrained(p)) continue;
    st.traced.push_back(p);
    result.trace_models.push_back(controller->model_name(p));
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  st.next_H.assign(st.traced.size(), nan);
  st.next_qc.assign(st.traced.size(), nan);
  for (int k = 0; k < spec.samples; ++k) {
    const SetpointChange& sp = spec.SetpointAt(k);
    if (&sp != current) {
      current = &sp;
      if (cb.schedule_nominal) controller->SetNominal(cb.schedule_nominal(sp));
    }
    const Eigen::Vector2d r(sp.H_m, sp.qc_m3h);
    SqpSummary summary;
    const esp::Inputs u = controller->Step(st.applied_prev, st.y_meas, r, &summary);
    result.records.push_back(MakeRecord(k, spec, r, u, summary, plant, envelope, *controller, st));
    for (size_t i = 0; i < st.traced.size(); ++i) {
      const Eigen::Vector2d y_next = controller->constraint_next(st.traced[i]);
      st.next_H[i] = y_next[0];
      st.next_qc[i] = y_next[1];
    }
    if (cb.on_sample) cb.on_sample(result.records.back());

    const esp::PlantSample s = plant.Step(u);
    st.applied_prev = s.applied;
    st.commanded_prev = u;
    st.y_true = {s.true_outputs.H_m, s.true_outputs.qc_m3h};
    st.y_meas = {s.measured.H_m, s.measured.qc_m3h};
  }
  result.metrics = ComputeMetrics(spec, result.records);
  return result;
}

}  // namespace srmpc::rnmpc
