include(GoogleTest)

# Helpers shared by every test binary: paths to the test data in tests/data (see
# tests/data/README.md) and to the srmpc binary, and a way to run the CLI and capture its output
# and exit code.
add_library(srmpc_test_util STATIC common/test_util.cpp)
add_library(srmpc::test_util ALIAS srmpc_test_util)
target_include_directories(srmpc_test_util PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(srmpc_test_util PUBLIC GTest::gtest srmpc::common)
target_compile_definitions(srmpc_test_util PUBLIC
  SRMPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SRMPC_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
  SRMPC_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
srmpc_target_defaults(srmpc_test_util)

# One folder per module, mirroring the sources.
foreach(module common esp_model qp nlp sr_engine mpi narx rnmpc selection codegen results apps)
  add_subdirectory(${module})
endforeach()
add_subdirectory(docs)
# Conventions that span the libraries (Options defaults, Summary defaults).
add_subdirectory(conventions)
if(SRMPC_BUILD_PYTHON)
  add_subdirectory(python)
endif()
# The install test links a consumer against the installed static libraries, which under
# SRMPC_SANITIZE would need the sanitizer runtimes too: it runs in the release and debug presets.
if(NOT SRMPC_SANITIZE)
  add_subdirectory(install)
endif()
