// The mechanistic predictor's horizon derivatives against finite differences of its own
// predictions, and its consistency with the plant simulator.
#include "srmpc/rnmpc/mechanistic_predictor.h"

#include <gtest/gtest.h>

#include "srmpc/esp_model/plant.h"
#include "srmpc/esp_model/steady_state.h"

namespace srmpc::rnmpc {
namespace {

Eigen::MatrixXd Ramp(int np, esp::Inputs u0) {
  Eigen::MatrixXd U(np, 2);
  for (int j = 0; j < np; ++j) {
    U(j, 0) = u0.f_Hz + 0.8 * std::min(j, 4);
    U(j, 1) = u0.zc + 0.02 * std::min(j, 3);
  }
  return U;
}

TEST(RnmpcMechanisticPredictor, HorizonDerivativesMatchFiniteDifferences) {
  const esp::Model model;
  esp::SimulatorOptions o;
  o.rtol = 1e-11;
  o.atol = {1e-11, 1e-6, 1e-15};
  MechanisticPredictor p(model, o);
  const esp::Inputs u0{40, 0.3};
  p.Reset(u0, {});
  const int np = 6;
  const Eigen::MatrixXd U = Ramp(np, u0);
  Prediction pred;
  ASSERT_TRUE(p.Predict(U, &pred));
  ASSERT_EQ(pred.dYdU.rows(), 2 * np);
  const double h[2] = {1e-4, 1e-6};
  for (int i = 0; i < np; ++i) {
    for (int c = 0; c < 2; ++c) {
      Eigen::MatrixXd Up = U, Um = U;
      Up(i, c) += h[c];
      Um(i, c) -= h[c];
      Prediction pp, pm;
      ASSERT_TRUE(p.Predict(Up, &pp));
      ASSERT_TRUE(p.Predict(Um, &pm));
      for (int j = 0; j < np; ++j) {
        for (int r = 0; r < 2; ++r) {
          const double fd = (pp.Y(j, r) - pm.Y(j, r)) / (2 * h[c]);
          const double an = pred.dYdU(2 * j + r, 2 * i + c);
          if (i > j) {
            EXPECT_EQ(an, 0.0);
            EXPECT_NEAR(fd, 0.0, 1e-9);
          } else {
            EXPECT_NEAR(an, fd, 1e-4 * std::abs(fd) + 1e-6)
                << "dy" << r << "(" << j << ")/du" << c << "(" << i << ")";
          }
        }
      }
    }
  }
}

TEST(RnmpcMechanisticPredictor, TracksTheNominalPlant) {
  // Without disturbances the internal model is the plant: its one-step predictions equal the
  // plant's outputs and its horizon prediction equals the plant run open loop.
  const esp::Model model;
  const esp::Inputs u0{35, 0.25};
  esp::Plant plant(model, esp::PlantOptions(), u0);
  MechanisticPredictor p(model);
  p.Reset(u0, {});
  esp::Inputs u = u0;
  for (int k = 0; k < 5; ++k) {
    u.f_Hz += 0.7;
    const auto s = plant.Step(u);
    const Eigen::Vector2d y_model = p.Advance(u, {s.measured.H_m, s.measured.qc_m3h});
    EXPECT_NEAR(y_model[0], s.true_outputs.H_m, 1e-9 * s.true_outputs.H_m);
    EXPECT_NEAR(y_model[1], s.true_outputs.qc_m3h, 1e-9 * s.true_outputs.qc_m3h);
  }
  const Eigen::MatrixXd U = Ramp(4, u);
  Prediction pred;
  ASSERT_TRUE(p.Predict(U, &pred));
  for (int j = 0; j < 4; ++j) {
    const auto s = plant.Step({U(j, 0), U(j, 1)});
    EXPECT_NEAR(pred.Y(j, 0), s.true_outputs.H_m, 1e-6 * s.true_outputs.H_m);
    EXPECT_NEAR(pred.Y(j, 1), s.true_outputs.qc_m3h, 1e-6 * s.true_outputs.qc_m3h);
  }
}

}  // namespace
}  // namespace srmpc::rnmpc
