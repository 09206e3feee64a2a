# srmpc::results — presentation of what the controllers did: the HTML run report (`srmpc
# report`, figures drawn by scripts/plots/) and the bench suite's tables (`srmpc bench`).
# Depends on rnmpc; nothing below it depends on this.
srmpc_add_library(results
  SOURCES src/report.cpp src/bench_suite.cpp
  DEPS srmpc::selection srmpc::rnmpc srmpc::narx srmpc::sr_engine srmpc::common nlohmann_json::nlohmann_json)
