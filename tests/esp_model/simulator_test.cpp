// CVODES integration: conservation laws, convergence under tighter tolerances, steady states
// that stay put, the settling times of docs/plant.md section 9, and failure handling.
#include "srmpc/esp_model/simulator.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "srmpc/common/error.h"
#include "srmpc/esp_model/steady_state.h"

namespace srmpc::esp {
namespace {

struct Sample {
  double t;
  State x;
};

// Integrates over [0, T] from x0 and returns the dense samples (t = 0 included).
std::vector<Sample> Dense(const Model& model, const State& x0, const Inputs& u, double T, int n,
                          double rtol = 1e-10) {
  SimulatorOptions o;
  o.rtol = rtol;
  Simulator sim(model, o);
  std::vector<Sample> out = {{0.0, x0}};
  State x = x0;
  StepSummary s;
  EXPECT_TRUE(sim.AdvanceObserved(
      u, {}, T, n,
      [&](double t, const State& xt) {
        out.push_back({t, xt});
      },
      &x, &s))
      << s.message;
  return out;
}

// Composite Simpson rule over equally spaced samples (n even).
template <typename F>
double Simpson(const std::vector<Sample>& s, const F& f) {
  const size_t n = s.size() - 1;
  const double h = (s.back().t - s.front().t) / n;
  double sum = f(s.front().x) + f(s.back().x);
  for (size_t i = 1; i < n; ++i) sum += (i % 2 ? 4 : 2) * f(s[i].x);
  return sum * h / 3;
}

TEST(EspSimulator, LevelAndVolumeBalances) {
  // dh/dt = (q_r - q_m)/A_ann integrated: A_ann (h(T) - h(0)) = int (q_r - q_m) dt, and the
  // total liquid volume in the annulus and the compressible column,
  // A_ann h + V2 p_c / beta, changes by int (q_r - q_ch) dt.
  const Model model;
  const SteadyState ss = SolveSteadyState(model, {30.0, 0.22});
  const Inputs u{40.0, 0.32};
  const double T = 300;
  const auto s = Dense(model, ss.x, u, T, 600000);
  const auto& p = model.params();
  const double V2 = model.derived().V2;
  const double in_out =
      Simpson(s, [&](const State& x) { return model.ReservoirInflow(x[0], kNominalPr) - x[2]; });
  const double dh = s.back().x[0] - s.front().x[0];
  ASSERT_GT(std::abs(dh), 0.05);  // the step really drains the annulus
  EXPECT_NEAR(p.A_ann * dh, in_out, 1e-6 * std::abs(p.A_ann * dh));

  const double net = Simpson(s, [&](const State& x) {
    return model.ReservoirInflow(x[0], kNominalPr) - model.ChokeFlow(x[1], u.zc, kNominalPm);
  });
  const double dV = p.A_ann * dh + V2 * (s.back().x[1] - s.front().x[1]) / p.beta;
  EXPECT_NEAR(dV, net, 1e-6 * std::abs(p.A_ann * dh));
}

TEST(EspSimulator, ConvergesAsToleranceTightens) {
  const Model model;
  const SteadyState ss = SolveSteadyState(model, {45.0, 0.15});
  const std::vector<Inputs> moves = {{46, 0.18}, {47, 0.21}, {46.5, 0.24}, {45, 0.2}, {44, 0.12}};
  const auto run = [&](double rtol) {
    SimulatorOptions o;
    o.rtol = rtol;
    o.atol = {1e-7 * rtol / 1e-9, 1e-2 * rtol / 1e-9, 1e-11 * rtol / 1e-9};
    Simulator sim(model, o);
    State x = ss.x;
    std::vector<Outputs> ys;
    for (const auto& u : moves) {
      EXPECT_TRUE(sim.Advance(u, {}, 30.0, &x));
      ys.push_back(model.Evaluate(x, u, {}));
    }
    return ys;
  };
  const auto ref = run(1e-12);
  double previous = 1e9;
  for (double rtol : {1e-5, 1e-7, 1e-9}) {
    const auto ys = run(rtol);
    double err = 0;
    for (size_t k = 0; k < ys.size(); ++k) {
      err = std::max({err, std::abs(ys[k].H_m - ref[k].H_m) / ref[k].H_m,
                      std::abs(ys[k].qc_m3h - ref[k].qc_m3h) / ref[k].qc_m3h,
                      std::abs(ys[k].h_m - ref[k].h_m) / ref[k].h_m});
    }
    EXPECT_LT(err, previous) << "rtol " << rtol;
    EXPECT_LT(err, 200 * rtol) << "rtol " << rtol;
    previous = err;
  }
}

TEST(EspSimulator, DefaultToleranceIsWithinReferenceAccuracy) {
  // The default (rtol 1e-8) against SPEC's reference settings (rtol 1e-9) and a 1e-12 run:
  // well inside the 1e-4 relative that trajectories are compared at.
  const Model model;
  const SteadyState ss = SolveSteadyState(model, {35.0, 0.4});
  SimulatorOptions tight;
  tight.rtol = 1e-12;
  tight.atol = {1e-10, 1e-5, 1e-14};
  Simulator a(model), b(model, tight);
  State xa = ss.x, xb = ss.x;
  for (int k = 0; k < 20; ++k) {
    const Inputs u{35.0 + k, 0.4 - 0.01 * k};
    ASSERT_TRUE(a.Advance(u, {}, 30.0, &xa));
    ASSERT_TRUE(b.Advance(u, {}, 30.0, &xb));
    const Outputs ya = model.Evaluate(xa, u, {}), yb = model.Evaluate(xb, u, {});
    EXPECT_NEAR(ya.H_m, yb.H_m, 1e-6 * yb.H_m);
    EXPECT_NEAR(ya.qc_m3h, yb.qc_m3h, 1e-6 * yb.qc_m3h);
    EXPECT_NEAR(ya.p_c_Pa, yb.p_c_Pa, 1e-6 * yb.p_c_Pa);
  }
}

TEST(EspSimulator, SteadyStateStaysAndTransientsReachTheNewOne) {
  const Model model;
  Simulator sim(model);
  for (double f : {30.0, 45.0, 60.0}) {
    for (double zc : {0.1, 0.3, 0.58}) {
      const SteadyState ss = SolveSteadyState(model, {f, zc});
      State x = ss.x;
      ASSERT_TRUE(sim.Advance({f, zc}, {}, 30.0, &x));
      for (int i = 0; i < 3; ++i) EXPECT_NEAR(x[i], ss.x[i], 1e-7 * std::abs(ss.x[i]));
    }
  }
  // From (30, 0.22) to (55, 0.45): after 60 samples (30 min, 12 level time constants) the
  // state is at the analytic steady state of the new inputs.
  const Inputs u{55, 0.45};
  const SteadyState target = SolveSteadyState(model, u);
  State x = SolveSteadyState(model, {30, 0.22}).x;
  for (int k = 0; k < 60; ++k) ASSERT_TRUE(sim.Advance(u, {}, 30.0, &x));
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(x[i], target.x[i], 2e-5 * std::abs(target.x[i]));
}

TEST(EspSimulator, SettlingTimesOfSpecSection9) {
  // After steps from (50 Hz, 0.30): H, q_c and p_c move 95 % of the way within 1 s; the level
  // needs about 450 s for 95 % and 690 s for 99 %.
  const Model model;
  const Inputs u0{50, 0.30};
  const SteadyState start = SolveSteadyState(model, u0);
  for (const Inputs& u : {Inputs{53, 0.30}, Inputs{50, 0.34}}) {
    const SteadyState end = SolveSteadyState(model, u);
    const auto s = Dense(model, start.x, u, 900, 900, 1e-9);  // one sample per second
    const auto fraction = [&](int t, auto get) {
      return (get(model.Evaluate(s[t].x, u, {})) - get(start.y)) / (get(end.y) - get(start.y));
    };
    const auto H = [](const Outputs& y) { return y.H_m; };
    const auto qc = [](const Outputs& y) { return y.qc_m3h; };
    const auto pc = [](const Outputs& y) { return y.p_c_Pa; };
    const auto h = [](const Outputs& y) { return y.h_m; };
    for (int t = 1; t <= 900; ++t) {
      EXPECT_NEAR(fraction(t, H), 1.0, 0.05) << "H at " << t << " s";
      EXPECT_NEAR(fraction(t, qc), 1.0, 0.05) << "q_c at " << t << " s";
      EXPECT_NEAR(fraction(t, pc), 1.0, 0.05) << "p_c at " << t << " s";
    }
    EXPECT_LT(fraction(350, h), 0.95);
    EXPECT_GT(fraction(550, h), 0.95);
    EXPECT_LT(fraction(600, h), 0.99);
    EXPECT_GT(fraction(800, h), 0.99);
  }
}

TEST(EspSimulator, FailuresLeaveTheStateAlone) {
  const Model model;
  Simulator sim(model);
  const State x0 = SolveSteadyState(model, {40, 0.3}).x;
  State x = x0;
  StepSummary s;
  EXPECT_FALSE(sim.Advance({-1, 0.3}, {}, 30, &x, &s));
  EXPECT_EQ(s.status, StepStatus::kInvalidInput);
  EXPECT_NE(s.message.find("frequency"), std::string::npos);
  EXPECT_EQ(x, x0);
  EXPECT_FALSE(sim.Advance({40, 0.3}, {}, -30, &x, &s));
  EXPECT_EQ(s.status, StepStatus::kInvalidInput);
  State bad = x0;
  bad[1] = std::nan("");
  EXPECT_FALSE(sim.Advance({40, 0.3}, {}, 30, &bad, &s));
  // A tiny step budget makes CVODES give up: reported, not thrown.
  SimulatorOptions o;
  o.max_steps = 3;
  Simulator starved(model, o);
  x = SolveSteadyState(model, {30, 0.2}).x;
  EXPECT_FALSE(starved.Advance({60, 0.5}, {}, 30, &x, &s));
  EXPECT_EQ(s.status, StepStatus::kIntegratorFailure);
  EXPECT_NE(s.message.find("CV_TOO_MUCH_WORK"), std::string::npos) << s.message;
  // and the simulator still works afterwards
  x = x0;
  EXPECT_TRUE(sim.Advance({40, 0.3}, {}, 30, &x, &s)) << s.message;
}

TEST(EspSimulator, InvalidOptionsAreRejected) {
  const Model model;
  SimulatorOptions o;
  std::string error;
  EXPECT_TRUE(o.IsValid(&error));
  o.rtol = 0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("rtol"), std::string::npos);
  EXPECT_THROW(Simulator(model, o), srmpc::Error);
  o = SimulatorOptions();
  o.atol[2] = -1;
  EXPECT_FALSE(o.IsValid(&error));
}

}  // namespace
}  // namespace srmpc::esp

