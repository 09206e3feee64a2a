# The generated C99 controller (srmpc codegen): compiled with the system C compiler and replayed
# against the library's closed-loop runs; the package's symbols; refusals; the CLI.
srmpc_add_test(codegen_tests SOURCES codegen_test.cpp DEPS srmpc::codegen srmpc::rnmpc)
add_dependencies(codegen_tests srmpc)
