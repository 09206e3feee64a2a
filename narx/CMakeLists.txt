# srmpc::narx — the data-curation stage: Latin-hypercube excitation campaigns on the ESP plant,
# NARX-MISO regressor tables, scalers, splits and data-set files (from campaigns or a user's CSV).
# The NARX predictor runtime joins this library later in its own files.
srmpc_add_library(narx
  SOURCES
    src/random.cpp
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
  DEPS srmpc::common srmpc::esp_model Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE_DEPS TBB::tbb)
