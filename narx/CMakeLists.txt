# srmpc::narx — the data-curation stage: Latin-hypercube excitation campaigns on the ESP plant,
# NARX-MISO regressor tables, scalers, splits and data-set files (from campaigns or a user's CSV).
# The model runtime (model.cpp, predictor.cpp, manifest.cpp) turns Pareto fronts into
# predictors with derivatives for the controllers.
srmpc_add_library(narx
  SOURCES
    src/lhs.cpp
    src/excitation.cpp
    src/campaign.cpp
    src/narx_builder.cpp
    src/scaler.cpp
    src/split.cpp
    src/dataset.cpp
    src/dataset_io.cpp
    src/output_set.cpp
    src/series_csv.cpp
    src/pipeline.cpp
    src/front_dataset.cpp
    src/model.cpp
    src/predictor.cpp
    src/manifest.cpp
    src/validation.cpp
    src/extrapolation.cpp
  DEPS srmpc::common srmpc::esp_model srmpc::sr_engine Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE_DEPS TBB::tbb)
