// The single source of the srmpc version; CMake reads it (cmake/SrmpcVersion.cmake).
#pragma once

#define SRMPC_VERSION_MAJOR 0
#define SRMPC_VERSION_MINOR 1
#define SRMPC_VERSION_PATCH 0
#define SRMPC_VERSION_STRING "0.1.0"

namespace srmpc {
// "srmpc 0.1.0" — the producer string written into every file srmpc creates.
inline constexpr const char* kProducer = "srmpc " SRMPC_VERSION_STRING;
}  // namespace srmpc
