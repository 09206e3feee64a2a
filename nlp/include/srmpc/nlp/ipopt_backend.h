// The IPOPT peer backend: any NlpProblem (nlp.h) solved by COIN-OR IPOPT (Debian
// coinor-libipopt-dev, found with pkg-config `ipopt`) through a TNLP adapter that passes the
// problem's own values and exact dense Jacobian. The Hessian is IPOPT's limited-memory
// quasi-Newton approximation (`hessian_approximation limited-memory`) unless
// Options::use_problem_hessian hands it the problem's exact or Gauss-Newton matrix.
// When srmpc is built without IPOPT, Available() is false and Solve reports kUnavailable.
#pragma once

#include <memory>
#include <string>

#include <Eigen/Core>

#include "srmpc/nlp/nlp.h"

namespace srmpc::nlp {

class IpoptBackend {
 public:
  struct Options {
    double tolerance = 1e-8;  // IPOPT `tol` (scaled NLP error), (0, 1)
    // IPOPT `constr_viol_tol` (absolute constraint violation at termination), (0, 1)
    double constraint_tolerance = 1e-8;
    int max_iterations = 3000;  // IPOPT `max_iter`, >= 1
    double time_limit_s = 0;    // IPOPT `max_cpu_time`; 0 = none, >= 0
    // Pass NlpProblem::Hessian (exact, or Gauss-Newton for a least-squares problem) as IPOPT's
    // exact Hessian instead of the limited-memory approximation. Ignored without one.
    bool use_problem_hessian = false;
    // Warm-start IPOPT's interior point from the start point as given (bound_push and
    // bound_frac 1e-9 instead of IPOPT's 1e-2 push into the interior).
    bool warm_start_point = false;
    int print_level = 0;  // IPOPT `print_level`, 0..12

    bool IsValid(std::string* error) const;
  };

  enum class Status {
    kNotRun,
    kSolved,          // Solve_Succeeded
    kAcceptable,      // Solved_To_Acceptable_Level
    kIterationLimit,  // Maximum_Iterations_Exceeded
    kTimeLimit,       // Maximum_CpuTime_Exceeded
    kInfeasible,      // Infeasible_Problem_Detected
    kFailed,          // any other IPOPT return status (see Summary::ipopt_status)
    kUnavailable,     // built without IPOPT
  };

  struct Summary {
    Status status = Status::kNotRun;
    std::string message = "IpoptBackend::Solve was not called";
    int ipopt_status = 0;  // Ipopt::ApplicationReturnStatus
    int iterations = 0;
    int evaluations = 0;  // NlpProblem::Evaluate calls (values and derivatives)
    double f = 0;
    double max_violation = 0;       // worst bound/constraint violation at x
    Eigen::VectorXd y_constraints;  // OSQP sign convention (as SqpSolver), size m
    Eigen::VectorXd y_bounds;       // z_U - z_L, size n
    double time_ms = 0;             // whole Solve (IPOPT's setup included)
    bool IsSolutionUsable() const {
      return status == Status::kSolved || status == Status::kAcceptable;
    }
    // One line for logs: status, message and the main counts.
    std::string BriefReport() const;
  };

  static bool Available();

  IpoptBackend();                                 // default Options
  explicit IpoptBackend(const Options& options);  // throws srmpc::Error for invalid options
  ~IpoptBackend();
  IpoptBackend(IpoptBackend&&) noexcept;
  IpoptBackend& operator=(IpoptBackend&&) noexcept;

  // Solves from *x and leaves IPOPT's final point in *x (unchanged when IPOPT returned none).
  void Solve(NlpProblem* problem, Eigen::VectorXd* x, Summary* summary);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

const char* ToString(IpoptBackend::Status status);

}  // namespace srmpc::nlp
