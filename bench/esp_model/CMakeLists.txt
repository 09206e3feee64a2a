srmpc_add_benchmark(bench_esp_sim SOURCES bench_esp_sim.cpp DEPS srmpc::esp_model)
