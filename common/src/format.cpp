#include "srmpc/common/format.h"

#include <algorithm>
#include <charconv>
#include <cstdio>

namespace srmpc {

void AppendNumber(std::string* out, double v) {
  if (std::isnan(v)) {
    out->append("nan");
  } else if (std::isinf(v)) {
    out->append(v > 0 ? "inf" : "-inf");
  } else {
    // 32 bytes hold the longest shortest-round-trip double ("-2.2250738585072014e-308", 24).
    char buf[32];
    const auto res = std::to_chars(buf, buf + sizeof(buf), v);
    out->append(buf, res.ptr);
  }
}

std::string FormatNumber(double v) {
  std::string s;
  AppendNumber(&s, v);
  return s;
}

std::string FormatNumberDigits(double v, int digits) {
  if (!std::isfinite(v)) return FormatNumber(v);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", std::clamp(digits, 1, 17), v);
  return buf;
}

}  // namespace srmpc
