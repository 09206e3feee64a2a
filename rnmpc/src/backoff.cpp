#include "srmpc/rnmpc/backoff.h"

#include <cmath>

#include "srmpc/common/error.h"
#include "srmpc/common/json_reader.h"
#include "srmpc/common/validation.h"

namespace srmpc::rnmpc {

const char* ToString(EnvelopeLimit limit) {
  switch (limit) {
    case EnvelopeLimit::kUpthrust:
      return "upthrust";
    case EnvelopeLimit::kDownthrust:
      return "downthrust";
    case EnvelopeLimit::kHmax:
      return "H_max";
  }
  return "unknown";
}

bool BackoffTable::empty() const {
  for (const auto& v : meters) {
    if (!v.empty()) return false;
  }
  return true;
}

double BackoffTable::At(EnvelopeLimit limit, int step) const {
  const std::vector<double>& v = meters[static_cast<int>(limit)];
  if (v.empty()) return 0.0;
  return v[std::min<std::size_t>(static_cast<std::size_t>(std::max(step, 0)), v.size() - 1)];
}

bool BackoffTable::IsValid(std::string* error) const {
  for (int c = 0; c < kNumEnvelopeLimits; ++c) {
    for (std::size_t j = 0; j < meters[c].size(); ++j) {
      const double b = meters[c][j];
      if (!(std::isfinite(b) && b >= 0)) {
        return Fail(error, std::string("backoff_m.") + ToString(EnvelopeLimit(c)) + "[" +
                               std::to_string(j) + "]: must be finite and >= 0");
      }
    }
  }
  return true;
}

BackoffTable BackoffTableFromJson(const nlohmann::json& j, const std::string& source) {
  const JsonReader r(j, source, "backoff_m");
  r.RequireObject();
  BackoffTable t;
  for (const auto& [key, value] : r.Members()) {
    int c = -1;
    for (int i = 0; i < kNumEnvelopeLimits; ++i) {
      if (key == ToString(EnvelopeLimit(i))) c = i;
    }
    if (c < 0) r.Fail("unknown key '" + key + "' (use upthrust, downthrust, H_max)");
    const JsonReader list = value.RequireArray();
    if (list.size() == 0) value.Fail("must hold at least one value");
    for (const JsonReader& e : list.Elements()) {
      const double b = e.AsFiniteNumber();
      if (b < 0) e.Fail("must be >= 0");
      t.meters[c].push_back(b);
    }
  }
  return t;
}

nlohmann::json BackoffTableToJson(const BackoffTable& table) {
  nlohmann::json j = nlohmann::json::object();
  for (int c = 0; c < kNumEnvelopeLimits; ++c) {
    if (!table.meters[c].empty()) j[ToString(EnvelopeLimit(c))] = table.meters[c];
  }
  return j;
}

}  // namespace srmpc::rnmpc
