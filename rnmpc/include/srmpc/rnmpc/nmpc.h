// The multi-model robust offset-free NMPC (paper eqs. robust_cost_narx and constraints_robust):
// decision variables are the input moves over the control horizon (blocked after Nc); the cost
// uses the nominal model's predictions plus its offset-free correction; the envelope band
// k_ut q^2 <= H <= min(k_dt q^2, H_max) is enforced at every predicted step for EVERY model of
// the ensemble. Solved by the general SQP of srmpc::nlp (Gauss-Newton QPs on srmpc::qp, an l1
// merit line search, warm starts across iterations and samples, elastic mode) set up for the
// controller, with a reported safe fallback.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "srmpc/esp_model/envelope.h"
#include "srmpc/qp/settings.h"
#include "srmpc/rnmpc/backoff.h"
#include "srmpc/rnmpc/offset_free_filter.h"
#include "srmpc/rnmpc/predictor.h"
#include "srmpc/rnmpc/scenario.h"

namespace srmpc::rnmpc {

struct SqpOptions {
  int max_iterations = 20;  // SQP iterations per controller iteration, >= 1
  // Converged when the scaled step |d / du_scale|_inf falls below this, (0, 1).
  double step_tolerance = 1e-6;
  // ... or when the merit function improves by less than this (relative), (0, 1).
  double merit_tolerance = 1e-10;
  double armijo = 1e-4;           // sufficient-decrease factor of the line search, (0, 0.5)
  double backtrack = 0.5;         // step reduction per line-search trial, (0, 1)
  int max_line_search = 12;       // trials per iteration, >= 1
  double penalty_initial = 10.0;  // initial l1 penalty on envelope violations [cost / m], > 0
  // Exact L1 price of a soft envelope row in elastic mode [cost / m], > 0 (the QP is half the
  // cost's quadratic model, so the QP solver sees half of it). Elastic mode is entered only
  // when the linearized constraints are infeasible.
  double elastic_weight = 2e4;
  // Violation of the envelope [m] under which an iterate counts as feasible, > 0.
  double feasibility_tolerance = 1e-6;
  qp::Settings qp;  // settings of the QP subproblem solver

  bool IsValid(std::string* error) const;
};

enum class SqpStatus {
  kNotRun,
  kConverged,         // step or merit change below tolerance, iterate feasible
  kIterationLimit,    // max_iterations reached; the best feasible iterate is returned
  kTimeLimit,         // the wall-clock budget ran out; the best feasible iterate is returned
  kInfeasible,        // no feasible iterate found (elastic mode least violation returned)
  kLineSearchFailed,  // no step decreased the merit; the best iterate is returned
  kQpFailed,          // the QP subproblem failed; fallback applied
  kPredictionFailed,  // a model could not be evaluated; fallback applied
};

const char* ToString(SqpStatus status);

struct SqpIteration {
  double cost = 0;           // nominal cost at the iterate the QP was solved at
  double max_violation = 0;  // worst envelope violation over all models and steps [m]
  double step_norm = 0;      // |d / du_scale|_inf of the QP step
  double alpha = 0;          // accepted step length
  int qp_iterations = 0;
  bool elastic = false;  // the QP was solved in elastic mode
  double time_ms = 0;    // wall time of this iteration
};

struct SqpSummary {
  SqpStatus status = SqpStatus::kNotRun;
  std::string message = "MultiModelNmpc::Step was not called";
  int iterations = 0;
  int qp_iterations = 0;     // summed over SQP iterations
  bool fallback = false;     // the safe fallback (hold the last input) was applied
  double cost = 0;           // nominal cost of the returned moves
  double max_violation = 0;  // predicted envelope violation of the returned moves [m]
  double time_ms = 0;        // wall time of the whole controller iteration
  std::vector<SqpIteration> per_iteration;
  // Safe to apply: the moves come from a solved problem (possibly stopped early by a limit)
  // whose predictions respect the envelope for every model. Otherwise the fallback is used.
  bool IsSolutionUsable() const {
    return !fallback && (status == SqpStatus::kConverged || status == SqpStatus::kIterationLimit ||
                         status == SqpStatus::kTimeLimit || status == SqpStatus::kLineSearchFailed);
  }
  // One line for logs: status, message and the main counts.
  std::string BriefReport() const;
};

// Which solver MultiModelNmpc runs on the problem of each controller iteration (nmpc_problem.h).
enum class NlpSolver {
  kSqp,    // our SQP (nlp::SqpSolver) set up for this problem: Gauss-Newton QPs on srmpc::qp
  kIpopt,  // the IPOPT peer backend (ipopt_backend.h), same NLP, same model evaluations
};
const char* ToString(NlpSolver solver);  // "sqp", "ipopt"
// "sqp" / "ipopt" -> *out; false (and *out untouched) for anything else.
bool Parse(const std::string& text, NlpSolver* out);

struct NmpcOptions {
  ControllerTuning tuning;
  esp::EnvelopeSpec envelope;
  // Scales of the outputs (H [m], q_c [m3/h]) and inputs (f [Hz], Zc) that Q and R act on.
  // MakeController sets them from ControllerTuning (one scaling for every controller, so that
  // costs compare); these defaults are the same single-zone data-set scaler.
  Eigen::Vector2d y_scale = Eigen::Vector2d(kCostScaleH, kCostScaleQc);
  Eigen::Vector2d u_scale = Eigen::Vector2d(kCostScaleF, kCostScaleZc);
  // Which offset correction the constraint rows of each model carry (ConstraintCorrection;
  // default: none, the paper's form). The cost always uses the corrected nominal.
  ConstraintCorrection constraint_correction = ConstraintCorrection::kNone;
  // The predicted envelope band is tightened by this much [m] on each side. The same for every
  // controller (ScenarioSpec::envelope_backoff_m); finite, >= 0.
  double envelope_backoff_m = 0.0;
  // Back-offs per limit and predicted step, added to envelope_backoff_m (backoff.h; e.g. the
  // calibrated table of a models manifest). Empty: none.
  BackoffTable backoff_table;
  SqpOptions sqp;
  NlpSolver solver = NlpSolver::kSqp;
  // IPOPT's `tol` when solver == kIpopt (its constraint tolerance is
  // sqp.feasibility_tolerance), (0, 1).
  double ipopt_tolerance = 1e-8;

