# End-to-end tests of the srmpc program: flags, JSON keys, exit codes, files left behind.
srmpc_add_test(cli_tests
  SOURCES cli_plant_test.cpp cli_scenario_test.cpp cli_controllers_test.cpp cli_reliability_test.cpp
  DEPS srmpc::esp_model srmpc::common nlohmann_json::nlohmann_json)
add_dependencies(cli_tests srmpc)
# srmpc robustness end to end: files, thread-count independence, --resume after a kill.
srmpc_add_test(cli_robustness_tests
  SOURCES cli_robustness_test.cpp
  DEPS srmpc::common nlohmann_json::nlohmann_json)
add_dependencies(cli_robustness_tests srmpc)
# Bad input of every class through the CLI (physics, scenarios, fronts, numbers, QP scaling) and
# SIGINT/SIGTERM/SIGHUP during long commands.
srmpc_add_test(cli_bad_input_tests
  SOURCES cli_bad_input_test.cpp
  DEPS srmpc::common nlohmann_json::nlohmann_json)
add_dependencies(cli_bad_input_tests srmpc)
# The bad-input campaign over every subcommand (tests/apps/bad_input_campaign.py, ~10 s): every
# bad invocation exits 1 or 2, names what failed, and changes or leaves nothing.
add_test(NAME CliBadInputCampaign
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/bad_input_campaign.py $<TARGET_FILE:srmpc>)
set_tests_properties(CliBadInputCampaign PROPERTIES LABELS apps TIMEOUT 600)
