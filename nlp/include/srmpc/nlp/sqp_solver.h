// A general dense SQP for NlpProblem (nlp.h): line-search SQP with an l1 merit function.
//
// Each iteration solves the QP subproblem
//   minimize s (1/2 d'Bd + grad f(x)'d)         (s = Options::objective_scale, default 1)
//   subject to x_lower - x <= d <= x_upper - x,  c_lower - c(x) <= J(x) d <= c_upper - c(x)
// with srmpc::qp (one Solver kept across iterations and across Solve calls, so each QP starts
// from the previous working set). B is the problem's exact Hessian of the Lagrangian
// (convexified when indefinite), its Gauss-Newton matrix, or a damped (Powell) BFGS matrix.
// When the linearised constraints are infeasible the QP is re-solved in elastic mode (the
// problem's elastic rows, NlpProblem::elastic_rows(), become soft at an exact L1 price). The
// step is globalised by an Armijo backtracking line search on f + mu * sum(violations of the
// elastic rows), with an optional second-order correction when the full step is rejected
// (against the Maratos effect). Two ways to stop (Options::termination): at a KKT point
// (stationarity, primal feasibility and complementarity, each below its tolerance, with the
// multipliers of the QP solved at that point), or — the MPC controller's rule, for a fixed
// real-time budget — when the scaled step or the merit change falls below its tolerance.
// This is the one SQP of the project: the controllers (rnmpc::MultiModelNmpc) run it too.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "srmpc/nlp/nlp.h"
#include "srmpc/qp/settings.h"

namespace srmpc::nlp {

class SqpSolver {
 public:
  enum class HessianMode {
    kAuto,  // the problem's exact Hessian, else its Gauss-Newton matrix, else BFGS
    // The problem's exact Hessian (error if it has none). The first QP uses least-squares
    // multipliers (grad f + J_A'y = 0 over the rows active or violated at the start, clipped
    // to the sign each row's bound allows), since y = 0 would drop the constraints' curvature.
    kExact,
    kGaussNewton,  // the problem's Gauss-Newton matrix (error if it has none)
    kBfgs,         // damped BFGS whatever the problem offers
  };

  // When Solve stops (see the file comment).
  enum class Termination {
    kKkt,  // KKT residuals below their tolerances (a general NLP solver)
    // The scaled step |d / step_scale|_inf <= step_tolerance before a line search (converged
    // if feasible, else infeasible), or after an accepted step alpha |d / step_scale|_inf <=
    // step_tolerance or |merit change| <= merit_tolerance * max(1, |merit|). A failed line
    // search is kLineSearchFailed. The controllers' rule: cheap, and stops where the moves
    // stop changing, in the units the moves are judged in.
    kStepOrMerit,
  };

  struct Options {
    int max_iterations = 100;  // SQP iterations, >= 1
    Termination termination = Termination::kKkt;
    // Stationarity: |grad f + J'y_c + y_x|_inf <= this * max(1, |grad f|_inf). (0, 1).
    double stationarity_tolerance = 1e-9;
    // Primal feasibility: worst bound or constraint violation (problem units). (0, 1).
    double feasibility_tolerance = 1e-9;
    // Complementarity: max_i |y_i| * distance of row i to its active bound. (0, 1).
    double complementarity_tolerance = 1e-9;
    // When the line search stalls (merit changes below round-off, typically with a
    // Gauss-Newton Hessian that ignores the constraints' curvature and converges linearly),
    // the iterate still counts as converged if it is feasible and its stationarity and
    // complementarity are below this relative level (IPOPT's "acceptable" idea). (0, 1).
    double acceptable_tolerance = 1e-6;
    // Also stop when |d|_inf <= this * max(1, |x|_inf): converged if feasible, else locally
    // infeasible. With kStepOrMerit the test is absolute on |d / step_scale|_inf. [0, 1).
    double step_tolerance = 1e-14;
    // kStepOrMerit only: relative merit change under which an accepted step converges. (0, 1).
    double merit_tolerance = 1e-10;
    // Scales of the variables for the step norm (size n, every entry > 0); empty = 1.
    Eigen::VectorXd step_scale;
    // The QP objective is multiplied by this (the elastic rows' price too); the multipliers
    // are reported in the problem's units. A problem whose natural QP is a multiple of
    // 1/2 d'Bd + grad'd (e.g. half a sum of squares) keeps the QP solver's tolerances where
    // they were tuned. > 0.
    double objective_scale = 1.0;
    // Shift an exact or Gauss-Newton Hessian whose smallest eigenvalue is below the floor
    // (one eigen-decomposition per iteration). Off only when the problem's Hessian is known
    // to be positive definite.
    bool convexify = true;
    // Project the start point and every trial point onto the variable bounds. Off, the points
    // are used as they are: the QP keeps x + d within the bounds up to its round-off (the
    // controllers, whose start is projected already, keep their former trajectories so).
    bool project_onto_bounds = true;
    // Return the best accepted iterate (feasible with the lowest f, else the least violation)
    // instead of the last one; the controllers apply it when a limit stops the run early.
    bool return_best_iterate = false;
    HessianMode hessian = HessianMode::kAuto;
    // Eigenvalue floor, relative to max(1, largest eigenvalue), under which an exact or
    // Gauss-Newton Hessian is shifted to make the QP strictly convex (kept above the QP
    // solver's strict-convexity threshold). (0, 1).
    double hessian_regularization = 1e-6;
    double armijo = 1e-4;          // sufficient-decrease factor, (0, 0.5)
    double backtrack = 0.5;        // step reduction per trial, (0, 1)
    int max_line_search = 30;      // trials per iteration, >= 1
    double penalty_initial = 1.0;  // initial l1 penalty mu, > 0
    // mu is raised to penalty_margin * |y_c|_inf (over the elastic rows) whenever it is
    // smaller. > 1.
    double penalty_margin = 2.0;
    // L1 price of a soft row in elastic mode (objective units per unit of violation), > 0.
    double elastic_weight = 1e6;
    bool second_order_correction = true;  // try one SOC step before backtracking
    // Evaluate the full step with derivatives (saves an evaluation when it is accepted, the
    // common case near a solution).
    bool derivatives_at_full_step = true;
    // Reuse the QP working set of the previous iteration and the previous Solve call.
    bool warm_start = true;
    double time_limit_s = 0;  // wall-clock budget of one Solve, 0 = none, >= 0
    qp::Settings qp;          // the QP subproblem solver

