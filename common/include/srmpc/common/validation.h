// The one helper behind every Options::IsValid(std::string* error): set the message (when the
// caller wants it) and return false, so that a check reads
//   if (!(tolerance > 0)) return Fail(error, "sqp.tolerance: must be > 0");
// Messages name "<options>.<field>: must be ..." (CONTRIBUTING.md); the caller adds the file or
// flag the options came from.
#pragma once

#include <string>

namespace srmpc {

inline bool Fail(std::string* error, const std::string& message) {
  if (error) *error = message;
  return false;
}

}  // namespace srmpc
