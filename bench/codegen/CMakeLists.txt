# The generated C controller against the library's (docs/codegen.md#speed).
srmpc_add_benchmark(bench_codegen SOURCES bench_codegen.cpp DEPS srmpc::codegen srmpc::rnmpc
                    ${CMAKE_DL_LIBS})
target_compile_definitions(bench_codegen PRIVATE SRMPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
