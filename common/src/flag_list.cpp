#include "srmpc/common/flag_list.h"

#include <charconv>
#include <cmath>
#include <system_error>

#include "srmpc/common/format.h"

namespace srmpc {

std::vector<std::string> ParseNameList(const std::string& flag, const std::string& text) {
  if (text.empty()) throw FlagError("--" + flag + ": the list is empty");
  std::vector<std::string> out;
  std::size_t begin = 0;
  while (true) {
    const std::size_t comma = text.find(',', begin);
    const std::size_t end = comma == std::string::npos ? text.size() : comma;
    if (end == begin) {
      throw FlagError("--" + flag + ": element " + std::to_string(out.size() + 1) +
                      " is empty in '" + text + "' (a comma-separated list)");
    }
    out.push_back(text.substr(begin, end - begin));
    if (comma == std::string::npos) return out;
    begin = comma + 1;
  }
}

std::vector<double> ParseNumberList(const std::string& flag, const std::string& text, double lo,
                                    double hi) {
  std::vector<double> out;
  for (const std::string& item : ParseNameList(flag, text)) {
    const std::string at =
        "--" + flag + ": element " + std::to_string(out.size() + 1) + " ('" + item + "')";
    double v = 0;
    const auto res = std::from_chars(item.data(), item.data() + item.size(), v);
    if (res.ec != std::errc() || res.ptr != item.data() + item.size() || !std::isfinite(v)) {
      throw FlagError(at + " is not a finite number");
    }
    if (v < lo || v > hi) {
      throw FlagError(at + " is outside " + FormatNumber(lo) + ".." + FormatNumber(hi));
    }
    out.push_back(v);
  }
  return out;
}

std::vector<int> ParseIntList(const std::string& flag, const std::string& text, int lo, int hi) {
  std::vector<int> out;
  for (const std::string& item : ParseNameList(flag, text)) {
    const std::string at =
        "--" + flag + ": element " + std::to_string(out.size() + 1) + " ('" + item + "')";
    int v = 0;
    const auto res = std::from_chars(item.data(), item.data() + item.size(), v);
    if (res.ec == std::errc::result_out_of_range) {
      throw FlagError(at + " is outside " + std::to_string(lo) + ".." + std::to_string(hi));
    }
    if (res.ec != std::errc() || res.ptr != item.data() + item.size()) {
      throw FlagError(at + " is not an integer");
    }
    if (v < lo || v > hi) {
      throw FlagError(at + " is outside " + std::to_string(lo) + ".." + std::to_string(hi));
    }
    out.push_back(v);
  }
  return out;
}

}  // namespace srmpc
