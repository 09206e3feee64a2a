// Reading QPs in the JSON format of docs/formats.md, "QP problem JSON" (the Maros–Mészáros
// conversions in tests/data/qp/): triplet P (upper triangle), triplet A, null bounds for
// +-infinity, a constant r and an optional reference optimum. Used by `srmpc qp`, the tests and
// the benchmarks.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace srmpc::qp {

struct Problem {
  std::string name;
  Eigen::MatrixXd P;  // symmetric, n x n
  Eigen::VectorXd q;
  double r = 0.0;                             // constant added to the objective
  Eigen::MatrixXd A;                          // m x n
  Eigen::VectorXd l;                          // -inf where the file has null
  Eigen::VectorXd u;                          // +inf where the file has null
  std::optional<double> reference_objective;  // includes r
};

// Largest problem a file may declare: the solver is dense, so n and m are checked before any
// matrix is allocated (n x n and m x n doubles).
inline constexpr int kMaxProblemVariables = 5000;
inline constexpr int kMaxProblemConstraints = 50000;
inline constexpr long long kMaxProblemMatrixEntries = 50'000'000;  // n * (n + m)

// Throws srmpc::Error naming the file and the field on a syntax error, a missing or mistyped
// field, an index out of range, a dimension mismatch or a declared size above the limits.
Problem ReadProblemJson(const std::filesystem::path& path);
// The same from a parsed document; `source` names it in messages.
Problem ProblemFromJson(const nlohmann::json& j, const std::string& source);

// max_i of the violation of l_i <= a_i'x <= u_i divided by max(1, |bound_i|, sum_j |A_ij x_j|):
// the "scaled constraint violation" the Maros–Mészáros acceptance test uses.
double ScaledConstraintViolation(const Eigen::MatrixXd& A, const Eigen::VectorXd& l,
                                 const Eigen::VectorXd& u, const Eigen::VectorXd& x);

}  // namespace srmpc::qp
