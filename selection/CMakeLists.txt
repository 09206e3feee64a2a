# srmpc::selection — choosing and calibrating what the controllers run: the conformal
# calibration of the envelope back-offs (`srmpc calibrate`) and the risk–performance study
# (`srmpc risk-curve`). Depends on rnmpc (the controllers and the robustness episodes).
srmpc_add_library(selection
  SOURCES src/conformal.cpp src/calibration.cpp src/risk_curve.cpp
  DEPS srmpc::rnmpc srmpc::narx srmpc::esp_model srmpc::common nlohmann_json::nlohmann_json)
