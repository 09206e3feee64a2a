# libFuzzer targets for the readers of untrusted input (configure with the `fuzz` preset, clang
# only): the CSV reader, the Pareto-front, models-manifest, QP-problem, scenario, data-set,
# campaign, SR-checkpoint and robustness-study JSON readers and the infix parser. scripts/fuzz.sh builds them and runs each on its seed corpus
# (fuzz/corpus/<target>/). Every library is compiled with -fsanitize=fuzzer-no-link (coverage) and
# the sanitizers of SRMPC_SANITIZE; a target links -fsanitize=fuzzer (libFuzzer's main).
function(srmpc_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;DEFINES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  target_compile_definitions(${name} PRIVATE ${ARG_DEFINES})
  srmpc_target_defaults(${name})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endfunction()

srmpc_add_fuzzer(fuzz_csv SOURCES fuzz_csv.cpp DEPS srmpc::common)
srmpc_add_fuzzer(fuzz_infix SOURCES fuzz_infix.cpp DEPS srmpc::sr_engine)
srmpc_add_fuzzer(fuzz_front_json SOURCES fuzz_json_readers.cpp DEPS srmpc::sr_engine
                 DEFINES FUZZ_READER=1)
srmpc_add_fuzzer(fuzz_manifest_json SOURCES fuzz_json_readers.cpp DEPS srmpc::narx
                 DEFINES FUZZ_READER=2 SRMPC_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
srmpc_add_fuzzer(fuzz_qp_json SOURCES fuzz_json_readers.cpp DEPS srmpc::qp DEFINES FUZZ_READER=3)
srmpc_add_fuzzer(fuzz_scenario_json SOURCES fuzz_json_readers.cpp DEPS srmpc::rnmpc
                 DEFINES FUZZ_READER=4)
srmpc_add_fuzzer(fuzz_dataset_json SOURCES fuzz_json_readers.cpp DEPS srmpc::narx
                 DEFINES FUZZ_READER=5)
srmpc_add_fuzzer(fuzz_campaign_json SOURCES fuzz_json_readers.cpp DEPS srmpc::narx
                 DEFINES FUZZ_READER=6)
srmpc_add_fuzzer(fuzz_checkpoint_json SOURCES fuzz_json_readers.cpp DEPS srmpc::sr_engine
                 DEFINES FUZZ_READER=7)
srmpc_add_fuzzer(fuzz_study_json SOURCES fuzz_json_readers.cpp DEPS srmpc::rnmpc
                 DEFINES FUZZ_READER=8)
