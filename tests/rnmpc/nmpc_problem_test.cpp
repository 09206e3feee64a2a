// The MPC problem as an NlpProblem: row counts per model and move blocking, gradients and
// Jacobians against central differences (an analytic predictor and the mechanistic one), and
// our SQP and IPOPT reaching the same optimum on identical instances (an ensemble with an
// active envelope limit, and a sample of a closed-loop run of NMPC_MM).
#include "srmpc/rnmpc/nmpc_problem.h"

#include <cmath>
#include <map>

#include <gtest/gtest.h>
#include <Eigen/Cholesky>

#include "srmpc/esp_model/steady_state.h"
#include "srmpc/nlp/ipopt_backend.h"
#include "srmpc/nlp/sqp_solver.h"
#include "srmpc/rnmpc/closed_loop.h"
#include "srmpc/rnmpc/mechanistic_predictor.h"

namespace srmpc::rnmpc {
namespace {

// y_{j+1} = a y_j + (1 - a) s F(u_j): a first-order lag on a nonlinear static map, with the
// exact derivatives d y_{j+1}/d u_i = a^{j-i} (1 - a) s dF/du(u_i).
class LagPredictor : public Predictor {
 public:
  LagPredictor(double a, double s) : a_(a), s_(s) {}
  std::string name() const override { return "lag"; }
  static Eigen::Vector2d F(const Eigen::Vector2d& u) {
    return {0.04 * u[0] * u[0] * (1 - u[1]), 0.06 * u[0] * std::sqrt(u[1])};
  }
  static Eigen::Matrix2d dF(const Eigen::Vector2d& u) {
    Eigen::Matrix2d d;
    d << 0.08 * u[0] * (1 - u[1]), -0.04 * u[0] * u[0], 0.06 * std::sqrt(u[1]),
        0.03 * u[0] / std::sqrt(u[1]);
    return d;
  }
  void Reset(const esp::Inputs& u, const Eigen::Vector2d&) override { y_ = s_ * F({u.f_Hz, u.zc}); }
  Eigen::Vector2d Advance(const esp::Inputs& u, const Eigen::Vector2d&) override {
    y_ = a_ * y_ + (1 - a_) * s_ * F({u.f_Hz, u.zc});
    return y_;
  }
  bool Predict(const Eigen::MatrixXd& U, Prediction* out, bool with_derivatives) override {
    last_U = U;
    const int np = static_cast<int>(U.rows());
    out->Y.resize(np, 2);
    if (with_derivatives) out->dYdU.setZero(2 * np, 2 * np);
    Eigen::Vector2d y = y_;
    for (int j = 0; j < np; ++j) {
      const Eigen::Vector2d u = U.row(j).transpose();
      if (u[1] <= 0) return false;
      y = a_ * y + (1 - a_) * s_ * F(u);
      out->Y.row(j) = y.transpose();
      if (!with_derivatives) continue;
      for (int i = 0; i <= j; ++i) {
        const Eigen::Vector2d ui = U.row(i).transpose();
        out->dYdU.block<2, 2>(2 * j, 2 * i) = std::pow(a_, j - i) * (1 - a_) * s_ * dF(ui);
      }
    }
    return true;
  }
  Eigen::MatrixXd last_U;

