# Benchmarks of srmpc::sr_engine: interpreter throughput, search throughput, and the DEAP
# baseline (Debian python3-deap, bench/sr_engine/deap_baseline.py) at equal wall time.
srmpc_add_benchmark(bench_sr_engine SOURCES bench_sr_engine.cpp DEPS srmpc::sr_engine)
target_compile_definitions(bench_sr_engine PRIVATE
  SRMPC_DEAP_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/deap_baseline.py")
# Exact recovery on Nguyen / Keijzer / Feynman problems at a fixed time budget (docs/results/sr_engine.md).
add_executable(bench_sr_recovery bench_sr_recovery.cpp)
target_link_libraries(bench_sr_recovery PRIVATE srmpc::sr_engine srmpc::common)
srmpc_target_defaults(bench_sr_recovery)