namespace srmpc::esp {
namespace {

TEST(EspSimulatorSensitivity, MatchesFiniteDifferencesOfTheFlow) {
  const Model model;
  SimulatorOptions tight;
  tight.rtol = 1e-11;
  tight.atol = {1e-10, 1e-5, 1e-14};
  // The fast modes map a perturbation of p_c or q_m at the start onto a tiny change after
  // 30 s, so the finite differences need a much tighter integration than the sensitivities.
  SimulatorOptions fd_options;
  fd_options.rtol = 1e-13;
  fd_options.atol = {1e-15, 1e-10, 1e-19};
  fd_options.max_steps = 500000;
  Simulator sim(model, tight), fd_sim(model, fd_options);
  for (const auto& [u0, u] : {std::pair<Inputs, Inputs>{{30, 0.22}, {31, 0.25}},
                              {{55, 0.12}, {54, 0.10}},
                              {{45, 0.45}, {46, 0.48}}}) {
    const State x0 = SolveSteadyState(model, u0).x;
    State x = x0;
    StepSensitivity sens;
    StepSummary summary;
    ASSERT_TRUE(sim.AdvanceWithSensitivities(u, {}, 30.0, &x, &sens, &summary)) << summary.message;
    // the state itself equals a plain step
    State plain = x0;
    ASSERT_TRUE(fd_sim.Advance(u, {}, 30.0, &plain));
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(x[i], plain[i], 1e-9 * std::abs(plain[i]));
    // Steps large enough that the effect after 30 s stands well above the integration error of
    // the large state values (rtol 1e-13 of p_c is 2.5e-8 Pa), small enough for O(h^2) terms.
    const double hx[3] = {1e-3, 300.0, 2e-6};
    for (int j = 0; j < 3; ++j) {
      State xp = x0, xm = x0;
      xp[j] += hx[j];
      xm[j] -= hx[j];
      ASSERT_TRUE(fd_sim.Advance(u, {}, 30.0, &xp));
      ASSERT_TRUE(fd_sim.Advance(u, {}, 30.0, &xm));
      const State fd = (xp - xm) / (2 * hx[j]);
      for (int i = 0; i < 3; ++i) {
        EXPECT_NEAR(sens.dx_dx0(i, j), fd[i],
                    2e-3 * std::abs(fd[i]) + 1e-5 * sens.dx_dx0.col(j).norm())
            << "dx" << i << "/dx0_" << j;
      }
    }
    const double hu[2] = {1e-3, 1e-5};
    for (int j = 0; j < 2; ++j) {
      Inputs up = u, um = u;
      (j == 0 ? up.f_Hz : up.zc) += hu[j];
      (j == 0 ? um.f_Hz : um.zc) -= hu[j];
      State xp = x0, xm = x0;
      ASSERT_TRUE(fd_sim.Advance(up, {}, 30.0, &xp));
      ASSERT_TRUE(fd_sim.Advance(um, {}, 30.0, &xm));
      const State fd = (xp - xm) / (2 * hu[j]);
      for (int i = 0; i < 3; ++i) {
        EXPECT_NEAR(sens.dx_du(i, j), fd[i],
                    2e-4 * std::abs(fd[i]) + 1e-6 * sens.dx_du.col(j).norm())
            << "dx" << i << "/du_" << j;
      }
    }
    // a plain step after a sensitivity step still works (sensitivities toggled off)
    State again = x0;
    EXPECT_TRUE(sim.Advance(u, {}, 30.0, &again));
    EXPECT_NEAR(again[2], plain[2], 1e-9 * plain[2]);
  }
}

TEST(EspModelOutputs, OutputJacobiansMatchFiniteDifferences) {
  const Model model;
  const State x(15.0, 3.2e5, 2.2 / 3600);
  const Inputs u{48.0, 0.33};
  const Disturbances d;
  const auto C = model.OutputJacobianState(x, u, d);
  const auto D = model.OutputJacobianInput(x, u, d);
  const auto y = [&](const State& xx, const Inputs& uu) {
    const Outputs o = model.Evaluate(xx, uu, d);
    return Eigen::Vector2d(o.H_m, o.qc_m3h);
  };
  const double hx[3] = {1e-4, 1.0, 1e-10};
  for (int j = 0; j < 3; ++j) {
    State xp = x, xm = x;
    xp[j] += hx[j];
    xm[j] -= hx[j];
    const Eigen::Vector2d fd = (y(xp, u) - y(xm, u)) / (2 * hx[j]);
    for (int i = 0; i < 2; ++i) EXPECT_NEAR(C(i, j), fd[i], 1e-6 * std::abs(fd[i]) + 1e-12);
  }
  for (int j = 0; j < 2; ++j) {
    Inputs up = u, um = u;
    const double h = j == 0 ? 1e-5 : 1e-7;
    (j == 0 ? up.f_Hz : up.zc) += h;
    (j == 0 ? um.f_Hz : um.zc) -= h;
    const Eigen::Vector2d fd = (y(x, up) - y(x, um)) / (2 * h);
    for (int i = 0; i < 2; ++i) EXPECT_NEAR(D(i, j), fd[i], 1e-6 * std::abs(fd[i]) + 1e-12);
  }
}

}  // namespace
}  // namespace srmpc::esp
