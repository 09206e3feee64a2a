# Benchmarks of srmpc::narx: campaign simulation and data-set structuring (issue target: the five
# default campaigns, 5 x 40,000 samples, generated and structured in <= 60 s on 2 cores).
srmpc_add_benchmark(bench_narx SOURCES bench_narx.cpp DEPS srmpc::narx srmpc::esp_model)
# The model runtime on the shipped models (NarxPredictor::Predict over Np = 8, with and without dY/dU).
srmpc_add_benchmark(bench_narx_runtime SOURCES bench_runtime.cpp DEPS srmpc::narx)
target_compile_definitions(bench_narx_runtime PRIVATE SRMPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
