// The one number formatter of srmpc. Every writer of a file that is read back (CSV, JSON text
// built by hand, expressions, campaign configs) prints doubles through FormatNumber, so a value
// reads back bit-exactly, the text carries no noise digits and files are identical across runs.
#pragma once

#include <cmath>
#include <string>

#include "srmpc/common/error.h"

namespace srmpc {

// The shortest decimal text that reads back as exactly `v` (std::to_chars): "0.1", "-0",
// "5e-324", "1e+308"; "nan", "inf", "-inf" for non-finite values.
std::string FormatNumber(double v);

// Appends FormatNumber(v) to *out without a temporary string (hot CSV writers).
void AppendNumber(std::string* out, double v);

// Fixed-precision text for tables and console output ("%.<digits>g"): not round-trip, for
// people to read. digits is clamped to 1..17.
std::string FormatNumberDigits(double v, int digits);

// FormatNumber for the formats that hold finite numbers only (docs/formats.md): a non-finite
// value throws srmpc::Error("<where()>: would be nan (...)") instead of writing a file that the
// strict reader refuses. `where` is called only on failure.
template <typename Where>
std::string FormatFiniteNumber(double v, const Where& where) {
  if (!std::isfinite(v)) {
    throw Error(std::string(where()) + ": would be " + FormatNumber(v) +
                " (the format holds finite numbers only; nothing written)");
  }
  return FormatNumber(v);
}

}  // namespace srmpc
