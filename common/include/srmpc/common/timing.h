// Wall-clock timing of solver calls (Summary::time_ms and friends): one steady clock for all.
#pragma once

#include <chrono>

namespace srmpc {

using Clock = std::chrono::steady_clock;

// Milliseconds of wall time since t0.
inline double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

}  // namespace srmpc
