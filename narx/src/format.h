// Number formatting shared by the CSV writers of this module: shortest round-trip decimal
// (std::to_chars), so written files read back bit-exactly and are identical across runs.
#pragma once

#include <charconv>
#include <cmath>
#include <string>

#include "srmpc/common/error.h"

namespace srmpc::narx::internal {

// Data-set and campaign CSVs hold finite numbers only (their readers refuse anything else,
// docs/formats.md), so a non-finite value fails the write, naming the file's column and data
// row, instead of producing a file nobody can read.
inline void AppendNumber(std::string* out, double v, const std::string& file,
                         const std::string& column, std::size_t row) {
  if (!std::isfinite(v)) {
    throw Error("not writing " + file + ": data row " + std::to_string(row + 1) + ", column '" +
                column + "' would be " + (std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf")) +
                " (the format holds finite numbers only)");
  }
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof(buf), v);
  out->append(buf, res.ptr);
}

}  // namespace srmpc::narx::internal
