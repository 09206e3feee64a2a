srmpc_add_benchmark(bench_controller SOURCES bench_controller.cpp DEPS srmpc::rnmpc)
srmpc_add_benchmark(bench_sqp_ipopt SOURCES bench_sqp_ipopt.cpp DEPS srmpc::rnmpc)
