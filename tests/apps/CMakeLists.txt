# End-to-end tests of the srmpc program: flags, JSON keys, exit codes, files left behind.
srmpc_add_test(cli_tests
  SOURCES cli_plant_test.cpp
  DEPS srmpc::esp_model nlohmann_json::nlohmann_json)
add_dependencies(cli_tests srmpc)
