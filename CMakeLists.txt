cmake_minimum_required(VERSION 3.24)

include(cmake/SrmpcVersion.cmake)
srmpc_read_version(SRMPC_VERSION)
project(srmpc VERSION ${SRMPC_VERSION} LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SRMPC_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SRMPC_BUILD_BENCHMARKS "Build the Google Benchmark executables in bench/" ON)
option(SRMPC_BUILD_FUZZERS "Build the libFuzzer targets in fuzz/ (clang only; the fuzz preset)" OFF)
set(SRMPC_SANITIZE "" CACHE STRING "Sanitizers to enable: empty, or 'address,undefined'")

# Repeat builds (CI builds two presets of the same sources) reuse ccache's objects when present.
find_program(SRMPC_CCACHE ccache)
if(SRMPC_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_C_COMPILER_LAUNCHER ${SRMPC_CCACHE})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${SRMPC_CCACHE})
endif()

# Every executable lands in <build>/bin.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

include(GNUInstallDirs)
include(cmake/SrmpcHelpers.cmake)
include(cmake/SrmpcDependencies.cmake)

# The Python module (python/, docs/python.md) links the libraries into one extension, so it must
# be known before they are declared (they are then compiled position-independent). Off by default
# under sanitizers: a sanitized extension cannot be loaded by an uninstrumented interpreter.
if(pybind11_FOUND AND NOT SRMPC_SANITIZE)
  set(SRMPC_PYTHON_DEFAULT ON)
else()
  set(SRMPC_PYTHON_DEFAULT OFF)
endif()
option(SRMPC_BUILD_PYTHON "Build the Python module (needs pybind11-dev, python3-numpy)" ${SRMPC_PYTHON_DEFAULT})
if(SRMPC_BUILD_PYTHON AND NOT pybind11_FOUND)
  message(FATAL_ERROR "SRMPC_BUILD_PYTHON is ON but pybind11 (Debian pybind11-dev) or the Python "
                      "headers for ${Python3_EXECUTABLE} were not found")
endif()

# Libraries, in dependency order (docs: README "How the modules fit").
add_subdirectory(common)
add_subdirectory(esp_model)
add_subdirectory(qp)
add_subdirectory(nlp)
add_subdirectory(sr_engine)
add_subdirectory(mpi)
add_subdirectory(narx)
add_subdirectory(rnmpc)
add_subdirectory(selection)
add_subdirectory(codegen)
add_subdirectory(results)

add_subdirectory(apps)
if(SRMPC_BUILD_PYTHON)
  add_subdirectory(python)
endif()

include(cmake/SrmpcInstall.cmake)

if(SRMPC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SRMPC_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(SRMPC_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SRMPC_BUILD_FUZZERS needs clang (libFuzzer); use the fuzz preset")
  endif()
  add_subdirectory(fuzz)
endif()
