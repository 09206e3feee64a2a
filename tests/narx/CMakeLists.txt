# Tests of srmpc::narx (suites are named Narx* so `ctest -R Narx` selects them). Campaigns use
# a few hundred samples so the whole module runs in seconds.
foreach(unit lhs excitation campaign narx_builder scaler split series_csv output_set dataset_io pipeline)
  srmpc_add_test(narx_${unit}_test SOURCES ${unit}_test.cpp DEPS srmpc::narx srmpc::esp_model)
endforeach()
# The CLI tests run the built program.
srmpc_add_test(narx_cli_test SOURCES cli_test.cpp DEPS srmpc::narx nlohmann_json::nlohmann_json)
add_dependencies(narx_cli_test srmpc)
# The model runtime (NarxModel, NarxPredictor, the models manifest). The no-allocation test
# replaces malloc, so it is a binary of its own.
foreach(unit model_runtime front_dataset predictor runtime_no_alloc manifest extrapolation)
  srmpc_add_test(narx_${unit}_test SOURCES ${unit}_test.cpp DEPS srmpc::narx srmpc::sr_engine)
endforeach()
add_dependencies(narx_front_dataset_test srmpc)  # runs `srmpc front upgrade`
srmpc_add_test(narx_validate_cli_test SOURCES validate_cli_test.cpp DEPS srmpc::narx srmpc::sr_engine)
add_dependencies(narx_validate_cli_test srmpc)
