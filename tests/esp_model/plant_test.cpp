// The sampled plant: input bias, disturbance steps, seeded noise, and its run of the one
// sampled-simulation loop (what the callback decides, what a failed interval does).
#include "srmpc/esp_model/plant.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "srmpc/common/error.h"
#include "srmpc/esp_model/steady_state.h"

namespace srmpc::esp {
namespace {

TEST(EspPlant, BiasAndDisturbanceStepsActFromTheirSample) {
  const Model model;
  PlantOptions o;
  o.bias_steps = {{3, -1.5, 0.0}, {5, 0.0, -0.02}};
  o.disturbance_steps = {{4, 0.5e5, 0.0}, {6, 0.0, -0.2e5}};
  const Inputs u{45, 0.3};
  Plant plant(model, o, u);
  EXPECT_NEAR(plant.initial_outputs().H_m, SolveSteadyState(model, u).y.H_m, 1e-12);
  for (int k = 0; k < 8; ++k) {
    EXPECT_DOUBLE_EQ(plant.Applied(u, k).f_Hz, 45 - (k >= 3 ? 1.5 : 0));
    EXPECT_DOUBLE_EQ(plant.Applied(u, k).zc, 0.3 - (k >= 5 ? 0.02 : 0));
    EXPECT_DOUBLE_EQ(plant.DisturbancesAt(k).pm_Pa, kNominalPm + (k >= 4 ? 0.5e5 : 0));
    EXPECT_DOUBLE_EQ(plant.DisturbancesAt(k).pr_Pa, kNominalPr - (k >= 6 ? 0.2e5 : 0));
  }
  // The run holds Applied(u, k) and DisturbancesAt(k) over [t_k, t_k + Ts): an independent
  // Advance over the same intervals gives the same outputs, sample by sample.
  std::vector<PlantMeasurement> seen;
  const SampledRunSummary r = plant.Run(9, [&](const PlantMeasurement& m) {
    seen.push_back(m);
    return u;
  });
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.samples, 9);
  ASSERT_EQ(seen.size(), 9u);
  Simulator check(model);
  State x = plant.initial_state();
  for (int k = 0; k < 9; ++k) {
    EXPECT_EQ(seen[k].k, k);
    if (k > 0) {
      ASSERT_TRUE(check.Advance(plant.Applied(u, k - 1), plant.DisturbancesAt(k - 1), 30.0, &x));
    }
    EXPECT_EQ(seen[k].true_outputs.q_m_m3s, x[2]) << k;
    // noise-free: measured equals true, and H is the pump curve at the applied frequency
    EXPECT_EQ(seen[k].measured.H_m, seen[k].true_outputs.H_m);
    const double f = k == 0 ? u.f_Hz : plant.Applied(u, k - 1).f_Hz;
    EXPECT_DOUBLE_EQ(seen[k].true_outputs.H_m, model.Head(f, x[2])) << k;
  }
}

// The controller's input is what the next interval holds: a run that steps the command at
// sample 2 moves the outputs from sample 3 on, not before.
TEST(EspPlant, TheDecidedInputActsOverTheFollowingInterval) {
  const Model model;
  const Inputs u0{45, 0.3}, u1{50, 0.4};
  Plant plant(model, PlantOptions(), u0);
  std::vector<Outputs> y;
  ASSERT_TRUE(plant
                  .Run(5,
                       [&](const PlantMeasurement& m) {
                         y.push_back(m.true_outputs);
                         return m.k >= 2 ? u1 : u0;
                       })
                  .ok);
  ASSERT_EQ(y.size(), 5u);
  for (int k = 1; k <= 2; ++k) EXPECT_NEAR(y[k].H_m, y[0].H_m, 1e-6 * y[0].H_m) << k;
  EXPECT_GT(std::abs(y[3].H_m - y[0].H_m), 1.0);
}

// An interval that fails to integrate in the middle of a run: by default the plant keeps the
// state that interval started from and goes on; with continue_after_failure = false it stops.
TEST(EspPlant, AFailedIntervalIsReportedAndTheRunGoesOnOrStopsAsAsked) {
  const Model model;
  const Inputs u0{45, 0.3}, jump{60, 1.0};
  PlantOptions o;
  // A 30 s interval at the steady state takes CVODES a few BDF steps, the transient after a jump
  // from 45 Hz, Zc 0.3 to 60 Hz, Zc 1 far more than 10.
  o.simulator.max_steps = 10;
  for (bool go_on : {true, false}) {
    o.continue_after_failure = go_on;
    Plant plant(model, o, u0);
    std::vector<PlantMeasurement> seen;
    const SampledRunSummary r = plant.Run(6, [&](const PlantMeasurement& m) {
      seen.push_back(m);
      return m.k == 2 ? jump : u0;
    });
    EXPECT_FALSE(r.ok);
    EXPECT_EQ(r.failed_sample, 3);
    EXPECT_EQ(r.failed_intervals, 1);
    EXPECT_FALSE(r.failed_step.IsSolutionUsable());
    EXPECT_EQ(r.samples, go_on ? 6 : 3);
    ASSERT_EQ(static_cast<int>(seen.size()), r.samples);
    if (!go_on) continue;
    // Sample 3 is the kept (steady) state evaluated with the jump's input; the run then goes on
    // from that state at u0 and stays there.
    EXPECT_EQ(seen[3].true_outputs.q_m_m3s, plant.initial_state()[2]);
    EXPECT_DOUBLE_EQ(seen[3].true_outputs.H_m, model.Head(jump.f_Hz, plant.initial_state()[2]));
    EXPECT_NEAR(seen[5].true_outputs.H_m, plant.initial_outputs().H_m,
                1e-6 * plant.initial_outputs().H_m);
  }
}

// Run starts from the steady start with the noise at its seed every time; sample 0 is exact.
TEST(EspPlant, RunsAreReproducibleAndTheStartIsNoiseFree) {
  const Model model;
  PlantOptions o;
  o.noise_sigma_H_m = 0.3;
  o.noise_sigma_qc_m3h = 0.02;
  o.noise_seed = 9;
  Plant plant(model, o, {45, 0.3});
  const auto run = [&] {
    std::vector<PlantMeasurement> seen;
    plant.Run(4, [&](const PlantMeasurement& m) {
      seen.push_back(m);
      return Inputs{45, 0.3};
    });
    return seen;
  };
  const std::vector<PlantMeasurement> a = run(), b = run();
  ASSERT_EQ(a.size(), 4u);
  ASSERT_EQ(b.size(), 4u);
  EXPECT_EQ(a[0].measured.H_m, a[0].true_outputs.H_m);
  EXPECT_EQ(a[0].measured.qc_m3h, a[0].true_outputs.qc_m3h);
  // the noise of sample k >= 1 is the k-th pair of draws of MeasurementNoise at that seed
  MeasurementNoise noise(0.3, 0.02, 9);
  for (int k = 1; k < 4; ++k) {
    Outputs y = a[k].true_outputs;
    noise.Apply(&y);
    EXPECT_NE(a[k].measured.H_m, a[k].true_outputs.H_m) << k;
    EXPECT_EQ(a[k].measured.H_m, y.H_m) << k;
    EXPECT_EQ(a[k].measured.qc_m3h, y.qc_m3h) << k;
    EXPECT_EQ(b[k].measured.H_m, a[k].measured.H_m) << k;
    EXPECT_EQ(b[k].measured.qc_m3h, a[k].measured.qc_m3h) << k;
  }
}

TEST(EspPlant, NoiseIsSeededAndHasTheRequestedSpread) {
  MeasurementNoise a(0.3, 0.02, 42), b(0.3, 0.02, 42), c(0.3, 0.02, 43);
  double sum = 0, sum2 = 0, sumq2 = 0;
  const int n = 20000;
  bool differs = false;
  for (int i = 0; i < n; ++i) {
    Outputs ya, yb, yc;
    a.Apply(&ya);
    b.Apply(&yb);
    c.Apply(&yc);
    EXPECT_EQ(ya.H_m, yb.H_m);
    differs |= ya.H_m != yc.H_m;
    sum += ya.H_m;
    sum2 += ya.H_m * ya.H_m;
    sumq2 += ya.qc_m3h * ya.qc_m3h;
  }
  EXPECT_TRUE(differs);
  EXPECT_NEAR(sum / n, 0.0, 4 * 0.3 / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.3, 0.3 * 0.03);
  EXPECT_NEAR(std::sqrt(sumq2 / n), 0.02, 0.02 * 0.03);
}

TEST(EspPlant, InvalidOptionsAndStartsAreRejected) {
  const Model model;
  PlantOptions o;
  o.noise_sigma_H_m = -1;
  EXPECT_THROW(Plant(model, o, {40, 0.3}), srmpc::Error);
  EXPECT_THROW(Plant(model, PlantOptions(), {2.0, 0.3}), srmpc::Error);  // no steady state
}

}  // namespace
}  // namespace srmpc::esp
