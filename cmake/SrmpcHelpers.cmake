# Small helpers so that every module, test and benchmark is declared the same way.

# -Wno-restrict: GCC 12 reports false positives inside std::string's operator+ at -O2
# (GCC bug 105651); everything else stays on.
set(SRMPC_WARNINGS -Wall -Wextra -Wpedantic -Wno-unused-parameter)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  list(APPEND SRMPC_WARNINGS -Wno-restrict)
else()
  # Clang (the fuzz build) does not know GCC's -Wmaybe-uninitialized, silenced by pragmas.
  list(APPEND SRMPC_WARNINGS -Wno-unknown-warning-option)
endif()

# Compile and link flags shared by every srmpc target (warnings and sanitizers).
function(srmpc_target_defaults target)
  target_compile_options(${target} PRIVATE ${SRMPC_WARNINGS})
  if(SRMPC_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=${SRMPC_SANITIZE} -fno-omit-frame-pointer
                                             -fno-sanitize-recover=all)
    target_link_options(${target} PRIVATE -fsanitize=${SRMPC_SANITIZE})
    if(SRMPC_SANITIZE MATCHES "thread")
      # The target_clones resolvers (ifuncs) run before the TSan runtime is initialised, and an
      # instrumented resolver crashes the loader: TSan builds get the baseline kernels only.
      target_compile_definitions(${target} PRIVATE SRMPC_NO_TARGET_CLONES)
    endif()
  endif()
  if(SRMPC_BUILD_FUZZERS)
    # Coverage feedback for libFuzzer in every srmpc target (the fuzz targets add its main).
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
  endif()
endfunction()

# srmpc_add_library(<module> SOURCES ... DEPS ...) defines srmpc_<module> with alias
# srmpc::<module>; public headers live in <module>/include/srmpc/<module>/.
# Each library is installed (lib/, headers under include/srmpc/<module>/) and exported as
# srmpc::<module> in the srmpcTargets export set (cmake/srmpcConfig.cmake.in). With the Python
# bindings on (SRMPC_BUILD_PYTHON) the libraries are compiled position-independent, because the
# extension module is a shared object that links them; -fno-semantic-interposition keeps GCC
# inlining within a translation unit as it does for the default PIE code.
function(srmpc_add_library module)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(srmpc_${module} STATIC ${ARG_SOURCES})
  add_library(srmpc::${module} ALIAS srmpc_${module})
  set_target_properties(srmpc_${module} PROPERTIES EXPORT_NAME ${module})
  target_include_directories(srmpc_${module} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
                                             PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(srmpc_${module} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  srmpc_target_defaults(srmpc_${module})
  if(SRMPC_BUILD_PYTHON)
    set_target_properties(srmpc_${module} PROPERTIES POSITION_INDEPENDENT_CODE ON)
    target_compile_options(srmpc_${module} PRIVATE -fno-semantic-interposition)
  endif()
  install(TARGETS srmpc_${module} EXPORT srmpcTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
          FILES_MATCHING PATTERN "*.h")
endfunction()

# srmpc_add_test(<name> SOURCES ... DEPS ... [LABELS ...]) builds one GoogleTest binary and
# registers each TEST with ctest. SRMPC_SOURCE_DIR, SRMPC_TEST_DATA_DIR (tests/data) and
# SRMPC_BIN_DIR are passed in as compile definitions (by srmpc::test_util) so tests can find the
# CLI and the test data without guessing. gtest_discover_tests gives every discovered test the
# SKIP_REGULAR_EXPRESSION "\[  SKIPPED \]" (checked with CMake 3.25), so ctest reports a
# GTEST_SKIP as "Skipped", not as passed; scripts/test.sh fails on such a skip unless
# tests/optional_tests.txt allows it.
function(srmpc_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} srmpc::test_util GTest::gtest GTest::gtest_main)
  srmpc_target_defaults(${name})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}"
                       WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
endfunction()

# srmpc_add_benchmark(<name> SOURCES ... DEPS ...) builds one Google Benchmark executable.
function(srmpc_add_benchmark name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} benchmark::benchmark)
  srmpc_target_defaults(${name})
endfunction()
