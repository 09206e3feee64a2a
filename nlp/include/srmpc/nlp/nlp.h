// A dense nonlinear program, the common language of our SQP (sqp_solver.h) and the IPOPT peer
// backend (ipopt_backend.h):
//
//   minimize f(x)   subject to   x_lower <= x <= x_upper,   c_lower <= c(x) <= c_upper
//
// with n variables and m constraints; +-infinity marks an absent bound and c_lower[i] ==
// c_upper[i] makes row i an equality. Multipliers follow the OSQP sign convention of srmpc::qp:
// y_i > 0 when an upper bound is active, y_i < 0 when a lower one is, so that a KKT point has
//   grad f(x) + J(x)' y_c + y_x = 0.
// One Evaluate call returns values and (optionally) first derivatives together because the
// problems we care about (the MPC problem) get all of them from one model simulation.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace srmpc::nlp {

// What a problem can say about second derivatives.
enum class NlpHessian {
  kNone,         // nothing: the solver approximates (BFGS, limited-memory)
  kGaussNewton,  // a positive semidefinite Gauss-Newton approximation of the objective's Hessian
  kExact,        // the exact Hessian of the Lagrangian
};

struct NlpEvaluation {
  double f = 0;          // objective
  Eigen::VectorXd c;     // constraint values, size m
  Eigen::VectorXd grad;  // gradient of f, size n (only when derivatives were asked for)
  Eigen::MatrixXd jac;   // dc/dx, m x n (only when derivatives were asked for)
};

class NlpProblem {
 public:
  virtual ~NlpProblem() = default;
  virtual int num_variables() const = 0;
  virtual int num_constraints() const = 0;
  // Fills the bounds (each resized by the callee to n or m).
  virtual void GetBounds(Eigen::VectorXd* x_lower, Eigen::VectorXd* x_upper,
                         Eigen::VectorXd* c_lower, Eigen::VectorXd* c_upper) const = 0;
  // f and c at x, plus grad and jac when `with_derivatives`. The callee resizes the members.
  // Returns false when the problem cannot be evaluated at x (the solvers then backtrack).
  virtual bool Evaluate(const Eigen::VectorXd& x, bool with_derivatives, NlpEvaluation* out) = 0;

  // The constraint rows that an iterate may violate: the SQP softens them in elastic mode and
  // prices them in its l1 merit function. The other rows are kept hard in every subproblem and
  // must hold at every iterate (e.g. linear rows that hold at the start point). Default: all.
  virtual std::vector<int> elastic_rows() const {
    std::vector<int> rows(num_constraints());
    for (int i = 0; i < num_constraints(); ++i) rows[i] = i;
    return rows;
  }

  virtual NlpHessian hessian_kind() const { return NlpHessian::kNone; }
  // kExact: H = sigma * hess f(x) + sum_i y_i hess c_i(x) (y in the sign convention above).
  // kGaussNewton: sigma times the Gauss-Newton approximation of hess f (y is ignored).
  // Called right after Evaluate(x, true, ...) at the same x, so a problem may reuse what that
  // call computed. Returns false when it cannot be evaluated.
  virtual bool Hessian(const Eigen::VectorXd& x, double sigma, const Eigen::VectorXd& y,
                       Eigen::MatrixXd* H) {
    return false;
  }
};

}  // namespace srmpc::nlp
