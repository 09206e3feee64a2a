// The 36 small Maros–Mészáros problems of tests/data/qp/maros_meszaros: status solved, objective
// (plus r) within 1e-6 max(1, |reference|), scaled constraint violation <= 1e-7, and the KKT
// conditions of the returned (x, y) checked independently of the solver.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "srmpc/qp/problem_io.h"
#include "srmpc/qp/solver.h"

namespace srmpc::qp {
namespace {

std::vector<std::string> ProblemNames() {
  return {"CVXQP1_S", "CVXQP2_S", "CVXQP3_S", "DPKLO1",   "DUAL1",    "DUAL2",
          "DUAL3",    "DUAL4",    "DUALC1",   "DUALC2",   "DUALC5",   "DUALC8",
          "GENHS28",  "HS118",    "HS21",     "HS268",    "HS35",     "HS35MOD",
          "HS51",     "HS52",     "HS53",     "HS76",     "KSIP",     "LOTSCHD",
          "QADLITTL", "QAFIRO",   "QISRAEL",  "QPCBLEND", "QPCBOEI2", "QPTEST",
          "QRECIPE",  "QSCAGR7",  "QSHARE2B", "S268",     "TAME",     "ZECEVIC2"};
}

class MarosMeszaros : public ::testing::TestWithParam<std::string> {};

TEST_P(MarosMeszaros, QpSolvesToReference) {
  const auto path = test::TestDataFile("qp/maros_meszaros/" + GetParam() + ".json");
  SRMPC_ASSERT_DATA_FILE(path);
  const Problem p = ReadProblemJson(path);
  ASSERT_TRUE(p.reference_objective.has_value());
  Solver solver;
  solver.Setup(p.P, p.q, p.A, p.l, p.u);
  const Status status = solver.Solve();
  const Solution& s = solver.solution();
  ASSERT_EQ(status, Status::kSolved) << ToString(status) << ": " << solver.info().message;
  // Objective computed here, not taken from Info.
  const double obj = 0.5 * s.x.dot(p.P * s.x) + p.q.dot(s.x) + p.r;
  const double ref = *p.reference_objective;
  EXPECT_LE(std::abs(obj - ref), 1e-6 * std::max(1.0, std::abs(ref)))
      << "objective " << obj << " reference " << ref;
  EXPECT_LE(ScaledConstraintViolation(p.A, p.l, p.u, s.x), 1e-7);
  // Dual sign and complementarity: y_i > 0 only at the upper bound, y_i < 0 only at the lower.
  const Eigen::VectorXd ax = p.A * s.x;
  const double ynorm = std::max(1.0, s.y.lpNorm<Eigen::Infinity>());
  for (int i = 0; i < p.A.rows(); ++i) {
    const double tol = 1e-6 * std::max({1.0, std::abs(ax[i])});
    if (s.y[i] > 1e-9 * ynorm) {
      EXPECT_NEAR(ax[i], p.u[i], tol) << "row " << i;
    }
    if (s.y[i] < -1e-9 * ynorm) {
      EXPECT_NEAR(ax[i], p.l[i], tol) << "row " << i;
    }
  }
  // Stationarity relative to the size of the terms.
  const Eigen::VectorXd px = p.P * s.x, aty = p.A.transpose() * s.y;
  const double scale = std::max({1.0, px.lpNorm<Eigen::Infinity>(), p.q.lpNorm<Eigen::Infinity>(),
                                 aty.lpNorm<Eigen::Infinity>()});
  EXPECT_LE((px + p.q + aty).lpNorm<Eigen::Infinity>(), 1e-6 * scale);
}

INSTANTIATE_TEST_SUITE_P(QpMarosMeszaros, MarosMeszaros, ::testing::ValuesIn(ProblemNames()),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace srmpc::qp
