# bench_qp: MPC-shaped QPs (cold and warm, median and p99) and the Maros–Mészáros set solved by
# srmpc::qp and, when IPOPT is found, by IPOPT in the same run (per-problem time ratio table).
set(BENCH_QP_SOURCES bench_qp.cpp mpc_problem.cpp)
if(IPOPT_FOUND)
  list(APPEND BENCH_QP_SOURCES ipopt_qp.cpp)
endif()
srmpc_add_benchmark(bench_qp SOURCES ${BENCH_QP_SOURCES} DEPS srmpc::qp)
target_compile_definitions(bench_qp PRIVATE SRMPC_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
if(IPOPT_FOUND)
  target_link_libraries(bench_qp PRIVATE PkgConfig::IPOPT)
  target_compile_definitions(bench_qp PRIVATE SRMPC_HAVE_IPOPT=1)
endif()
