// Time stepping of the ESP model with SUNDIALS CVODES (variable-order BDF, Newton iteration
// with a dense Jacobian from the analytic formula). Each call integrates one sampling interval
// with inputs and disturbances held (zero-order hold) and restarts the integrator, because the
// inputs step at every sample (docs/plant.md section 5).
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <string>

#include "srmpc/esp_model/model.h"

namespace srmpc::esp {

struct SimulatorOptions {
  // Relative tolerance of the BDF error test. The reference runs of docs/plant.md use 1e-9;
  // 1e-8 keeps trajectories within 1e-6 relative of them at about half the cost. (0, 1e-2].
  double rtol = 1e-8;
  // Absolute tolerances per state [m, Pa, m3/s], each > 0 (the reference values of
  // docs/plant.md section 5).
  std::array<double, kNumStates> atol = {1e-7, 1e-2, 1e-11};
  // Maximum internal steps per interval, > 0.
  long max_steps = 50000;
  // Largest internal step [s]; 0 means no limit.
  double max_step_s = 0.0;

  bool IsValid(std::string* error) const;
};

enum class StepStatus {
  kNotRun,
  kSuccess,
  kInvalidInput,       // bad inputs, disturbances, state or interval
  kIntegratorFailure,  // CVODES failed (message carries its flag)
};

const char* ToString(StepStatus status);

struct StepSummary {
  StepStatus status = StepStatus::kNotRun;
  std::string message = "Simulator::Advance was not called";
  long steps = 0;  // internal BDF steps
  long rhs_evaluations = 0;
  long jacobian_evaluations = 0;
  bool IsSolutionUsable() const { return status == StepStatus::kSuccess; }
  // One line for logs: status, message and the main counts.
  std::string BriefReport() const;
};

// Sensitivities of the state at the end of one interval: x(T) with respect to the state at its
// start and to the inputs [f, Zc] held over it (CVODES forward sensitivity analysis).
struct StepSensitivity {
  Eigen::Matrix<double, kNumStates, kNumStates> dx_dx0 = decltype(dx_dx0)::Zero();
  Eigen::Matrix<double, kNumStates, 2> dx_du = decltype(dx_du)::Zero();
};

class Simulator {
 public:
  // Throws srmpc::Error for invalid options.
  explicit Simulator(const Model& model, const SimulatorOptions& options = SimulatorOptions());
  ~Simulator();
  Simulator(Simulator&&) noexcept;
  Simulator& operator=(Simulator&&) noexcept;
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  const Model& model() const;
  const SimulatorOptions& options() const;

  // Integrates *x over [0, dt_s] with u and d held (the problem first, then the state it
  // updates and the summary: the solver convention of CONTRIBUTING.md). On failure *x is left
  // unchanged and the summary says why; it never throws.
  bool Advance(const Inputs& u, const Disturbances& d, double dt_s, State* x,
               StepSummary* summary = nullptr);

  // As Advance, and also integrates the forward sensitivity equations
  // s' = J s (+ B e_j) for the 3 initial states and the 2 inputs, with the sensitivities in
  // the error test. Used by the mechanistic NMPC for exact discrete-time derivatives.
  bool AdvanceWithSensitivities(const Inputs& u, const Disturbances& d, double dt_s, State* x,
                                StepSensitivity* sensitivity, StepSummary* summary = nullptr);

  // As Advance, and calls observer(t, x) at t = dt_s k / n_points for k = 1..n_points using
  // the integrator's dense output (no restart in between). For checks and plots.
  bool AdvanceObserved(const Inputs& u, const Disturbances& d, double dt_s, int n_points,
                       const std::function<void(double, const State&)>& observer, State* x,
                       StepSummary* summary = nullptr);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace srmpc::esp
