// The general SQP on the 12 Hock-Schittkowski problems of tests/data/qp/hs_nlp.json, from the
// book's start points: objective and solution to 1e-6 of the published optima, and the KKT
// conditions recomputed independently at the returned point with the reported multipliers.
// The expressions are parsed by the SR engine's infix parser and differentiated by its
// interpreter (forward-mode Jets); the Hessian is the solver's damped BFGS. When IPOPT is
// available it solves the same problems as a cross-check of the optima.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/test_util.h"
#include "srmpc/nlp/ipopt_backend.h"
#include "srmpc/nlp/sqp_solver.h"
#include "srmpc/sr_engine/interpreter.h"
#include "srmpc/sr_engine/parser.h"

namespace srmpc::nlp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct HsCase {
  std::string name;
  int n = 0;
  std::string f;
  std::vector<std::string> ineq, eq;
  Eigen::VectorXd lower, upper, x0, x_opt;
  double f_opt = 0;
};

// f, then g_i >= 0 rows, then h_i = 0 rows, all parsed over x[0] .. x[n-1].
class HsProblem : public NlpProblem {
 public:
  explicit HsProblem(const HsCase& c) : c_(c) {
    std::vector<std::string> names;
    for (int i = 0; i < c.n; ++i) names.push_back("x[" + std::to_string(i) + "]");
    f_ = sr::ParseInfix(c.f, names);
    for (const auto& g : c.ineq) rows_.push_back(sr::ParseInfix(g, names));
    for (const auto& h : c.eq) rows_.push_back(sr::ParseInfix(h, names));
  }
  int num_variables() const override { return c_.n; }
  int num_constraints() const override { return static_cast<int>(rows_.size()); }
  void GetBounds(Eigen::VectorXd* xl, Eigen::VectorXd* xu, Eigen::VectorXd* cl,
                 Eigen::VectorXd* cu) const override {
    *xl = c_.lower;
    *xu = c_.upper;
    const int m = num_constraints(), mi = static_cast<int>(c_.ineq.size());
    cl->setZero(m);
    cu->setZero(m);
    cu->head(mi).setConstant(kInf);
  }
  bool Evaluate(const Eigen::VectorXd& x, bool with_derivatives, NlpEvaluation* out) override {
    const int n = c_.n, m = num_constraints();
    out->c.resize(m);
    if (!with_derivatives) {
      out->f = sr::EvaluateRow(f_, x.data());
      for (int i = 0; i < m; ++i) out->c[i] = sr::EvaluateRow(rows_[i], x.data());
      return true;
    }
    out->grad.resize(n);
    out->jac.resize(m, n);
    out->f = sr::ValueAndGradient(f_, x.data(), n, out->grad.data());
    Eigen::VectorXd g(n);
    for (int i = 0; i < m; ++i) {
      out->c[i] = sr::ValueAndGradient(rows_[i], x.data(), n, g.data());
      out->jac.row(i) = g.transpose();
    }
    return true;
  }

 private:
  HsCase c_;
  sr::Expression f_;
  std::vector<sr::Expression> rows_;
};

