// Results of srmpc::qp::Solver: the status enum, the primal/dual solution with its working set,
// and the Info summary. Sign convention of the duals follows OSQP: y_i > 0 when the upper bound
// of row i is active, y_i < 0 when the lower bound is active, so that P x + q + A' y = 0.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace srmpc::qp {

enum class Status {
  kNotRun,            // Solve() has not been called since Setup()/Update()
  kSolved,            // KKT conditions hold within the tolerances
  kSolvedInaccurate,  // a working set was found but the residuals exceed the tolerances
  kPrimalInfeasible,  // Info::primal_certificate proves that no x satisfies l <= Ax <= u
  kDualInfeasible,    // unbounded below; Info::dual_certificate is a descent ray
  kNonConvex,         // P has a negative eigenvalue
  kIterationLimit,    // Settings::max_iter or max_prox_iter reached
  kTimeLimit,         // Settings::time_limit_s reached; x, y hold the best iterate
  kNumericalError,    // factorization failed or a NaN appeared
  kIllConditioned,    // the data are too badly scaled to decide: the kernel's infeasibility
                      // certificate did not verify in the original units (none is reported)
};

// Short lower-case name, e.g. "solved", "primal_infeasible".
const char* ToString(Status status);

// True for kSolved (and kSolvedInaccurate, whose x is feasible within eps_primal).
inline bool IsSolutionUsable(Status s) {
  return s == Status::kSolved || s == Status::kSolvedInaccurate;
}

// Per-row membership of the working set (what the next Solve can hot start from).
enum class RowState : std::int8_t {
  kInactive = 0,
  kLower = -1,    // a_i'x = l_i is in the working set
  kUpper = 1,     // a_i'x = u_i is in the working set
  kEquality = 2,  // l_i = u_i and the row is in the working set as an equality
};

struct Solution {
  Eigen::VectorXd x;                  // primal solution, size n
  Eigen::VectorXd y;                  // duals, size m (OSQP sign convention)
  std::vector<RowState> working_set;  // size m
  Eigen::VectorXd elastic_slack;      // size m: violation allowed on soft rows (0 elsewhere)
};

struct Info {
  Status status = Status::kNotRun;
  const char* message = "Solve() was not called";  // static string, never owned
  int iterations = 0;            // active-set changes (adds + drops) in the last Solve()
  int prox_iterations = 0;       // outer proximal iterations (0 when P is positive definite)
  double objective = 0.0;        // 1/2 x'Px + q'x of the user's problem (no penalty, no constant)
  double elastic_penalty = 0.0;  // elastic_weight * sum of slacks (0 without soft rows)
  double primal_residual = 0.0;  // max_i violation of l_i <= a_i'x <= u_i (user units)
  double dual_residual = 0.0;    // |P x + q + A' y|_inf (user units)
  double solve_time_s = 0.0;     // wall time of the last Solve()
  double setup_time_s = 0.0;     // wall time of the last Setup() / Update(P, A)
  bool proximal = false;         // whether the proximal outer loop was used
  // Every certificate is verified in the original units before it is reported (else the status
  // is kIllConditioned): sums within 1e-6 of the magnitude of their terms.
  // kPrimalInfeasible: y with A'y = 0 and u'max(y,0) + l'min(y,0) < 0 (size m, |y|_inf = 1).
  Eigen::VectorXd primal_certificate;
  // kDualInfeasible: d with P d = 0, q'd < 0 and A d in the recession cone of [l, u]
  // (size n, |d|_inf = 1).
  Eigen::VectorXd dual_certificate;

  bool IsSolutionUsable() const { return qp::IsSolutionUsable(status); }
  // One line: status, message, iterations, residuals and time.
  std::string BriefReport() const;
};

}  // namespace srmpc::qp
