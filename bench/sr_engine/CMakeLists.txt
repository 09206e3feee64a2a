# Benchmarks of srmpc::sr_engine: interpreter throughput, search throughput, and the DEAP
# baseline (Debian python3-deap, bench/sr_engine/deap_baseline.py) at equal wall time.
srmpc_add_benchmark(bench_sr_engine SOURCES bench_sr_engine.cpp DEPS srmpc::sr_engine)
target_compile_definitions(bench_sr_engine PRIVATE
  SRMPC_DEAP_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/deap_baseline.py")
