// Error texts from errno that never read "...: Success" (docs/reliability.md).
#pragma once

#include <cstring>
#include <string>

namespace srmpc {

// The text of a saved errno for a message, or `otherwise` when errno was not set (0). Save
// errno right after the failing call (errno = 0 before it): const int e = errno;
inline std::string ErrnoText(int saved_errno, const std::string& otherwise) {
  return saved_errno != 0 ? std::string(std::strerror(saved_errno)) : otherwise;
}

}  // namespace srmpc