  bool IsValid(std::string* error) const;
};

class NmpcProblem;

class MultiModelNmpc {
 public:
  // `models` is the ensemble (constraint models); `nominal` indexes the one whose predictions
  // enter the cost. Throws srmpc::Error for invalid options or an empty ensemble.
  MultiModelNmpc(const esp::Model& plant_model, const NmpcOptions& options,
                 std::vector<std::unique_ptr<Predictor>> models, int nominal = 0);
  ~MultiModelNmpc();

  // Starts every model at a steady operating point (u0 applied, y0 measured).
  void Reset(const esp::Inputs& u0, const Eigen::Vector2d& y0);
  // Which models are constraint models (one flag per model; default all). RNMPC_MZ keeps the
  // pairs of zones outside its constraint ensemble as cost-only models for scheduling. Throws
  // srmpc::Error for a wrong size or no constraint model.
  void SetConstrained(const std::vector<bool>& constrained);
  // Re-schedules the nominal model (RNMPC_MZ); the ensemble is unchanged.
  void SetNominal(int index);
  int nominal() const { return nominal_; }
  int num_models() const { return static_cast<int>(models_.size()); }
  const NmpcOptions& options() const;

  // One controller iteration at sample k. `applied` is the input that acted over the last
  // interval (measured, includes any implementation bias), `y` the new measurement, `r` the
  // set-point. Returns the commanded input for the next interval. Never throws; on failure it
  // returns the last commanded input and says so in *summary.
  esp::Inputs Step(const esp::Inputs& applied, const Eigen::Vector2d& y, const Eigen::Vector2d& r,
                   SqpSummary* summary);

  const std::string model_name(int p) const { return models_[p]->name(); }
  bool constrained(int p) const;
  // What the envelope rows of model p acted on for the next sample in the last Step: its
  // first predicted output under the returned input plus its constraint offset
  // (NmpcOptions::constraint_correction). NaN when the last Step did not predict model p (a
  // cost-only model that is not nominal) or fell back to holding the input.
  Eigen::Vector2d constraint_next(int p) const;

  // The nominal model's one-step prediction of the last measurement (before correction).
  const Eigen::Vector2d& nominal_one_step() const;
  // The nominal model's prediction of the next output under the returned input (corrected).
  const Eigen::Vector2d& nominal_next() const;
  // Stage cost of the last measured sample and move (for the run's total cost).
  double StageCost(const Eigen::Vector2d& y, const Eigen::Vector2d& r, const esp::Inputs& du) const;

  // The NLP of the last Step (its sample data stay set until the next Step), and the start
  // point that Step used (the shifted previous solution): together an NLP instance any solver
  // can be run on, e.g. to compare backends on identical problems.
  NmpcProblem& problem();
  const NmpcProblem& problem() const;
  const Eigen::VectorXd& initial_guess() const;

 private:
  bool SolveWithSqp(Eigen::VectorXd* z, SqpSummary* s);
  bool SolveWithIpopt(Eigen::VectorXd* z, SqpSummary* s);

  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::vector<std::unique_ptr<Predictor>> models_;
  int nominal_ = 0;
};

}  // namespace srmpc::rnmpc