Eigen::VectorXd Vec(const nlohmann::json& a, double null_value) {
  Eigen::VectorXd v(a.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    v[i] = a[i].is_null() ? null_value : a[i].get<double>();
  return v;
}

std::filesystem::path HsFile() { return srmpc::test::TestDataFile("qp/hs_nlp.json"); }

std::vector<HsCase> LoadCases() {
  std::ifstream in(HsFile());
  const nlohmann::json j = nlohmann::json::parse(in);
  std::vector<HsCase> cases;
  for (const auto& p : j.at("problems")) {
    HsCase c;
    c.name = p.at("name");
    c.n = p.at("n");
    c.f = p.at("f");
    c.ineq = p.at("ineq").get<std::vector<std::string>>();
    c.eq = p.at("eq").get<std::vector<std::string>>();
    c.lower = Vec(p.at("lower"), -kInf);
    c.upper = Vec(p.at("upper"), kInf);
    c.x0 = Vec(p.at("x0"), 0);
    c.x_opt = Vec(p.at("x_opt"), 0);
    c.f_opt = p.at("f_opt");
    cases.push_back(c);
  }
  return cases;
}

TEST(NlpHs, SqpSolvesAllTwelveProblemsToTheirOptima) {
  SRMPC_ASSERT_DATA_FILE(HsFile());
  const std::vector<HsCase> cases = LoadCases();
  ASSERT_EQ(cases.size(), 12u);
  for (const HsCase& c : cases) {
    SCOPED_TRACE(c.name);
    HsProblem problem(c);
    Eigen::VectorXd x = c.x0;
    SqpSolver solver;
    SqpSolver::Summary s;
    solver.Solve(&problem, &x, &s);
    EXPECT_EQ(s.status, SqpSolver::Status::kConverged) << s.message;
    EXPECT_TRUE(s.IsSolutionUsable());
    // The published optima carry 9-10 significant digits (HS71's f_opt 8), hence relative 1e-6.
    EXPECT_LE(std::abs(s.f - c.f_opt), 1e-6 * std::max(1.0, std::abs(c.f_opt)))
        << "f " << s.f << " vs " << c.f_opt;
    // Each of these optima is unique (HS40's sign-flipped twins (x0, x1, -x2, -x3) are not
    // reachable from its positive start without crossing a worse region; the test would say).
    EXPECT_LE((x - c.x_opt).lpNorm<Eigen::Infinity>(),
              1e-6 * std::max(1.0, c.x_opt.lpNorm<Eigen::Infinity>()))
        << "x " << x.transpose() << " vs " << c.x_opt.transpose();
    // KKT recomputed from scratch at x with the summary's multipliers.
    KktResiduals r;
    ASSERT_TRUE(ComputeKktResiduals(&problem, x, s.y_constraints, s.y_bounds, &r));
    EXPECT_LE(r.stationarity, 1e-7);
    EXPECT_LE(r.max_violation, 1e-8);
    EXPECT_LE(r.complementarity, 1e-7);
    EXPECT_EQ(r.wrong_sign, 0.0);
    EXPECT_LT(s.iterations, 100);
    std::printf(
        "  %-6s SQP iterations %3d, evaluations %3d, QP iterations %3d, |f - f*| %.1e, "
        "%.2f ms\n",
        c.name.c_str(), s.iterations, s.evaluations, s.qp_iterations, std::abs(s.f - c.f_opt),
        s.time_ms);
  }
}

TEST(NlpHs, IpoptAgreesOnTheOptima) {
  SRMPC_ASSERT_DATA_FILE(HsFile());
  if (!IpoptBackend::Available()) GTEST_SKIP() << "built without IPOPT";
  IpoptBackend::Options io;
  io.tolerance = 1e-10;
  io.constraint_tolerance = 1e-10;
  IpoptBackend ipopt(io);
  for (const HsCase& c : LoadCases()) {
    SCOPED_TRACE(c.name);
    HsProblem problem(c);
    Eigen::VectorXd x_sqp = c.x0, x_ip = c.x0;
    SqpSolver::Summary s;
    SqpSolver().Solve(&problem, &x_sqp, &s);
    IpoptBackend::Summary is;
    ipopt.Solve(&problem, &x_ip, &is);
    ASSERT_TRUE(is.IsSolutionUsable()) << is.message;
    EXPECT_LE(std::abs(s.f - is.f), 1e-6 * std::max(1.0, std::abs(is.f)));
    EXPECT_LE((x_sqp - x_ip).lpNorm<Eigen::Infinity>(),
              1e-6 * std::max(1.0, x_ip.lpNorm<Eigen::Infinity>()));
    // IPOPT's multipliers in our sign convention satisfy the same KKT conditions.
    KktResiduals r;
    ASSERT_TRUE(ComputeKktResiduals(&problem, x_ip, is.y_constraints, is.y_bounds, &r));
    EXPECT_LE(r.stationarity, 1e-6);
    EXPECT_LE(r.wrong_sign, 1e-6);
  }
}

}  // namespace
}  // namespace srmpc::nlp