 private:
  double a_, s_;
  Eigen::Vector2d y_ = Eigen::Vector2d::Zero();
};

struct Ensemble {
  std::vector<std::unique_ptr<LagPredictor>> owned;
  std::vector<Predictor*> raw;
  explicit Ensemble(const std::vector<double>& scales) {
    for (double s : scales) {
      owned.push_back(std::make_unique<LagPredictor>(0.6, s));
      raw.push_back(owned.back().get());
    }
  }
};

// Central differences of f and c along every variable.
void ExpectDerivativesMatchCentralDifferences(nlp::NlpProblem* p, const Eigen::VectorXd& z,
                                              const Eigen::VectorXd& h, double rel_tol) {
  nlp::NlpEvaluation e, ep, em;
  ASSERT_TRUE(p->Evaluate(z, true, &e));
  const Eigen::VectorXd grad = e.grad;
  const Eigen::MatrixXd jac = e.jac;
  for (int k = 0; k < z.size(); ++k) {
    Eigen::VectorXd zp = z, zm = z;
    zp[k] += h[k];
    zm[k] -= h[k];
    ASSERT_TRUE(p->Evaluate(zp, false, &ep));
    ASSERT_TRUE(p->Evaluate(zm, false, &em));
    const double fd = (ep.f - em.f) / (2 * h[k]);
    EXPECT_NEAR(grad[k], fd, rel_tol * std::max(1.0, std::abs(fd))) << "d f / d z" << k;
    const Eigen::VectorXd cd = (ep.c - em.c) / (2 * h[k]);
    for (int i = 0; i < cd.size(); ++i) {
      EXPECT_NEAR(jac(i, k), cd[i], rel_tol * std::max(1.0, std::abs(cd[i])))
          << "d c" << i << " / d z" << k;
    }
  }
}

NmpcOptions Options(const esp::EnvelopeSpec& envelope) {
  NmpcOptions o;
  o.envelope = envelope;
  return o;
}

TEST(RnmpcNmpcProblem, ConstraintCountsPerModelAndMoveBlocking) {
  const esp::Model model;
  for (const auto& env : {esp::EnvelopeSpec::Standard(), esp::EnvelopeSpec::Tight()}) {
    Ensemble ens({1.0, 1.05, 0.95});
    NmpcOptions o = Options(env);
    o.tuning.Np = 8;
    o.tuning.Nc = 3;
    o.envelope_backoff_m = 0.4;
    NmpcProblem p(model, o, ens.raw);
    const int rows = std::isfinite(env.H_max_m) ? 3 : 2;  // H_max adds a head-cap row
    EXPECT_EQ(p.rows_per_step(), rows);
    EXPECT_EQ(p.num_variables(), 2 * 3);
    EXPECT_EQ(p.num_envelope_rows(), 3 * 8 * rows);
    EXPECT_EQ(p.num_constraints(), 2 * 3 + 3 * 8 * rows);
    EXPECT_EQ(p.envelope_row(2, 7, rows - 1), p.num_constraints() - 1);
    const Eigen::Vector2d u_base(40, 0.3), bias(-0.5, 0.01);
    p.SetSample(u_base, bias, Eigen::Vector2d(45, 1.3), 1,
                std::vector<Eigen::Vector2d>(3, Eigen::Vector2d::Zero()));
    for (auto& m : ens.owned) m->Reset({40, 0.3}, Eigen::Vector2d::Zero());
    Eigen::VectorXd z(6);
    z << 0.5, -0.01, 0.25, 0.02, -0.75, 0.005;
    nlp::NlpEvaluation e;
    ASSERT_TRUE(p.Evaluate(z, true, &e));
    // Every model saw the same inputs: u_base + bias + cumulative moves, held after Nc.
    for (const auto& m : ens.owned) {
      Eigen::Vector2d u = u_base + bias;
      for (int j = 0; j < 8; ++j) {
        if (j < 3) u += z.segment<2>(2 * j);
        EXPECT_NEAR(m->last_U(j, 0), u[0], 1e-12) << j;
        EXPECT_NEAR(m->last_U(j, 1), u[1], 1e-12) << j;
      }
    }
    // The input rows hold the commanded inputs relative to u_base (no bias), and the bounds.
    Eigen::VectorXd xl, xu, cl, cu;
    p.GetBounds(&xl, &xu, &cl, &cu);
    EXPECT_NEAR(e.c[4], z[0] + z[2] + z[4], 1e-12);
    EXPECT_DOUBLE_EQ(cl[0], 30.0 - 40.0);
    EXPECT_DOUBLE_EQ(cu[1], 0.58 - 0.3);
    EXPECT_DOUBLE_EQ(xu[0], 1.0);
    EXPECT_DOUBLE_EQ(xl[1], -0.03);
    // An envelope row equals the band margin of that model's prediction, recomputed here.
    const esp::Envelope envelope(model, env);
    Prediction pr;
    ens.owned[2]->Predict(ens.owned[2]->last_U, &pr, false);
    const double H = pr.Y(5, 0), q = pr.Y(5, 1);
    EXPECT_NEAR(e.c[p.envelope_row(2, 5, 0)], H - envelope.k_ut() * q * q - o.envelope_backoff_m,
                1e-9);
    EXPECT_NEAR(e.c[p.envelope_row(2, 5, 1)], envelope.k_dt() * q * q - H - o.envelope_backoff_m,
                1e-9);
  }
}

// The paper's constraint form (eq. y_limits) is the default: each model's envelope rows act on
// its own prediction, while only the cost carries the nominal's offset correction. The other
// forms shift the rows by the model's own or the nominal's correction, so the QP rows differ.
TEST(RnmpcNmpcProblem, DefaultConstraintFormIsThePapersAndTheFormsGiveDifferentRows) {
  const esp::Model model;
  EXPECT_EQ(NmpcOptions().constraint_correction, ConstraintCorrection::kNone);
  EXPECT_EQ(NmpcOptions().envelope_backoff_m, 0.0);
  EXPECT_EQ(ScenarioSpec::Builtin("2").constraint_correction, ConstraintCorrection::kNone);
  EXPECT_EQ(ScenarioSpec::Builtin("2").envelope_backoff_m, 0.0);
  const std::vector<Eigen::Vector2d> corr = {{1.5, -0.1}, {-2.0, 0.2}, {0.7, 0.05}};
  const int nominal = 1;
  const Eigen::Vector2d u_base(45, 0.35), r(60, 2.0);
  Eigen::VectorXd z(12);
  z << 0.5, -0.01, 0.25, 0.02, -0.75, 0.005, 1, 0.03, -0.2, -0.02, 0.1, 0.01;
  const esp::Envelope envelope(model, esp::EnvelopeSpec::Tight());
  std::map<ConstraintCorrection, nlp::NlpEvaluation> by_form;
  for (ConstraintCorrection form :
       {ConstraintCorrection::kNone, ConstraintCorrection::kOwn, ConstraintCorrection::kNominal}) {
    Ensemble ens({1.0, 1.1, 0.9});
    NmpcOptions o = Options(esp::EnvelopeSpec::Tight());
    o.constraint_correction = form;
    NmpcProblem p(model, o, ens.raw);
    for (auto& m : ens.owned) m->Reset({45, 0.35}, Eigen::Vector2d::Zero());
    p.SetSample(u_base, Eigen::Vector2d::Zero(), r, nominal, corr);
    nlp::NlpEvaluation e;
    ASSERT_TRUE(p.Evaluate(z, true, &e));
    double cost = 0;
    for (int m = 0; m < 3; ++m) {
      Prediction pr;
      ASSERT_TRUE(ens.owned[m]->Predict(ens.owned[m]->last_U, &pr, false));
      const Eigen::Vector2d shift = form == ConstraintCorrection::kNone  ? Eigen::Vector2d::Zero()
                                    : form == ConstraintCorrection::kOwn ? corr[m]
                                                                         : corr[nominal];
      for (int j = 0; j < 8; ++j) {
        const double H = pr.Y(j, 0) + shift[0], q = pr.Y(j, 1) + shift[1];
        EXPECT_NEAR(e.c[p.envelope_row(m, j, 0)], H - envelope.k_ut() * q * q, 1e-9);
        EXPECT_NEAR(e.c[p.envelope_row(m, j, 1)], envelope.k_dt() * q * q - H, 1e-9);
        EXPECT_NEAR(e.c[p.envelope_row(m, j, 2)], 115.0 - H, 1e-9);
        if (m != nominal) continue;
        // The cost: the corrected nominal against the set-point, whatever the form.
        for (int i = 0; i < 2; ++i) {
          const double err = (pr.Y(j, i) + corr[nominal][i] - r[i]) / o.y_scale[i];
          cost += o.tuning.Q[i] * err * err;
        }
      }
    }
    for (int j = 0; j < 6; ++j) {
      for (int i = 0; i < 2; ++i) cost += o.tuning.R[i] * std::pow(z[2 * j + i] / o.u_scale[i], 2);
    }
    EXPECT_NEAR(e.f, cost, 1e-9 * cost);
    ExpectDerivativesMatchCentralDifferences(&p, z, Eigen::VectorXd::Constant(12, 1e-6), 1e-5);
    by_form[form] = e;
  }
  // The cost does not depend on the form; the constraint rows (values and, through q_c, the
  // linearisation) do.
  EXPECT_DOUBLE_EQ(by_form[ConstraintCorrection::kNone].f, by_form[ConstraintCorrection::kOwn].f);
  const int env0 = 12;  // first envelope row (after the 2 Nc input rows)
  const auto rows = [&](ConstraintCorrection f) {
    return by_form[f].c.tail(by_form[f].c.size() - env0);
  };
  EXPECT_GT(
      (rows(ConstraintCorrection::kNone) - rows(ConstraintCorrection::kOwn)).cwiseAbs().maxCoeff(),
      0.5);
  EXPECT_GT((rows(ConstraintCorrection::kOwn) - rows(ConstraintCorrection::kNominal))
                .cwiseAbs()
                .maxCoeff(),
            0.5);
  EXPECT_GT((by_form[ConstraintCorrection::kNone].jac - by_form[ConstraintCorrection::kOwn].jac)
                .cwiseAbs()
                .maxCoeff(),
            1e-6);
}

TEST(RnmpcNmpcProblem, GradientsMatchCentralDifferencesAnalyticEnsemble) {
  const esp::Model model;
  Ensemble ens({1.0, 1.1, 0.9});
  NmpcProblem p(model, Options(esp::EnvelopeSpec::Tight()), ens.raw);
  for (auto& m : ens.owned) m->Reset({45, 0.35}, Eigen::Vector2d::Zero());
  std::vector<Eigen::Vector2d> corr = {{0.3, -0.02}, {-1.0, 0.05}, {0.5, 0.01}};
  p.SetSample(Eigen::Vector2d(45, 0.35), Eigen::Vector2d(0.2, -0.005), Eigen::Vector2d(60, 2.0), 0,
              corr);
  Eigen::VectorXd z(12);
  z << 0.5, -0.01, 0.25, 0.02, -0.75, 0.005, 1, 0.03, -0.2, -0.02, 0.1, 0.01;
  Eigen::VectorXd h = Eigen::VectorXd::Constant(12, 1e-5);
  for (int i = 1; i < 12; i += 2) h[i] = 1e-7;
  ExpectDerivativesMatchCentralDifferences(&p, z, h, 1e-6);
  // The Gauss-Newton Hessian is 2 (G'Wy G + Wu): symmetric positive definite.
  Eigen::MatrixXd H;
  ASSERT_TRUE(p.Hessian(z, 1.0, Eigen::VectorXd(), &H));
  EXPECT_LT((H - H.transpose()).norm(), 1e-12 * H.norm());
  EXPECT_EQ(H.llt().info(), Eigen::Success);
}

TEST(RnmpcNmpcProblem, GradientsMatchCentralDifferencesMechanistic) {
  const esp::Model model;
  esp::SimulatorOptions so;
  so.rtol = 1e-11;  // so that differences of 1e-4 Hz resolve the derivative
  so.atol = {1e-11, 1e-6, 1e-15};
  MechanisticPredictor mech(model, so);
  NmpcProblem p(model, Options(esp::EnvelopeSpec::Standard()), {&mech});
  mech.Reset({42, 0.3}, Eigen::Vector2d::Zero());
  p.SetSample(Eigen::Vector2d(42, 0.3), Eigen::Vector2d::Zero(), Eigen::Vector2d(50, 2.0), 0,
              {Eigen::Vector2d(0.1, 0.01)});
  Eigen::VectorXd z(12);
  z << 0.5, -0.01, 0.25, 0.02, -0.75, 0.005, 1, 0.03, -0.2, -0.02, 0.1, 0.01;
  Eigen::VectorXd h = Eigen::VectorXd::Constant(12, 1e-4);
  for (int i = 1; i < 12; i += 2) h[i] = 1e-6;
  // The sensitivities come from CVODES without sensitivity error control, and the differences
  // carry the integration error / h: agreement to ~2e-4 relative is what both can resolve
  // (mechanistic_predictor_test checks dY/dU itself; the analytic test above checks the
  // problem's chain rule to 1e-6).
  ExpectDerivativesMatchCentralDifferences(&p, z, h, 5e-4);
}

// Scaled distance |(a - b) / u_scale|_inf of two move vectors.
double ScaledDistance(const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                      const Eigen::Vector2d& s) {
  return ((a - b).array() / s.replicate(a.size() / 2, 1).array()).abs().maxCoeff();
}

void ExpectSqpAndIpoptAgree(NmpcProblem* p, const Eigen::VectorXd& z0,
                            const Eigen::Vector2d& u_scale, bool expect_active) {
  nlp::SqpSolver::Options so;
  so.max_iterations = 200;
  // Damped BFGS on the Lagrangian: it sees the envelope rows' curvature that Gauss-Newton
  // ignores, so it converges superlinearly to the tight agreement asked for here (the
  // Gauss-Newton SQP stalls at round-off near |dz| ~ 1e-6 relative; docs/rnmpc.md).
  so.hessian = nlp::SqpSolver::HessianMode::kBfgs;
  nlp::SqpSolver sqp(so);
  Eigen::VectorXd z_sqp = z0;
  nlp::SqpSolver::Summary s;
  sqp.Solve(p, &z_sqp, &s);
  ASSERT_EQ(s.status, nlp::SqpSolver::Status::kConverged) << s.message;

  nlp::IpoptBackend::Options io;
  io.tolerance = 1e-11;
  io.constraint_tolerance = 1e-10;
  nlp::IpoptBackend ipopt(io);
  Eigen::VectorXd z_ip = z0;
  nlp::IpoptBackend::Summary is;
  ipopt.Solve(p, &z_ip, &is);
  ASSERT_TRUE(is.IsSolutionUsable()) << is.message;
  EXPECT_LE(ScaledDistance(z_sqp, z_ip, u_scale), 1e-6)
      << "SQP " << z_sqp.transpose() << "\nIPOPT " << z_ip.transpose();
  EXPECT_LE(std::abs(s.f - is.f), 1e-6 * std::max(1.0, std::abs(is.f)));
  EXPECT_LE(is.max_violation, 1e-8);
  EXPECT_LE(s.max_violation, 1e-8);
  // Both sets of multipliers satisfy the KKT conditions at the SQP's point.
  nlp::KktResiduals r;
  ASSERT_TRUE(nlp::ComputeKktResiduals(p, z_sqp, s.y_constraints, s.y_bounds, &r));
  // (relative 1e-5: the mechanistic model's values carry the integrator's ~1e-8 error)
  EXPECT_LE(r.stationarity, 1e-5 * std::max(1.0, std::abs(s.f)));
  EXPECT_EQ(r.wrong_sign, 0.0);
  const double active = s.y_constraints.tail(p->num_envelope_rows()).cwiseAbs().maxCoeff();
  if (expect_active) {
    EXPECT_GT(active, 1e-6) << "no envelope row is active";
  }
  std::printf(
      "  SQP %d iterations %.2f ms, IPOPT %d iterations %d evaluations %.2f ms, "
      "|dz/u_scale| %.1e, max |y_env| %.3g\n",
      s.iterations, s.time_ms, is.iterations, is.evaluations, is.time_ms,
      ScaledDistance(z_sqp, z_ip, u_scale), active);
}

TEST(RnmpcNmpcProblem, SqpAndIpoptReachTheSameOptimumWithAnActiveEnvelopeRow) {
  if (!nlp::IpoptBackend::Available()) GTEST_SKIP() << "built without IPOPT";
  const esp::Model model;
  // Model gains 1.9-2.1 put the upthrust limit H >= k_ut q^2 near Zc ~ 0.5 (H/q^2 =
  // 11.1 (1 - Zc) / (s Zc) for these maps); the set-point (20 m, 4 m3/h) pulls Zc up into it,
  // so the band row of the most pessimistic model (s = 2.1) binds.
  Ensemble ens({2.0, 1.9, 2.1});
  NmpcOptions o = Options(esp::EnvelopeSpec::Standard());
  NmpcProblem p(model, o, ens.raw);
  for (auto& m : ens.owned) m->Reset({40, 0.48}, Eigen::Vector2d::Zero());
  p.SetSample(Eigen::Vector2d(40, 0.48), Eigen::Vector2d::Zero(), Eigen::Vector2d(20.0, 4.0), 0,
              std::vector<Eigen::Vector2d>(3, Eigen::Vector2d::Zero()));
  ExpectSqpAndIpoptAgree(&p, Eigen::VectorXd::Zero(p.num_variables()), o.u_scale, true);
}

TEST(RnmpcNmpcProblem, SqpAndIpoptReachTheSameOptimumOnAClosedLoopSample) {
  if (!nlp::IpoptBackend::Available()) GTEST_SKIP() << "built without IPOPT";
  // Scenario 2 (tight envelope) under NMPC_MM for a few samples after its first set-point
  // change; then the NLP of the last controller iteration is handed to both solvers.
  const esp::Model model;
  ScenarioSpec spec = ScenarioSpec::Builtin("2");
  spec.samples = 14;
  spec.setpoints.resize(2);  // SP1, then 49.4 m / 2.3 m3/h at k = 10
  NmpcOptions o;
  o.tuning = spec.tuning;
  o.envelope = spec.envelope;
  std::vector<std::unique_ptr<Predictor>> models;
  models.push_back(std::make_unique<MechanisticPredictor>(model));
  MultiModelNmpc nmpc(model, o, std::move(models));
  const ClosedLoopResult run = RunClosedLoop(model, spec, &nmpc);
  ASSERT_EQ(run.metrics.fallbacks, 0);
  ExpectSqpAndIpoptAgree(&nmpc.problem(), nmpc.initial_guess(), o.u_scale, false);
}

TEST(RnmpcNmpcProblem, MultiModelNmpcRunsOnIpopt) {
  if (!nlp::IpoptBackend::Available()) GTEST_SKIP() << "built without IPOPT";
  // NlpSolver::kIpopt: the same controller on the peer backend, a few samples after a
  // set-point change (IPOPT needs several times our SQP's mechanistic evaluations, so the run
  // is short):
  // no fallback, inputs within their limits, and the same first move as our SQP.
  const esp::Model model;
  ScenarioSpec spec = ScenarioSpec::Builtin("1");
  spec.samples = 3;
  spec.setpoints = {kSetpoint1, {1, 42.0, 1.5}};
  std::vector<ClosedLoopResult> runs;
  for (NlpSolver solver : {NlpSolver::kSqp, NlpSolver::kIpopt}) {
    NmpcOptions o;
    o.tuning = spec.tuning;
    o.envelope = spec.envelope;
    o.solver = solver;
    std::vector<std::unique_ptr<Predictor>> models;
    models.push_back(std::make_unique<MechanisticPredictor>(model));
    MultiModelNmpc nmpc(model, o, std::move(models));
    runs.push_back(RunClosedLoop(model, spec, &nmpc));
    EXPECT_EQ(runs.back().metrics.fallbacks, 0) << ToString(solver);
    EXPECT_EQ(runs.back().metrics.violation_samples, 0) << ToString(solver);
  }
  for (int k = 0; k < spec.samples; ++k) {
    const auto& a = runs[0].records[k].commanded;
    const auto& b = runs[1].records[k].commanded;
    // Our SQP stops at a scaled step of 1e-6, IPOPT at tol 1e-8: the moves agree closely.
    EXPECT_NEAR(a.f_Hz, b.f_Hz, 1e-3) << k;
    EXPECT_NEAR(a.zc, b.zc, 1e-4) << k;
  }
}

TEST(RnmpcNmpcProblem, SolverNamesRoundTrip) {
  NlpSolver s = NlpSolver::kSqp;
  EXPECT_TRUE(Parse("ipopt", &s));
  EXPECT_EQ(s, NlpSolver::kIpopt);
  EXPECT_STREQ(ToString(s), "ipopt");
  EXPECT_TRUE(Parse(ToString(NlpSolver::kSqp), &s));
  EXPECT_EQ(s, NlpSolver::kSqp);
  EXPECT_FALSE(Parse("IPOPT ", &s));
  EXPECT_EQ(s, NlpSolver::kSqp);
}

// A back-off table shifts exactly the rows of its limit and step by exactly b[c][j] (plus the
// scalar back-off, on every row), for every model, and nothing else: the input rows, the cost
// and every Jacobian row stay as they are.
TEST(RnmpcNmpcProblem, BackoffTableShiftsExactlyItsRowsByItsValues) {
  const esp::Model model;
  const std::vector<Eigen::Vector2d> corr(3, Eigen::Vector2d::Zero());
  Eigen::VectorXd z(12);
  z << 0.5, -0.01, 0.25, 0.02, -0.75, 0.005, 1, 0.03, -0.2, -0.02, 0.1, 0.01;
  const auto evaluate = [&](const NmpcOptions& o) {
    Ensemble ens({1.0, 1.1, 0.9});
    NmpcProblem p(model, o, ens.raw);
    for (auto& m : ens.owned) m->Reset({45, 0.35}, Eigen::Vector2d::Zero());
    p.SetSample(Eigen::Vector2d(45, 0.35), Eigen::Vector2d::Zero(), Eigen::Vector2d(60, 2), 0,
                corr);
    nlp::NlpEvaluation e;
    EXPECT_TRUE(p.Evaluate(z, true, &e));
    return std::make_pair(e, p.envelope_row(0, 0, 0));
  };
  NmpcOptions plain = Options(esp::EnvelopeSpec::Tight());
  NmpcOptions shifted = plain;
  shifted.envelope_backoff_m = 0.25;
  // upthrust: 8 steps; downthrust: 3 values (steps 3.. reuse the last); H_max: none.
  shifted.backoff_table.meters[0] = {1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5};
  shifted.backoff_table.meters[1] = {0.1, 0.2, 0.7};
  const auto [a, first] = evaluate(plain);
  const auto [b, first_b] = evaluate(shifted);
  ASSERT_EQ(first, first_b);
  EXPECT_DOUBLE_EQ(a.f, b.f);
  EXPECT_TRUE(a.c.head(first).isApprox(b.c.head(first)));
  EXPECT_TRUE(a.jac.isApprox(b.jac));
  const double down[8] = {0.1, 0.2, 0.7, 0.7, 0.7, 0.7, 0.7, 0.7};
  for (int m = 0; m < 3; ++m) {
    for (int j = 0; j < 8; ++j) {
      const int row = first + (m * 8 + j) * 3;
      EXPECT_NEAR(a.c[row] - b.c[row], 0.25 + shifted.backoff_table.meters[0][j], 1e-12);
      EXPECT_NEAR(a.c[row + 1] - b.c[row + 1], 0.25 + down[j], 1e-12);
      EXPECT_NEAR(a.c[row + 2] - b.c[row + 2], 0.25, 1e-12);
    }
  }
  NmpcOptions bad = plain;
  bad.backoff_table.meters[2] = {0.1, -0.1};
  std::string error;
  EXPECT_FALSE(bad.IsValid(&error));
  EXPECT_NE(error.find("backoff_m.H_max[1]"), std::string::npos) << error;
}

}  // namespace
}  // namespace srmpc::rnmpc
