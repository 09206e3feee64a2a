# srmpc::rnmpc — the robust offset-free NMPC: the offset-free filter, the scenarios of
# SCENARIOS.md and their metrics (so far); the multi-model SQP and the controllers follow
# (issue 7).
srmpc_add_library(rnmpc
  SOURCES src/offset_free_filter.cpp src/scenario.cpp src/metrics.cpp
          src/mechanistic_predictor.cpp src/nmpc.cpp src/closed_loop.cpp
  DEPS srmpc::esp_model srmpc::qp srmpc::common Eigen3::Eigen nlohmann_json::nlohmann_json)
