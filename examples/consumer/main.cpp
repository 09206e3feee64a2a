// The consumer example of docs/install.md: fits y = x0*x1 + x2 on 200 rows with srmpc's
// symbolic regression and solves a small QP, using only the installed headers and libraries.
#include <cmath>
#include <cstdio>
#include <vector>

#include <Eigen/Core>

#include "srmpc/common/random.h"
#include "srmpc/qp/solver.h"
#include "srmpc/sr_engine/dataset.h"
#include "srmpc/sr_engine/expression.h"
#include "srmpc/sr_engine/interpreter.h"
#include "srmpc/sr_engine/options.h"
#include "srmpc/sr_engine/search.h"

namespace {

// Rows of (x0, x1, x2) uniform in [-2, 2] and y = x0*x1 + x2.
srmpc::sr::Dataset MakeData(int rows, unsigned seed) {
  srmpc::Rng rng(seed);
  std::vector<std::vector<double>> x(3, std::vector<double>(rows));
  std::vector<double> y(rows);
  for (int i = 0; i < rows; ++i) {
    for (auto& column : x) column[i] = -2.0 + 4.0 * rng.Uniform();
    y[i] = x[0][i] * x[1][i] + x[2][i];
  }
  return srmpc::sr::MakeDataset(x, y);
}

}  // namespace

int main() {
  // --- symbolic regression ---------------------------------------------------------------
  const srmpc::sr::Dataset train = MakeData(200, 1);
  srmpc::sr::SearchOptions options;
  options.seed = 7;
  options.populations = 6;
  options.ncycles_per_iteration = 60;
  options.niterations = 30;
  options.maxsize = 15;
  options.early_stop_condition = 1e-24;
  srmpc::sr::RunControl control;
  control.threads = 2;
  const srmpc::sr::SearchResult result = srmpc::sr::RunSearch(train, options, control);
  const srmpc::sr::Member* best = nullptr;  // lowest loss on the front
  for (const auto& m : result.front) {
    if (!best || m.loss < best->loss) best = &m;
  }
  if (!best) {
    std::printf("sr: empty front\n");
    return 1;
  }
  const srmpc::sr::Dataset test = MakeData(200, 2);
  double mse = 0;
  for (std::int64_t i = 0; i < test.rows; ++i) {
    const std::vector<double> row = test.Row(i);
    const double e = srmpc::sr::EvaluateRow(best->expr, row.data()) - test.y[i];
    mse += e * e / static_cast<double>(test.rows);
  }
  std::printf("sr status: %s, %d iterations\n", srmpc::sr::ToString(result.summary.status),
              result.summary.iterations);
  std::printf("sr best: %s (complexity %d, train loss %.3g, test mse %.3g)\n",
              srmpc::sr::ToInfix(best->expr, train.feature_names).c_str(), best->complexity,
              best->loss, mse);
  std::printf("sr exact: %s\n", mse < 1e-20 ? "yes" : "no");

  // --- QP: min 1/2 x'Px + q'x  s.t.  1 <= x0 + x1 <= 1, 0 <= x0 <= 0.7, 0 <= x1 <= 0.7 -------
  Eigen::MatrixXd P(2, 2), A(3, 2);
  P << 4, 1, 1, 2;
  A << 1, 1, 1, 0, 0, 1;
  Eigen::VectorXd q(2), l(3), u(3);
  q << 1, 1;
  l << 1, 0, 0;
  u << 1, 0.7, 0.7;
  srmpc::qp::Solver solver;
  solver.Setup(P, q, A, l, u);
  solver.Solve();
  const auto& info = solver.info();
  const auto& x = solver.solution().x;
  std::printf("qp status: %s, x = [%.6f, %.6f], objective %.6f, %d iterations\n",
              srmpc::qp::ToString(info.status), x[0], x[1], info.objective, info.iterations);
  const bool qp_ok =
      info.status == srmpc::qp::Status::kSolved && std::abs(info.objective - 1.88) < 1e-9;
  return (mse < 1e-20 && qp_ok) ? 0 : 1;
}
