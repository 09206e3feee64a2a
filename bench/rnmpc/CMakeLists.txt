srmpc_add_benchmark(bench_controller SOURCES bench_controller.cpp DEPS srmpc::rnmpc)
