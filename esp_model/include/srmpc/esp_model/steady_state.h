// Steady states of the ESP (docs/plant.md section 4): the closed-form reduction to one equation
// R(q) = 0 in the flow, solved by bracketing its first sign change and refining with Brent's
// method, and the set-point inverse (H*, q_c*) -> (f, Zc).
#pragma once

#include <string>

#include "srmpc/esp_model/model.h"

namespace srmpc::esp {

enum class SteadyStateStatus {
  kNotRun,        // the solver was not called
  kSolved,        // a physical root was found and refined to machine precision
  kNoRoot,        // no physical steady state (the pump cannot lift, or the target is unreachable)
  kInvalidInput,  // f <= 0, Zc outside (0, 1], or non-finite values
};

const char* ToString(SteadyStateStatus status);

struct SteadyState {
  SteadyStateStatus status = SteadyStateStatus::kNotRun;
  std::string message = "SolveSteadyState was not called";
  State x = State::Zero();  // [h, p_c, q_m]
  Outputs y;                // outputs at x with the same inputs
  double residual_Pa = 0;   // R(q) at the solution [Pa]
  int iterations = 0;       // Brent iterations
  bool IsSolutionUsable() const { return status == SteadyStateStatus::kSolved; }
  // One line for logs: status, message and the main counts.
  std::string BriefReport() const;
};

// The steady state for constant inputs and disturbances.
SteadyState SolveSteadyState(const Model& model, const Inputs& u,
                             const Disturbances& d = Disturbances());

// R(q) of docs/plant.md section 4 [Pa]: positive below the steady flow, negative above it.
double SteadyStateResidual(const Model& model, const Inputs& u, const Disturbances& d, double q);

struct InverseSolution {
  SteadyStateStatus status = SteadyStateStatus::kNotRun;
  std::string message = "SolveInverse was not called";
  Inputs u;                 // the inputs that hold the set-point at steady state
  State x = State::Zero();  // the steady state they give
  Outputs y;
  int zone = 0;            // ClassifyZone(u): nearest zone when outside the input box
  bool reachable = false;  // u lies inside the admissible input box (30-60 Hz, Zc 0.10-0.58)
  bool IsSolutionUsable() const { return status == SteadyStateStatus::kSolved; }
  // One line for logs: status, message and the main counts.
  std::string BriefReport() const;
};

// Inputs for a set-point (H [m], q_c [m3/h]). f depends on the pump curve only; the
// disturbances shift only Zc.
InverseSolution SolveInverse(const Model& model, double H_m, double qc_m3h,
                             const Disturbances& d = Disturbances());

}  // namespace srmpc::esp
