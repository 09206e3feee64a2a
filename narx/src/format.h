// The finite-only number check of this module's CSV writers, on top of the one formatter
// (srmpc/common/format.h: shortest round-trip decimal).
#pragma once

#include <cmath>
#include <string>

#include "srmpc/common/error.h"
#include "srmpc/common/format.h"

namespace srmpc::narx::internal {

// Data-set and campaign CSVs hold finite numbers only (their readers refuse anything else,
// docs/formats.md), so a non-finite value fails the write, naming the file's column and data
// row, instead of producing a file nobody can read.
inline void AppendNumber(std::string* out, double v, const std::string& file,
                         const std::string& column, std::size_t row) {
  if (!std::isfinite(v)) {
    throw Error("not writing " + file + ": data row " + std::to_string(row + 1) + ", column '" +
                column + "' would be " + FormatNumber(v) +
                " (the format holds finite numbers only)");
  }
  srmpc::AppendNumber(out, v);
}

}  // namespace srmpc::narx::internal
