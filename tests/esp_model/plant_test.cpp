// The sampled plant: input bias, disturbance steps and seeded noise.
#include "srmpc/esp_model/plant.h"

#include <cmath>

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
  EXPECT_NEAR(plant.outputs().H_m, SolveSteadyState(model, u).y.H_m, 1e-12);
  for (int k = 0; k < 8; ++k) {
    const PlantSample s = plant.Step(u);
    EXPECT_EQ(s.k, k);
    EXPECT_DOUBLE_EQ(s.applied.f_Hz, 45 - (k >= 3 ? 1.5 : 0));
    EXPECT_DOUBLE_EQ(s.applied.zc, 0.3 - (k >= 5 ? 0.02 : 0));
    EXPECT_DOUBLE_EQ(s.disturbances.pm_Pa, kNominalPm + (k >= 4 ? 0.5e5 : 0));
    EXPECT_DOUBLE_EQ(s.disturbances.pr_Pa, kNominalPr - (k >= 6 ? 0.2e5 : 0));
    EXPECT_TRUE(s.integration.IsSolutionUsable());
    // noise-free: measured equals true, and H is the pump curve at the applied frequency
    EXPECT_EQ(s.measured.H_m, s.true_outputs.H_m);
    EXPECT_DOUBLE_EQ(s.true_outputs.H_m, model.Head(s.applied.f_Hz, plant.state()[2]));
  }
  EXPECT_EQ(plant.k(), 8);
  EXPECT_EQ(plant.time_s(), 240.0);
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
