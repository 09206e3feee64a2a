// What every fuzz target shares: the input as text, and the rule that a reader may reject its
// input only with srmpc::Error (a message naming the source and the field). Any other exception
// escaping a reader (nlohmann's type errors, std::bad_alloc, std::out_of_range, ...) is a finding:
// it aborts, so libFuzzer saves the input as a crash.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "srmpc/common/error.h"

namespace srmpc::fuzz {

inline std::string Text(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

// Runs `read` on the input; srmpc::Error is the expected rejection, anything else aborts.
template <typename F>
int Guarded(F&& read) {
  try {
    read();
  } catch (const srmpc::Error&) {
    // A clear rejection: what the reader is for.
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz: a reader let through a non-srmpc exception: %s\n", e.what());
    std::abort();
  }
  return 0;
}

}  // namespace srmpc::fuzz
