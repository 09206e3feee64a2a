#include "srmpc/qp/problem_io.h"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>

#include "srmpc/common/error.h"
#include "srmpc/common/json_io.h"
#include "srmpc/common/json_reader.h"

namespace srmpc::qp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A vector of `size` finite numbers; null entries become `null_value` (NaN: nulls not allowed).
Eigen::VectorXd ReadVector(const JsonReader& problem, const std::string& key, int size,
                           double null_value) {
  const JsonReader a = problem.Array(key);
  if (static_cast<int>(a.size()) != size) {
    a.Fail("has " + std::to_string(a.size()) + " entries, expected " + std::to_string(size));
  }
  Eigen::VectorXd v(size);
  for (int i = 0; i < size; ++i) {
    const JsonReader entry = a[static_cast<std::size_t>(i)];
    if (!entry.json().is_null()) {
      v[i] = entry.AsFiniteNumber();
    } else if (std::isnan(null_value)) {
      entry.Fail("must be a finite number (got null)");
    } else {
      v[i] = null_value;
    }
  }
  return v;
}

// Triplets {i, j, x} into a dense rows x cols matrix; `symmetric` mirrors entries and rejects
// entries below the diagonal (the format stores the upper triangle).
Eigen::MatrixXd ReadTriplets(const JsonReader& problem, const std::string& key, int rows, int cols,
                             bool symmetric) {
  const JsonReader t = problem.Object(key);
  const JsonReader ti = t.Array("i"), tj = t.Array("j"), tx = t.Array("x");
  if (ti.size() != tj.size() || ti.size() != tx.size()) {
    t.Fail("i, j and x have different lengths");
  }
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(rows, cols);
  for (std::size_t k = 0; k < ti.size(); ++k) {
    const auto r = static_cast<Eigen::Index>(ti[k].AsInteger(0, rows - 1));
    const auto c = static_cast<Eigen::Index>(tj[k].AsInteger(0, cols - 1));
    const double x = tx[k].AsFiniteNumber();
    if (symmetric && r > c) {
      ti[k].Fail("is below the diagonal (j = " + std::to_string(c) +
                 "): the format stores the upper triangle");
    }
    M(r, c) += x;
    if (symmetric && r != c) M(c, r) += x;
  }
  return M;
}

void CheckDimensions(const JsonReader& problem, int n, int m) {
  if (n > kMaxProblemVariables || m > kMaxProblemConstraints ||
      static_cast<long long>(n) * (n + m) > kMaxProblemMatrixEntries) {
    problem.Fail("n = " + std::to_string(n) + " and m = " + std::to_string(m) +
                 " are outside the limits (n <= " + std::to_string(kMaxProblemVariables) +
                 ", m <= " + std::to_string(kMaxProblemConstraints) +
                 ", n (n + m) <= " + std::to_string(kMaxProblemMatrixEntries) + ")");
  }
}

}  // namespace

Problem ReadProblemJson(const std::filesystem::path& path) {
  Problem p = ProblemFromJson(ReadJsonFile(path), path.string());
  if (p.name.empty()) p.name = path.stem().string();
  return p;
}

Problem ProblemFromJson(const nlohmann::json& j, const std::string& where) {
  const JsonReader problem(j, where);
  problem.RequireObject();
  Problem p;
  p.name = problem.String("name", "");
  const int n = problem.Int("n", 0, std::numeric_limits<int>::max());
  const int m = problem.Int("m", 0, std::numeric_limits<int>::max());
  CheckDimensions(problem, n, m);
  if (problem.Int("index_base", 0, 0, std::numeric_limits<int>::max()) != 0) {
    problem.Fail("index_base", "must be 0");
  }
  p.P = ReadTriplets(problem, "P", n, n, /*symmetric=*/true);
  p.q = ReadVector(problem, "q", n, std::nan(""));
  p.r = problem.FiniteNumber("r", 0.0);
  p.A = ReadTriplets(problem, "A", m, n, /*symmetric=*/false);
  p.l = ReadVector(problem, "l", m, -kInf);
  p.u = ReadVector(problem, "u", m, kInf);
  for (int i = 0; i < m; ++i) {
    if (p.l[i] > p.u[i]) {
      problem.Fail("l[" + std::to_string(i) + "]", "must be <= u[" + std::to_string(i) + "] (" +
                                                       std::to_string(p.l[i]) + " > " +
                                                       std::to_string(p.u[i]) + ")");
    }
  }
  if (const auto ref = problem.Find("reference_objective"); ref && !ref->json().is_null()) {
    p.reference_objective = ref->AsFiniteNumber();
  }
  return p;
}

double ScaledConstraintViolation(const Eigen::MatrixXd& A, const Eigen::VectorXd& l,
                                 const Eigen::VectorXd& u, const Eigen::VectorXd& x) {
  double worst = 0.0;
  for (int i = 0; i < A.rows(); ++i) {
    const double ax = A.row(i).dot(x);
    const double mag = (A.row(i).transpose().array() * x.array()).abs().sum();
    if (ax < l[i]) worst = std::max(worst, (l[i] - ax) / std::max({1.0, std::abs(l[i]), mag}));
    if (ax > u[i]) worst = std::max(worst, (ax - u[i]) / std::max({1.0, std::abs(u[i]), mag}));
  }
  return worst;
}

}  // namespace srmpc::qp
