// Ruiz equilibration of the QP data (as in OSQP): diagonal D (variables) and E (rows) and a
// cost factor c such that the scaled problem
//   min c (1/2 x̄'(D P D) x̄ + (D q)'x̄)  s.t.  E l <= (E A D) x̄ <= E u,   x = D x̄
// has rows and columns of [P A'; A 0] with infinity norms near 1. Duals map back as y = E ȳ / c.
#pragma once

#include <algorithm>

#include <Eigen/Core>

namespace srmpc::qp::internal {

// The norms and factors of the sweeps, kept between calls so that a solver re-scaling the same
// dimensions (the SQP's QP at every iteration) does not allocate.
struct ScalingWorkspace {
  Eigen::VectorXd p_col;  // |P(:, j)|
  Eigen::VectorXd a_col;  // |A(:, j)|
  Eigen::VectorXd a_row;  // |A(i, :)|
  Eigen::VectorXd d, e;   // one sweep's column and row factors

  double Column(Eigen::Index j) const { return std::max(p_col[j], a_col[j]); }
};

struct Scaling {
  Eigen::VectorXd D;  // variables
  Eigen::VectorXd E;  // rows
  double c = 1.0;     // cost
  ScalingWorkspace workspace;
};

// Computes the scaling of (P, A, q) with `iterations` Ruiz sweeps (0 gives the identity) and
// writes the scaled matrices Ps = c D P D and As = E A D. Allocates only when the dimensions
// grow.
void ComputeScaling(const Eigen::MatrixXd& P, const Eigen::MatrixXd& A, const Eigen::VectorXd& q,
                    int iterations, Scaling* scaling, Eigen::MatrixXd* Ps, Eigen::MatrixXd* As);

}  // namespace srmpc::qp::internal
