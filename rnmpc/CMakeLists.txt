# srmpc::rnmpc — the robust offset-free NMPC: offset-free filter, predictors (mechanistic and
# SR NARX pairs), the four controllers, the multi-model SQP controller, the scenarios of
# docs/scenarios.md, the closed-loop runner, its metrics and run files.
srmpc_add_library(rnmpc
  SOURCES src/offset_free_filter.cpp src/scenario.cpp src/metrics.cpp
          src/mechanistic_predictor.cpp src/nmpc.cpp src/closed_loop.cpp
          src/run_files.cpp src/sqp_solver.cpp src/nmpc_problem.cpp src/ipopt_backend.cpp
          src/sr_predictor.cpp src/controllers.cpp src/select_nominal.cpp
          src/bench_suite.cpp src/ensemble_cover.cpp src/manifest_build.cpp
          src/report.cpp src/robustness.cpp
  DEPS srmpc::esp_model srmpc::narx srmpc::qp srmpc::common Eigen3::Eigen nlohmann_json::nlohmann_json)
# IPOPT is the peer backend only (--solver ipopt); without it IpoptBackend reports kUnavailable.
if(IPOPT_FOUND)
  target_link_libraries(srmpc_rnmpc PRIVATE PkgConfig::IPOPT)
  set_source_files_properties(src/ipopt_backend.cpp PROPERTIES COMPILE_DEFINITIONS SRMPC_HAVE_IPOPT=1)
endif()
