// Perturbed plants (docs/robustness.md): the nominal plant's invariants must hold for any
// perturbed parameter set (steady states with dx/dt = 0, inverse o steady = identity, the mass
// balances over a transient, analytic Jacobians), the wear scaling must be the affinity-style
// H0(q/w) w^2, the identity perturbation must reproduce the nominal plant bit for bit, and
// unphysical perturbations must be rejected with the field named.
#include "srmpc/esp_model/perturbation.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "srmpc/esp_model/envelope.h"
#include "srmpc/esp_model/plant.h"
#include "srmpc/esp_model/simulator.h"
#include "srmpc/esp_model/steady_state.h"

namespace srmpc::esp {
namespace {

// The corners of the campaign's draw ranges (docs/robustness.md) and a mixed case.
std::vector<Perturbation> Cases() {
  return {
      {0.85, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0},      {1.0, 0.5, 0.97, 0.7, 0.9, -0.3e5, -0.5e5},
      {1.0, 3.0, 1.03, 1.3, 1.1, 0.3e5, 0.5e5},  {0.85, 3.0, 0.97, 1.3, 0.9, -0.5e5, 1.0e5},
      {0.9, 0.5, 1.03, 0.7, 1.1, 0.5e5, -1.0e5},
  };
}

TEST(EspPerturbation, IdentityReproducesTheNominalPlantExactly) {
  const Model nominal;
  const Perturbation id;
  const Model same(id.Apply(Parameters()));
  const Disturbances d = id.Apply(Disturbances());
  EXPECT_EQ(d.pm_Pa, kNominalPm);
  EXPECT_EQ(d.pr_Pa, kNominalPr);
  for (double f : {30.0, 41.0, 60.0}) {
    for (double q : {0.4 / 3600, 2.0 / 3600, 4.3 / 3600}) {
      EXPECT_EQ(same.Head(f, q), nominal.Head(f, q));
      EXPECT_EQ(same.HeadSlope(f, q), nominal.HeadSlope(f, q));
      EXPECT_EQ(same.HeadFrequencySlope(f, q), nominal.HeadFrequencySlope(f, q));
    }
    for (double zc : {0.1, 0.3, 0.58}) {
      const SteadyState a = SolveSteadyState(nominal, {f, zc});
      const SteadyState b = SolveSteadyState(same, {f, zc}, d);
      ASSERT_TRUE(a.IsSolutionUsable() && b.IsSolutionUsable());
      EXPECT_EQ(a.x, b.x);
      EXPECT_EQ(a.y.H_m, b.y.H_m);
      EXPECT_EQ(nominal.Rhs(a.x, {f, zc}, {}), same.Rhs(a.x, {f, zc}, d));
      EXPECT_EQ(nominal.Jacobian(a.x, {f, zc}, {}), same.Jacobian(a.x, {f, zc}, d));
    }
  }
  const Envelope e0(nominal), e1(same);
  EXPECT_EQ(e0.k_ut(), e1.k_ut());
  EXPECT_EQ(e0.k_dt(), e1.k_dt());
  // A simulated sample too.
  const SteadyState ss = SolveSteadyState(nominal, {30.0, 0.22});
  Simulator s0(nominal), s1(same);
  State x0 = ss.x, x1 = ss.x;
  StepSummary sum;
  ASSERT_TRUE(s0.Advance({45.0, 0.35}, {}, 30.0, &x0, &sum));
  ASSERT_TRUE(s1.Advance({45.0, 0.35}, d, 30.0, &x1, &sum));
  EXPECT_EQ(x0, x1);
}

TEST(EspPerturbation, WearScalesThePumpCurveAffinityStyle) {
  // H_w(f, q) = w^2 H_1(f, q / w) for the same fluid.
  for (double w : {0.85, 0.9, 0.97}) {
    Perturbation p;
    p.wear = w;
    const Model worn(p.Apply(Parameters()));
    const Model fresh;
    for (double f : {30.0, 45.0, 60.0}) {
      for (double q : {0.5 / 3600, 2.0 / 3600, 3.5 / 3600}) {
        EXPECT_NEAR(worn.Head(f, q), w * w * fresh.Head(f, q / w), 1e-12 * fresh.Head(f, q / w));
        const double hq = 1e-9, hf = 1e-5;
        EXPECT_NEAR(worn.HeadSlope(f, q), (worn.Head(f, q + hq) - worn.Head(f, q - hq)) / (2 * hq),
                    1e-6 * std::abs(worn.HeadSlope(f, q)));
        EXPECT_NEAR(worn.HeadFrequencySlope(f, q),
                    (worn.Head(f + hf, q) - worn.Head(f - hf, q)) / (2 * hf),
                    1e-6 * std::abs(worn.HeadFrequencySlope(f, q)));
      }
    }
    // A worn pump lifts less at the same flow, and the envelope follows the model it is given.
    EXPECT_LT(worn.Head(50, 2.0 / 3600), fresh.Head(50, 2.0 / 3600));
    const Envelope ew(worn);
    EXPECT_NEAR(ew.k_ut(), worn.HeadAtReferenceFrequency(4.0 / 3600) / 16.0, 1e-12 * ew.k_ut());
    EXPECT_LT(ew.k_ut(), Envelope(fresh).k_ut());
  }
}

TEST(EspPerturbation, ViscosityCorrectionsFollowMu) {
  Perturbation thick;
  thick.mu_scale = 3.0;
  const Model m(thick.Apply(Parameters()));
  const Model nominal;
  EXPECT_LT(m.derived().Cq, nominal.derived().Cq);
  EXPECT_LT(m.derived().CH, nominal.derived().CH);
  EXPECT_NEAR(m.derived().laminar_friction, 3.0 * nominal.derived().laminar_friction,
              1e-12 * m.derived().laminar_friction);
}

TEST(EspPerturbation, SteadyStatesHaveZeroDerivativesAndInvertExactly) {
  for (const Perturbation& p : Cases()) {
    ASSERT_TRUE(p.IsValid(Parameters(), Disturbances(), nullptr));
    const Model model(p.Apply(Parameters()));
    const Disturbances d = p.Apply(Disturbances());
    for (double f = 30; f <= 60; f += 5) {
      for (double zc = 0.10; zc <= 0.58 + 1e-9; zc += 0.08) {
        const SteadyState ss = SolveSteadyState(model, {f, zc}, d);
        ASSERT_TRUE(ss.IsSolutionUsable()) << f << " " << zc << ": " << ss.message;
        const State dx = model.Rhs(ss.x, {f, zc}, d);
        const double q = ss.x[2];
        EXPECT_LE(std::abs(dx[0]) * model.params().A_ann, 1e-9 * q);
        EXPECT_LE(std::abs(dx[1]) * model.derived().V2 / model.params().beta, 1e-9 * q);
        EXPECT_LE(std::abs(dx[2]) * model.derived().M, 1e-9 * ss.x[1]);
        const InverseSolution inv = SolveInverse(model, ss.y.H_m, ss.y.qc_m3h, d);
        ASSERT_TRUE(inv.IsSolutionUsable()) << inv.message;
        EXPECT_NEAR(inv.u.f_Hz, f, 1e-9 * f);
        EXPECT_NEAR(inv.u.zc, zc, 1e-9 * zc);
        EXPECT_NEAR((inv.x - ss.x).norm(), 0.0, 1e-6 * ss.x.norm());
      }
    }
  }
}

TEST(EspPerturbation, JacobianMatchesCentralDifferences) {
  for (const Perturbation& p : Cases()) {
    const Model model(p.Apply(Parameters()));
    const Disturbances d = p.Apply(Disturbances());
    for (double f : {31.0, 47.0, 59.0}) {
      for (double zc : {0.12, 0.33, 0.55}) {
        const Inputs u{f, zc};
        State x = SolveSteadyState(model, u, d).x;
        x[0] *= 1.1;
        x[1] *= 0.97;
        x[2] *= 1.05;
        const StateJacobian J = model.Jacobian(x, u, d);
        for (int j = 0; j < kNumStates; ++j) {
          const double h = 1e-6 * std::abs(x[j]);
          State xp = x, xm = x;
          xp[j] += h;
          xm[j] -= h;
          const State fd = (model.Rhs(xp, u, d) - model.Rhs(xm, u, d)) / (2 * h);
          for (int i = 0; i < kNumStates; ++i) {
            EXPECT_NEAR(J(i, j), fd[i], 1e-6 * std::abs(fd[i]) + 1e-9 * J.col(j).norm());
          }
        }
      }
    }
  }
}

struct Sample {
  double t;
  State x;
};

template <typename F>
double Simpson(const std::vector<Sample>& s, const F& f) {
  const size_t n = s.size() - 1;
  const double h = (s.back().t - s.front().t) / n;
  double sum = f(s.front().x) + f(s.back().x);
  for (size_t i = 1; i < n; ++i) sum += (i % 2 ? 4 : 2) * f(s[i].x);
  return sum * h / 3;
}

TEST(EspPerturbation, MassBalancesHoldOverATransient) {
  for (const Perturbation& p : {Cases()[0], Cases()[3]}) {
    const Model model(p.Apply(Parameters()));
    const Disturbances d = p.Apply(Disturbances());
    const SteadyState ss = SolveSteadyState(model, {30.0, 0.22}, d);
    ASSERT_TRUE(ss.IsSolutionUsable());
    const Inputs u{40.0, 0.32};
    SimulatorOptions o;
    o.rtol = 1e-10;
    // absolute tolerances 100 times below the reference ones: the balance is checked to 1e-6
    // of a 0.8 m level change
    o.atol = {1e-9, 1e-4, 1e-13};
    Simulator sim(model, o);
    std::vector<Sample> s = {{0.0, ss.x}};
    State x = ss.x;
    StepSummary sum;
    ASSERT_TRUE(sim.AdvanceObserved(
        u, d, 300.0, 600000,
        [&](double t, const State& xt) {
          s.push_back({t, xt});
        },
        &x, &sum))
        << sum.message;
    const auto& pp = model.params();
    const double in_out =
        Simpson(s, [&](const State& xs) { return model.ReservoirInflow(xs[0], d.pr_Pa) - xs[2]; });
    const double dh = s.back().x[0] - s.front().x[0];
    ASSERT_GT(std::abs(dh), 0.05);
    EXPECT_NEAR(pp.A_ann * dh, in_out, 1e-6 * std::abs(pp.A_ann * dh));
    const double net = Simpson(s, [&](const State& xs) {
      return model.ReservoirInflow(xs[0], d.pr_Pa) - model.ChokeFlow(xs[1], u.zc, d.pm_Pa);
    });
    const double dV =
        pp.A_ann * dh + model.derived().V2 * (s.back().x[1] - s.front().x[1]) / pp.beta;
    EXPECT_NEAR(dV, net, 1e-6 * std::abs(pp.A_ann * dh));
  }
}

TEST(EspPerturbation, PlantStartsSteadyAtThePerturbedDisturbances) {
  const Perturbation p = Cases()[3];
  const Model model(p.Apply(Parameters()));
  PlantOptions o;
  o.nominal = p.Apply(Disturbances());
  Plant plant(model, o, {45.0, 0.3});
  const Outputs y0 = plant.initial_outputs();
  Outputs y3;
  ASSERT_TRUE(plant
                  .Run(4,
                       [&](const PlantMeasurement& m) {
                         y3 = m.true_outputs;
                         return Inputs{45.0, 0.3};
                       })
                  .ok);
  EXPECT_NEAR(y3.H_m, y0.H_m, 1e-6 * y0.H_m);
  EXPECT_NEAR(y3.qc_m3h, y0.qc_m3h, 1e-6 * y0.qc_m3h);
  // and it is not the nominal plant's steady state
  EXPECT_GT(std::abs(y0.H_m - SolveSteadyState(Model(), {45.0, 0.3}).y.H_m), 1.0);
}

TEST(EspPerturbation, UnphysicalPerturbationsNameTheField) {
  const auto err = [](Perturbation p) {
    std::string e;
    EXPECT_FALSE(p.IsValid(Parameters(), Disturbances(), &e));
    return e;
  };
  Perturbation p;
  p.wear = 0;
  EXPECT_NE(err(p).find("perturbation.wear"), std::string::npos);
  p.wear = 1.2;
  EXPECT_NE(err(p).find("perturbation.wear"), std::string::npos);
  p = {};
  p.mu_scale = std::nan("");
  EXPECT_NE(err(p).find("perturbation.mu_scale"), std::string::npos);
  p = {};
  p.rho_scale = -1;
  EXPECT_NE(err(p).find("perturbation.rho_scale"), std::string::npos);
  p = {};
  p.mu_scale = 1e4;  // so viscous that the correlation gives Cq <= 0
  EXPECT_NE(err(p).find("viscosity correction"), std::string::npos);
  p = {};
  p.dpr_Pa = -3e5;
  EXPECT_NE(err(p).find("perturbation.dpr_Pa"), std::string::npos);
  p = {};
  p.dpm_Pa = 2.1e5;
  EXPECT_NE(err(p).find("p_r <= p_m"), std::string::npos);
  // and the Parameters check itself names wear
  Parameters bad;
  bad.wear = 1.5;
  std::string e;
  EXPECT_FALSE(bad.IsValid(&e));
  EXPECT_NE(e.find("parameters.wear"), std::string::npos);
}

}  // namespace
}  // namespace srmpc::esp
