# srmpc::common — the few utilities every module needs: the version, the error type, atomic
# file writing, a strict CSV reader, JSON reading, output guarding, the parallel loop, timing,
# validation messages, running helper programs and stopping on signals. Nothing domain-specific lives here.
srmpc_add_library(common
  SOURCES src/atomic_file.cpp src/csv.cpp src/flag_list.cpp src/format.cpp src/interrupt.cpp src/json_io.cpp src/json_reader.cpp src/output_guard.cpp src/run_identity.cpp
          src/process.cpp
  DEPS nlohmann_json::nlohmann_json Threads::Threads)
