# The Options/Summary convention (CONTRIBUTING.md) over every library: defaults are valid, a
# default Summary says "not called".
srmpc_add_test(conventions_tests SOURCES conventions_test.cpp DEPS srmpc::results srmpc::selection srmpc::codegen LABELS conventions)
