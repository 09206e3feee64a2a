// The one formatter behind every Summary::BriefReport(): "status (message): key value, ...".
// Numbers use the stream's default six significant digits — a log line, not a data file.
#pragma once

#include <initializer_list>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>

namespace srmpc {

inline std::string BriefReportLine(
    std::string_view status, std::string_view message,
    std::initializer_list<std::pair<std::string_view, double>> counts = {}) {
  std::ostringstream out;
  out << status << " (" << message << ")";
  const char* separator = ": ";
  for (const auto& [key, value] : counts) {
    out << separator << key << " " << value;
    separator = ", ";
  }
  return out.str();
}

}  // namespace srmpc
