// The right-hand side, its analytic Jacobians and the pump laws, checked against finite
// differences, the affinity laws and the eigenvalues quoted in docs/plant.md section 5.
#include "srmpc/esp_model/model.h"

#include <cmath>
#include <complex>
#include <numbers>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "srmpc/common/error.h"
#include "srmpc/esp_model/steady_state.h"

namespace srmpc::esp {
namespace {

// A random state around the operating region: h 5-25 m, p_c 1-12 bar, q_m 0.3-4.5 m3/h.
State RandomState(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> h(5, 25), pc(1e5, 12e5), q(0.3 / 3600, 4.5 / 3600);
  return State(h(rng), pc(rng), q(rng));
}

TEST(EspModel, JacobianMatchesCentralDifferences) {
  const Model model;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> f(30, 60), zc(0.1, 0.58);
  for (int trial = 0; trial < 200; ++trial) {
    const State x = RandomState(rng);
    const Inputs u{f(rng), zc(rng)};
    const Disturbances d;
    const StateJacobian J = model.Jacobian(x, u, d);
    for (int j = 0; j < kNumStates; ++j) {
      const double h = 1e-6 * std::max(std::abs(x[j]), 1e-6);
      State xp = x, xm = x;
      xp[j] += h;
      xm[j] -= h;
      const State fd = (model.Rhs(xp, u, d) - model.Rhs(xm, u, d)) / (2 * h);
      for (int i = 0; i < kNumStates; ++i) {
        EXPECT_NEAR(J(i, j), fd[i], 1e-6 * std::abs(fd[i]) + 1e-9 * J.col(j).norm())
            << "J(" << i << "," << j << ") trial " << trial;
      }
    }
  }
}

TEST(EspModel, InputJacobianMatchesCentralDifferences) {
  const Model model;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> f(30, 60), zc(0.1, 0.58);
  for (int trial = 0; trial < 100; ++trial) {
    const State x = RandomState(rng);
    const Inputs u{f(rng), zc(rng)};
    const InputJacobian B = model.InputSensitivity(x, u, Disturbances());
    for (int j = 0; j < 2; ++j) {
      const double h = j == 0 ? 1e-5 : 1e-7;
      Inputs up = u, um = u;
      (j == 0 ? up.f_Hz : up.zc) += h;
      (j == 0 ? um.f_Hz : um.zc) -= h;
      const State fd = (model.Rhs(x, up, {}) - model.Rhs(x, um, {})) / (2 * h);
      for (int i = 0; i < kNumStates; ++i) {
        EXPECT_NEAR(B(i, j), fd[i], 1e-6 * std::abs(fd[i]) + 1e-12) << i << "," << j;
      }
    }
  }
}

TEST(EspModel, HeadFollowsAffinityLaws) {
  // H(f, q) = (f/f0)^2 H60(q f0/f): doubling f at doubled flow quadruples the head.
  const Model model;
  for (double q : {0.5, 1.0, 2.0, 3.0}) {
    const double q_s = q / 3600;
    for (double f : {30.0, 37.5, 45.0, 52.0}) {
      const double scale = 60.0 / f;
      EXPECT_NEAR(model.Head(f, q_s), model.HeadAtReferenceFrequency(q_s * scale) / (scale * scale),
                  1e-12 * std::abs(model.Head(f, q_s)));
    }
    EXPECT_NEAR(model.Head(60, 2 * q_s), 4 * model.Head(30, q_s),
                1e-10 * std::abs(model.Head(60, 2 * q_s)));
  }
}

TEST(EspModel, HeadSlopesMatchFiniteDifferences) {
  const Model model;
  for (double f : {30.0, 45.0, 60.0}) {
    for (double q : {0.5 / 3600, 2.0 / 3600, 4.0 / 3600}) {
      const double hq = 1e-9, hf = 1e-5;
      EXPECT_NEAR(model.HeadSlope(f, q), (model.Head(f, q + hq) - model.Head(f, q - hq)) / (2 * hq),
                  1e-6 * std::abs(model.HeadSlope(f, q)));
      EXPECT_NEAR(model.HeadFrequencySlope(f, q),
                  (model.Head(f + hf, q) - model.Head(f - hf, q)) / (2 * hf),
                  1e-6 * std::abs(model.HeadFrequencySlope(f, q)));
    }
  }
  // docs/plant.md section 4: the water curve falls by at least (about) 2.7e4 m/(m3/s) on 0..1.6e-3
  // m3/s.
  for (double q0 = 0; q0 <= 1.6e-3; q0 += 1e-5) EXPECT_LE(model.HeadWaterSlope(q0), -2.69e4) << q0;
}

TEST(EspModel, FrictionIsLaminarAndSmallOverTheBox) {
  // SPEC: Re < 1420 over the box, so F = 3.5271e5 q_m and under 0.005 bar at 4.3 m3/h.
  const Model model;
  const double q = 4.3 / 3600;
  const double Re2 =
      4 * model.params().rho * q / (std::numbers::pi * model.params().mu * 2 * model.params().r2);
  EXPECT_LT(Re2, 1420);
  EXPECT_NEAR(model.Friction(q), 3.5271e5 * q, 1e-4 * 3.5271e5 * q);
  EXPECT_LT(model.Friction(q), 0.005e5);
  EXPECT_DOUBLE_EQ(model.FrictionSlope(q), model.derived().laminar_friction);
  // Turbulent branch: continuous derivative of its own formula.
  const double qt = 0.05;
  EXPECT_NEAR(model.FrictionSlope(qt),
              (model.Friction(qt * (1 + 1e-7)) - model.Friction(qt * (1 - 1e-7))) / (2e-7 * qt),
              1e-5 * model.FrictionSlope(qt));
}

// Eigenvalues of the linearization at a steady state.
Eigen::Vector3cd EigenvaluesAt(const Model& model, const Inputs& u) {
  const SteadyState ss = SolveSteadyState(model, u);
  EXPECT_TRUE(ss.IsSolutionUsable()) << ss.message;
  return model.Jacobian(ss.x, u, {}).eigenvalues();
}

TEST(EspModel, EigenvaluesMatchSpecSection5) {
  const Model model;
  // Slow level mode about -0.0067 1/s everywhere; fast modes between -28 and -1342 1/s or
  // a water-hammer pair at small Zc.
  for (double f : {30.0, 45.0, 60.0}) {
    for (double zc : {0.1, 0.3, 0.58}) {
      const auto ev = EigenvaluesAt(model, {f, zc});
      double slow = -1e9;
      for (int i = 0; i < 3; ++i) {
        EXPECT_LT(ev[i].real(), 0) << "unstable mode at " << f << " Hz, Zc " << zc;
        if (std::abs(ev[i].imag()) < 1e-12) slow = std::max(slow, ev[i].real());
      }
      EXPECT_NEAR(slow, -0.0067, 0.0007) << f << " Hz, Zc " << zc;
    }
  }
  // The water-hammer pairs quoted in SPEC: 17.5 Hz / 0.44 at (30, 0.10); 8.4 Hz / 0.90 at (60,
  // 0.10).
  const struct { double f, freq_Hz, damping; } cases[] = {{30.0, 17.5, 0.44}, {60.0, 8.4, 0.90}};
  for (const auto& c : cases) {
    const auto ev = EigenvaluesAt(model, {c.f, 0.10});
    std::complex<double> pair;
    for (int i = 0; i < 3; ++i) {
      if (ev[i].imag() > 0) pair = ev[i];
    }
    ASSERT_GT(pair.imag(), 0) << "no oscillatory pair at " << c.f << " Hz";
    const double wn = std::abs(pair);
    EXPECT_NEAR(pair.imag() / (2 * std::numbers::pi), c.freq_Hz, 0.1) << c.f;
    EXPECT_NEAR(-pair.real() / wn, c.damping, 0.01) << c.f;
  }
}

TEST(EspModel, OutputsAreConsistentWithTheAlgebra) {
  const Model model;
  const State x(15.0, 3.0e5, 2.0 / 3600);
  const Inputs u{50.0, 0.3};
  const Disturbances d{2e4, 2.1e5};
  const Outputs y = model.Evaluate(x, u, d);
  const auto& p = model.params();
  EXPECT_DOUBLE_EQ(y.p_in_Pa, p.rho * p.g * 15.0);
  EXPECT_NEAR(y.p_bh_Pa, y.p_in_Pa + p.rho * p.g * 9.3, 1e-6);
  EXPECT_NEAR(y.qc_m3h, 3600 * p.k_c * 0.3 * std::sqrt(3.0e5 - 2e4), 1e-12);
  // Choke closed-off region: p_c below p_m gives no flow and a zero slope.
  const State xb(15.0, 1e4, 0.0);
  EXPECT_EQ(model.Evaluate(xb, u, d).qc_m3h, 0.0);
  EXPECT_EQ(model.Jacobian(xb, u, d)(1, 1), 0.0);
}

TEST(EspModel, InputValidationNamesTheField) {
  std::string error;
  EXPECT_FALSE(ValidateInputs({0.0, 0.3}, {}, &error));
  EXPECT_NE(error.find("frequency"), std::string::npos);
  EXPECT_FALSE(ValidateInputs({50, 0.0}, {}, &error));
  EXPECT_NE(error.find("Zc"), std::string::npos);
  EXPECT_FALSE(ValidateInputs({50, 1.2}, {}, &error));
  EXPECT_FALSE(ValidateInputs({50, std::nan("")}, {}, &error));
  EXPECT_FALSE(ValidateInputs({50, 0.3}, {std::nan(""), 2e5}, &error));
  EXPECT_NE(error.find("manifold"), std::string::npos);
  EXPECT_TRUE(ValidateInputs({50, 1.0}, {}, &error));
  Parameters bad;
  bad.IP = 0;
  EXPECT_THROW(Model{bad}, srmpc::Error);
}

}  // namespace
}  // namespace srmpc::esp
