// Constraint back-offs per envelope limit and horizon step: how far inside the band the
// predicted outputs are kept. The scalar NmpcOptions::envelope_backoff_m is the special case of
// one value for every limit and step; a table (from `srmpc calibrate`, docs/robustness.md) gives
// b[c][j] for limit c (upthrust, downthrust, H_max) and predicted step j = 0..Np-1 (the
// prediction k = j + 1 samples ahead). The row of limit c at step j is g_c - b[c][j] >= 0.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace srmpc::rnmpc {

// The envelope limits in the order of the constraint rows of one predicted step.
enum class EnvelopeLimit { kUpthrust = 0, kDownthrust = 1, kHmax = 2 };
inline constexpr int kNumEnvelopeLimits = 3;
// "upthrust", "downthrust", "H_max" (the keys of the table in files).
const char* ToString(EnvelopeLimit limit);

struct BackoffTable {
  // meters[c][j] [m], finite and >= 0; an empty vector means no back-off for limit c. A
  // non-empty vector holds at least one value; steps beyond its end use its last value (a table
  // calibrated for Np = 8 is usable with a longer horizon, conservatively).
  std::array<std::vector<double>, kNumEnvelopeLimits> meters;

  bool empty() const;
  // b[c][j] (0 when limit c has no entry).
  double At(EnvelopeLimit limit, int step) const;
  bool IsValid(std::string* error) const;
};

// {"upthrust": [..], "downthrust": [..], "H_max": [..]} (every key optional); errors name
// `source` and the key. Throws srmpc::Error.
BackoffTable BackoffTableFromJson(const nlohmann::json& j, const std::string& source);
nlohmann::json BackoffTableToJson(const BackoffTable& table);

}  // namespace srmpc::rnmpc
