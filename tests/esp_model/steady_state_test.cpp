// Steady states and the set-point inverse: residuals, identities, and the figures of
// docs/plant.md sections 6, 7 and 9 (from an independent implementation).
#include "srmpc/esp_model/steady_state.h"

#include <cmath>

#include <gtest/gtest.h>

#include "srmpc/esp_model/zones.h"

namespace srmpc::esp {
namespace {

TEST(EspSteadyState, DerivativesVanishOverTheBox) {
  const Model model;
  for (double pm : {0.35e4, kNominalPm, 1.76e4}) {
    for (double f = 30; f <= 60; f += 2.5) {
      for (double zc = 0.10; zc <= 0.58 + 1e-9; zc += 0.04) {
        const Disturbances d{pm, kNominalPr};
        const SteadyState ss = SolveSteadyState(model, {f, zc}, d);
        ASSERT_TRUE(ss.IsSolutionUsable()) << f << " " << zc << ": " << ss.message;
        const State dx = model.Rhs(ss.x, {f, zc}, d);
        // Each derivative relative to the size of the terms that cancel in it.
        const double q = ss.x[2];
        EXPECT_LE(std::abs(dx[0]) * model.params().A_ann, 1e-9 * q);
        EXPECT_LE(std::abs(dx[1]) * model.derived().V2 / model.params().beta, 1e-9 * q);
        EXPECT_LE(std::abs(dx[2]) * model.derived().M, 1e-9 * ss.x[1]);
        EXPECT_EQ(ss.y.qc_m3h > 0, true);
        EXPECT_NEAR(ss.y.qc_m3h, 3600 * q, 1e-9 * 3600 * q);
      }
    }
  }
}

TEST(EspSteadyState, NominalPointOfSpecSection6) {
  const Model model;
  const SteadyState ss = SolveSteadyState(model, {30.0, 0.220934});
  ASSERT_TRUE(ss.IsSolutionUsable());
  EXPECT_NEAR(ss.x[0], 15.734970, 2e-6);
  EXPECT_NEAR(ss.x[1], 2.5018759e5, 1.0);
  // Zc is quoted to 6 digits, so the flow matches to about 1e-6 relative.
  EXPECT_NEAR(ss.x[2], 3.3333333e-4, 1e-6 * 3.3333333e-4);
  EXPECT_NEAR(ss.y.H_m, 37.4533, 1e-4);
  EXPECT_NEAR(ss.y.qc_m3h, 1.2000, 1e-4);
  // The grid point of docs/plant.md section 6: (30 Hz, 0.225) -> (37.23 m, 1.217 m3/h).
  const SteadyState g = SolveSteadyState(model, {30.0, 0.225});
  EXPECT_NEAR(g.y.H_m, 37.23, 0.005);
  EXPECT_NEAR(g.y.qc_m3h, 1.217, 0.0005);
}

TEST(EspSteadyState, PumpCurveHeadEqualsPressureHeadAtSteadyState) {
  // docs/plant.md section 3 remark: at a steady state H = (p_c - p_in + F)/(rho g) + h_p.
  const Model model;
  for (double f : {32.0, 47.0, 58.0}) {
    for (double zc : {0.15, 0.35, 0.5}) {
      const SteadyState ss = SolveSteadyState(model, {f, zc});
      const double H_p = (ss.y.p_c_Pa - ss.y.p_in_Pa + model.Friction(ss.x[2])) / model.rho_g() +
                         model.params().h_p;
      EXPECT_NEAR(ss.y.H_m, H_p, 1e-9 * ss.y.H_m);
    }
  }
}

TEST(EspSteadyState, InverseOfSteadyIsIdentity) {
  const Model model;
  for (double f = 30; f <= 60; f += 3) {
    for (double zc = 0.10; zc <= 0.58 + 1e-9; zc += 0.06) {
      const Disturbances d{1.0e4 + 100 * f, 2.0e5 + 1e4 * zc};
      const SteadyState ss = SolveSteadyState(model, {f, zc}, d);
      ASSERT_TRUE(ss.IsSolutionUsable());
      const InverseSolution inv = SolveInverse(model, ss.y.H_m, ss.y.qc_m3h, d);
      ASSERT_TRUE(inv.IsSolutionUsable()) << inv.message;
      EXPECT_NEAR(inv.u.f_Hz, f, 1e-9 * f);
      EXPECT_NEAR(inv.u.zc, zc, 1e-9 * zc);
      EXPECT_TRUE(inv.reachable);
      // (on a zone boundary the recovered inputs may fall either side by rounding)
      if (std::abs(f - kZoneFSplit) > 1e-6 && std::abs(zc - kZoneZcSplit) > 1e-6) {
        EXPECT_EQ(inv.zone, ClassifyZone({f, zc}));
      }
      // and the inverse's own steady state reproduces the set-point
      EXPECT_NEAR(inv.y.H_m, ss.y.H_m, 1e-9 * ss.y.H_m);
      EXPECT_NEAR(inv.y.qc_m3h, ss.y.qc_m3h, 1e-9 * ss.y.qc_m3h);
    }
  }
}

TEST(EspSteadyState, SetPointsOfSpecSection9) {
  const Model model;
  const struct {
    double H, qc, f, zc;
    int zone;
    bool reachable;
  } cases[] = {
      {36.6, 1.2, 29.717, 0.2243, 4, false}, {67.19, 2.27, 43.816, 0.2967, 4, true},
      {49.4, 2.3, 40.019, 0.3623, 3, true},  {108, 3.5, 59.908, 0.3523, 2, true},
      {48.3, 2.3, 39.761, 0.3675, 3, true},  {97.6, 3.3, 56.747, 0.3512, 2, true},
      {121.7, 1.4, 51.580, 0.1303, 1, true}, {48.3, 2.2, 39.032, 0.3509, 3, true},
      {38.0, 1.2, 30.18, 0.2189, 4, true},  // docs/scenarios.md SP1
  };
  for (const auto& c : cases) {
    const InverseSolution inv = SolveInverse(model, c.H, c.qc);
    ASSERT_TRUE(inv.IsSolutionUsable()) << inv.message;
    EXPECT_NEAR(inv.u.f_Hz, c.f, 6e-4 + 5e-3 * (c.H == 38.0)) << c.H << " m";
    EXPECT_NEAR(inv.u.zc, c.zc, 6e-5) << c.H << " m";
    EXPECT_EQ(inv.zone, c.zone) << c.H << " m";
    EXPECT_EQ(inv.reachable, c.reachable) << c.H << " m";
  }
}

TEST(EspSteadyState, DisturbancesShiftOnlyTheChoke) {
  const Model model;
  const InverseSolution a = SolveInverse(model, 97.6, 3.3);
  const InverseSolution b =
      SolveInverse(model, 97.6, 3.3, {kNominalPm + 0.5e5, kNominalPr - 0.2e5});
  ASSERT_TRUE(a.IsSolutionUsable() && b.IsSolutionUsable());
  EXPECT_DOUBLE_EQ(a.u.f_Hz, b.u.f_Hz);
  EXPECT_GT(b.u.zc, a.u.zc);  // more back-pressure, less drive: open the choke further
}

TEST(EspSteadyState, UpthrustCrossingsOfSpecSection7) {
  // q0 = 60 q / f reaches 4 m3/h above these openings (docs/plant.md section 7).
  const Model model;
  const auto q0 = [&](double f, double zc) {
    const SteadyState ss = SolveSteadyState(model, {f, zc});
    return 60.0 * ss.y.qc_m3h / f;
  };
  const struct { double f, zc; } cases[] = {{60, 0.4705}, {50, 0.4849}, {45, 0.4965}, {40, 0.5138}};
  for (const auto& c : cases) {
    EXPECT_LT(q0(c.f, c.zc - 0.0005), 4.0) << c.f;
    EXPECT_GT(q0(c.f, c.zc + 0.0005), 4.0) << c.f;
  }
  EXPECT_NEAR(q0(30, 0.58), 3.97, 0.005);
  // Over the full box q0 spans 1.19 .. 4.30 m3/h.
  double lo = 1e9, hi = 0;
  for (double f = 30; f <= 60; f += 1) {
    for (double zc = 0.10; zc <= 0.58 + 1e-9; zc += 0.01) {
      lo = std::min(lo, q0(f, zc));
      hi = std::max(hi, q0(f, zc));
    }
  }
  EXPECT_NEAR(lo, 1.19, 0.01);
  EXPECT_NEAR(hi, 4.30, 0.01);
}

TEST(EspSteadyState, BadInputsAreReportedNotThrown) {
  const Model model;
  EXPECT_EQ(SolveSteadyState(model, {-5, 0.3}).status, SteadyStateStatus::kInvalidInput);
  EXPECT_EQ(SolveSteadyState(model, {50, 1.5}).status, SteadyStateStatus::kInvalidInput);
  EXPECT_EQ(SolveSteadyState(model, {50, std::nan("")}).status, SteadyStateStatus::kInvalidInput);
  // A pump too slow to lift the column has no steady flow.
  const SteadyState slow = SolveSteadyState(model, {5.0, 0.3});
  EXPECT_EQ(slow.status, SteadyStateStatus::kNoRoot);
  EXPECT_FALSE(slow.message.empty());
  EXPECT_EQ(SolveInverse(model, -3, 1).status, SteadyStateStatus::kInvalidInput);
  // A head that needs a choke pressure below the manifold pressure is unreachable.
  EXPECT_EQ(SolveInverse(model, 5, 1).status, SteadyStateStatus::kNoRoot);
}

}  // namespace
}  // namespace srmpc::esp
