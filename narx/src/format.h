// Number formatting shared by the CSV writers of this module: shortest round-trip decimal
// (std::to_chars), so written files read back bit-exactly and are identical across runs.
#pragma once

#include <charconv>
#include <cmath>
#include <string>

namespace srmpc::narx::internal {

inline void AppendNumber(std::string* out, double v) {
  if (std::isnan(v)) {
    out->append("nan");
    return;
  }
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof(buf), v);
  out->append(buf, res.ptr);
}

}  // namespace srmpc::narx::internal
