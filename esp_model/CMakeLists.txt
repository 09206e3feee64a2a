# srmpc::esp_model — the mechanistic ESP plant of docs/plant.md: parameters, dynamics
# and Jacobian, CVODES integration, steady state and inverse, envelope, zones, plant wrapper.
srmpc_add_library(esp_model
  SOURCES
    src/parameters.cpp
    src/model.cpp
    src/steady_state.cpp
    src/envelope.cpp
    src/zones.cpp
    src/simulator.cpp
    src/plant.cpp
    src/sampled.cpp
    src/series.cpp
    src/step_response.cpp
    src/perturbation.cpp
  DEPS srmpc::common Eigen3::Eigen
  PRIVATE_DEPS SUNDIALS::cvodes_shared SUNDIALS::nvecserial_shared
               SUNDIALS::sunmatrixdense_shared SUNDIALS::sunlinsoldense_shared)
