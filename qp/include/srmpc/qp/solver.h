// srmpc::qp::Solver — a dense dual active-set (Goldfarb–Idnani) QP solver with an OSQP-shaped
// lifecycle, for the small QPs of the controller's SQP loop.
//
//   minimize 1/2 x'Px + q'x   subject to   l <= A x <= u
//
// P symmetric positive semidefinite (n x n), A (m x n), bounds may be +-infinity, l_i = u_i makes
// row i an equality. When P is singular (LP-like problems) a proximal outer loop makes every
// inner QP strictly convex. Lifecycle:
//
//   Solver s;  s.Setup(P, q, A, l, u, settings);   // allocates every workspace
//   s.Solve();                                      // never allocates, never throws
//   s.Update(q, l, u);  s.Solve();                  // hot start from the previous working set
//   s.Update(P, A);     s.Solve();                  // same dimensions, refactorizes
//   s.WarmStart(x, y[, working_set]);               // seed the next Solve()
//
// Misuse (dimension mismatch, invalid settings, l > u, NaN data) throws srmpc::Error from
// Setup/Update/WarmStart; the algorithm's outcome is always reported in Info.
#pragma once

#include <memory>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "srmpc/qp/settings.h"
#include "srmpc/qp/types.h"

namespace srmpc::qp {

class Solver {
 public:
  Solver();
  ~Solver();
  Solver(Solver&&) noexcept;
  Solver& operator=(Solver&&) noexcept;

  // Copies the data, equilibrates it, checks convexity and factorizes. `soft_rows` lists the
  // rows of A whose bounds may be violated at the exact L1 price Settings::elastic_weight
  // (elastic mode). Only the upper triangle of P is read.
  void Setup(const Eigen::MatrixXd& P, const Eigen::VectorXd& q, const Eigen::MatrixXd& A,
             const Eigen::VectorXd& l, const Eigen::VectorXd& u, const Settings& settings = {},
             std::span<const int> soft_rows = {});

  // Solves from the current working set (empty on a cold start). Returns info().status.
  Status Solve();

  // New vectors, same matrices: keeps the factorization, so the next Solve() is a hot start.
  void Update(const Eigen::VectorXd& q, const Eigen::VectorXd& l, const Eigen::VectorXd& u);
  // New matrix values, same dimensions: re-equilibrates and refactorizes; the working set is
  // kept and re-applied by the next Solve().
  void Update(const Eigen::MatrixXd& P, const Eigen::MatrixXd& A);

  // Seeds the next Solve(). The working set is taken from the signs of y (y_i > 0: upper,
  // y_i < 0: lower); x is the first proximal centre when P is singular.
  void WarmStart(const Eigen::VectorXd& x, const Eigen::VectorXd& y);
  // As above with an explicit working set (e.g. Solution::working_set of the last SQP step).
  void WarmStart(const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                 const std::vector<RowState>& working_set);
  // Forgets the working set: the next Solve() is a cold start.
  void ColdStart();

  const Solution& solution() const;
  const Info& info() const;
  const Settings& settings() const;
  int num_variables() const;
  int num_constraints() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace srmpc::qp
