# Tests of srmpc::sr_engine. Suites are named Sr* so `ctest -R Sr` selects them. Search tests
# use small fixed budgets; under a sanitizer build (SRMPC_SANITIZE) they use smaller ones via
# SRMPC_SR_SMALL_BUDGET.
set(SR_TEST_DEFS SRMPC_SR_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
if(SRMPC_SANITIZE)
  list(APPEND SR_TEST_DEFS SRMPC_SR_SMALL_BUDGET=1)
endif()

foreach(unit expression interpreter fast_math simplify options constant_fitter dataset mutation prune search checkpoint pareto template free_run island_exchange)
  srmpc_add_test(sr_${unit}_test SOURCES ${unit}_test.cpp DEPS srmpc::sr_engine)
  target_compile_definitions(sr_${unit}_test PRIVATE ${SR_TEST_DEFS})
endforeach()
# The fast kernels once more, compiled for baseline x86-64 (no target clones), with no link to
# the library: the SSE2 code path that CPUs without AVX2 run.
srmpc_add_test(sr_fast_math_baseline_test
  SOURCES fast_math_test.cpp ${PROJECT_SOURCE_DIR}/sr_engine/src/fast_math.cpp)
target_include_directories(sr_fast_math_baseline_test PRIVATE ${PROJECT_SOURCE_DIR}/sr_engine/include)
target_compile_definitions(sr_fast_math_baseline_test PRIVATE SRMPC_NO_TARGET_CLONES)
# The mutation and prune tests exercise internal parts (sr_engine/src).
target_include_directories(sr_mutation_test PRIVATE ${PROJECT_SOURCE_DIR}/sr_engine/src)
target_include_directories(sr_prune_test PRIVATE ${PROJECT_SOURCE_DIR}/sr_engine/src)
# Template expressions and guesses (also uses the internal grammar for random sub-expressions).
target_include_directories(sr_template_test PRIVATE ${PROJECT_SOURCE_DIR}/sr_engine/src)
target_link_libraries(sr_template_test PRIVATE ${CMAKE_DL_LIBS})

srmpc_add_test(sr_cli_test SOURCES cli_test.cpp DEPS srmpc::sr_engine LABELS cli)
target_compile_definitions(sr_cli_test PRIVATE ${SR_TEST_DEFS})
add_dependencies(sr_cli_test srmpc)

# fit as a long-running process: stop signals, checkpoints that know their run.
srmpc_add_test(sr_fit_run_cli_test SOURCES fit_run_cli_test.cpp DEPS srmpc::sr_engine LABELS cli)
target_compile_definitions(sr_fit_run_cli_test PRIVATE ${SR_TEST_DEFS})
add_dependencies(sr_fit_run_cli_test srmpc)

# Infix parser and exporters (issue 5: import / export of hand-typed and shipped models).
srmpc_add_test(sr_parser_test SOURCES parser_test.cpp DEPS srmpc::sr_engine)
target_include_directories(sr_parser_test PRIVATE ${PROJECT_SOURCE_DIR}/sr_engine/src)
srmpc_add_test(sr_export_test SOURCES export_test.cpp DEPS srmpc::sr_engine ${CMAKE_DL_LIBS})
target_include_directories(sr_export_test PRIVATE ${PROJECT_SOURCE_DIR}/sr_engine/src)
srmpc_add_test(sr_front_cli_test SOURCES front_cli_test.cpp DEPS srmpc::sr_engine srmpc::narx LABELS cli)
target_compile_definitions(sr_front_cli_test PRIVATE ${SR_TEST_DEFS})
add_dependencies(sr_front_cli_test srmpc)
# Template / guess flags of fit, templated members in front actions, srmpc baseline.
srmpc_add_test(sr_template_cli_test SOURCES template_cli_test.cpp DEPS srmpc::sr_engine LABELS cli)
target_compile_definitions(sr_template_cli_test PRIVATE ${SR_TEST_DEFS})
add_dependencies(sr_template_cli_test srmpc)
