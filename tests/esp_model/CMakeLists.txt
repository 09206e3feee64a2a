srmpc_add_test(esp_model_tests
  SOURCES
    parameters_test.cpp
    model_test.cpp
    steady_state_test.cpp
    envelope_test.cpp
    zones_test.cpp
    simulator_test.cpp
    series_test.cpp
    plant_test.cpp
    perturbation_test.cpp
  DEPS srmpc::esp_model)
