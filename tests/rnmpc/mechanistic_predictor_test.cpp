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
  // Samples 1-5 follow a frequency ramp of 0.7 Hz per sample, each checked against the
  // predictor's one-step advance; at sample 5 the predictor predicts a 4-sample horizon, which
  // samples 6-9 then check.
  esp::Inputs u = u0;
  Eigen::MatrixXd U;
  Prediction pred;
  int predicted = 0;
  const esp::SampledRunSummary r = plant.Run(10, [&](const esp::PlantMeasurement& m) {
    const esp::Outputs& y = m.true_outputs;
    if (m.k >= 1 && m.k <= 5) {
      const Eigen::Vector2d y_model = p.Advance(u, {m.measured.H_m, m.measured.qc_m3h});
      EXPECT_NEAR(y_model[0], y.H_m, 1e-9 * y.H_m) << m.k;
      EXPECT_NEAR(y_model[1], y.qc_m3h, 1e-9 * y.qc_m3h) << m.k;
    }
    if (m.k < 5) {
      u.f_Hz += 0.7;
      return u;
    }
    if (m.k == 5) {
      U = Ramp(4, u);
      EXPECT_TRUE(p.Predict(U, &pred));
    } else {
      const int j = m.k - 6;
      EXPECT_NEAR(pred.Y(j, 0), y.H_m, 1e-6 * y.H_m) << j;
      EXPECT_NEAR(pred.Y(j, 1), y.qc_m3h, 1e-6 * y.qc_m3h) << j;
      ++predicted;
    }
    const int row = std::min(m.k - 5, 3);
    return esp::Inputs{U(row, 0), U(row, 1)};
  });
  EXPECT_TRUE(r.ok);
  EXPECT_EQ(predicted, 4);
}

}  // namespace
}  // namespace srmpc::rnmpc
