# srmpc::rnmpc — the robust offset-free NMPC: offset-free filter, predictors (mechanistic and
# SR NARX pairs), the four controllers, the multi-model controller (its NLP solved by srmpc::nlp),
# the scenarios of docs/scenarios.md, the closed-loop runner, its metrics and run files, and the
# robustness campaigns.
srmpc_add_library(rnmpc
  SOURCES src/offset_free_filter.cpp src/backoff.cpp src/scenario.cpp src/metrics.cpp
          src/mechanistic_predictor.cpp src/nmpc.cpp src/closed_loop.cpp
          src/run_files.cpp src/nmpc_problem.cpp
          src/sr_predictor.cpp src/controllers.cpp src/robustness.cpp src/study_folder.cpp
  DEPS srmpc::nlp srmpc::esp_model srmpc::narx srmpc::qp srmpc::common Eigen3::Eigen nlohmann_json::nlohmann_json)
