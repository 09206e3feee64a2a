# srmpc::selection — choosing and calibrating what the controllers run: constraint members
# from the fronts by band coverage (`ensemble select --fronts`), the manifest rules (`manifest
# build`), the nominal pair by closed-loop test (`select-nominal`), the conformal calibration
# of the envelope back-offs (`srmpc calibrate`) and the risk–performance study (`risk-curve`). Depends on rnmpc (the controllers and the robustness episodes).
srmpc_add_library(selection
  SOURCES src/conformal.cpp src/calibration.cpp src/risk_curve.cpp src/ensemble_cover.cpp
          src/manifest_build.cpp src/select_nominal.cpp
  DEPS srmpc::rnmpc srmpc::narx srmpc::sr_engine srmpc::esp_model srmpc::common
       nlohmann_json::nlohmann_json)