    bool IsValid(std::string* error) const;
  };

  enum class Status {
    kNotRun,
    kConverged,         // KKT conditions met (or a vanishing step at a feasible point)
    kIterationLimit,    // max_iterations reached
    kTimeLimit,         // time_limit_s reached
    kInfeasible,        // stuck at an infeasible point (vanishing step in elastic mode)
    kLineSearchFailed,  // no trial decreased the merit function
    kQpFailed,          // a QP subproblem failed (non-convex, numerical error, ...)
    kEvaluationFailed,  // the problem could not be evaluated at the start
    kInvalidProblem,    // dimensions, bounds or the requested Hessian mode do not fit
  };

  struct Iteration {
    double f = 0;              // objective at the iterate where the QP was solved
    double max_violation = 0;  // worst constraint violation there
    double stationarity = 0;   // KKT residuals there, with the QP's multipliers
    double complementarity = 0;
    double step_norm = 0;  // |d|_inf (|d / step_scale|_inf when a scale is given)
    double alpha = 0;      // accepted step length (0: none)
    double penalty = 0;    // mu
    int qp_iterations = 0;
    bool elastic = false;                  // the QP was solved in elastic mode
    bool second_order_correction = false;  // the SOC step was accepted
    double time_ms = 0;                    // wall time of this iteration
  };

  struct Summary {
    Status status = Status::kNotRun;
    std::string message = "SqpSolver::Solve was not called";
    int iterations = 0;
    int qp_iterations = 0;
    int evaluations = 0;  // calls of NlpProblem::Evaluate
    int hessian_evaluations = 0;
    HessianMode hessian_used = HessianMode::kAuto;
    double f = 0;              // objective at the returned x
    double max_violation = 0;  // worst bound/constraint violation at x
    double stationarity = 0;   // KKT residuals at x with the multipliers below
    double complementarity = 0;
    Eigen::VectorXd y_constraints;  // multipliers of c_lower <= c <= c_upper (size m)
    Eigen::VectorXd y_bounds;       // multipliers of the variable bounds (size n)
    double time_ms = 0;             // whole Solve
    double qp_time_ms = 0;          // inside srmpc::qp
    double evaluation_time_ms = 0;  // inside NlpProblem::Evaluate / Hessian
    std::vector<Iteration> per_iteration;

    bool feasible = false;  // max_violation <= Options::feasibility_tolerance

    // x satisfies the constraints (within feasibility_tolerance) and comes from a run that
    // converged or was stopped by a limit or a failed line search (the last accepted iterate).
    bool IsSolutionUsable() const {
      return feasible && (status == Status::kConverged || status == Status::kIterationLimit ||
                          status == Status::kTimeLimit || status == Status::kLineSearchFailed);
    }
    // One line for logs: status, message and the main counts.
    std::string BriefReport() const;
  };

  SqpSolver();  // default Options
  explicit SqpSolver(const Options& options);
  ~SqpSolver();
  SqpSolver(SqpSolver&&) noexcept;
  SqpSolver& operator=(SqpSolver&&) noexcept;

  // Solves from *x (projected onto the bounds, Options::project_onto_bounds) and leaves the last
  // accepted iterate (or the best, Options::return_best_iterate) in *x; the problem was last
  // evaluated at that x, so whatever it caches (e.g. predictions) belongs to the returned point.
  // Never throws for an algorithmic failure; throws srmpc::Error for invalid options.
  void Solve(NlpProblem* problem, Eigen::VectorXd* x, Summary* summary);

  const Options& options() const;

  struct Impl;  // the QP solvers and matrices kept across Solve calls (sqp_solver.cpp)

 private:
  std::unique_ptr<Impl> impl_;
};

const char* ToString(SqpSolver::Status status);
const char* ToString(SqpSolver::HessianMode mode);

// The KKT residuals of `problem` at x with multipliers (y_c, y_x), computed from scratch (one
// Evaluate with derivatives): stationarity |grad f + J'y_c + y_x|_inf, the worst bound or
// constraint violation, and complementarity max |y_i| * distance to the bound its sign selects
// (a multiplier of the wrong sign for a one-sided row counts fully). Returns false if the
// problem cannot be evaluated.
struct KktResiduals {
  double stationarity = 0;
  double max_violation = 0;
  double complementarity = 0;
  double wrong_sign = 0;  // largest |y_i| whose sign points at an infinite bound
};
bool ComputeKktResiduals(NlpProblem* problem, const Eigen::VectorXd& x, const Eigen::VectorXd& y_c,
                         const Eigen::VectorXd& y_x, KktResiduals* out);

}  // namespace srmpc::nlp
