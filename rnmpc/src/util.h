// Small helpers shared by rnmpc's sources (the controller's SQP, SqpSolver, the IPOPT backend,
// the scenario options): wall-clock timing and the IsValid error convention.
#pragma once

#include <chrono>
#include <string>

namespace srmpc::rnmpc::internal {

using Clock = std::chrono::steady_clock;

// Milliseconds of wall time since t0.
inline double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Sets *error (when given) and returns false: `return Fail(error, "x must be > 0");`.
inline bool Fail(std::string* error, const std::string& message) {
  if (error) *error = message;
  return false;
}

}  // namespace srmpc::rnmpc::internal
