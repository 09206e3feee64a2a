// The "dataset" object of a Pareto front fitted on a NARX data-set folder, and where its scaler
// is. `srmpc fit --dataset` stores the folder's whole dataset.json under "dataset_json" (the
// sr_engine front keeps "dataset" as pass-through metadata). Front schema v3 stores the scaler
// once, inside that copy (`dataset.dataset_json.scaler`); v1/v2 fronts also carry a copy beside
// it (`dataset.scaler`, null when the data set had none); a hand-made front's "dataset" may be a
// dataset.json itself (`dataset.scaler`). docs/formats.md, "Pareto-front JSON".
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "srmpc/common/json_reader.h"

namespace srmpc::narx {

// The dataset.json a front was fitted on: `front_dataset["dataset_json"]` when it is an object,
// else `front_dataset` itself.
const nlohmann::json& FrontDatasetJson(const nlohmann::json& front_dataset);

// A reader of FrontDatasetJson(front_dataset) whose path is "dataset.dataset_json" or "dataset"
// inside the front file `where`.
JsonReader FrontDatasetReader(const nlohmann::json& front_dataset, const std::string& where);

// The scaler object of a front's dataset metadata (null when it has none) and its JSON path.
struct FrontScalerJson {
  const nlohmann::json* json = nullptr;
  std::string path;  // "dataset.dataset_json.scaler" or "dataset.scaler"
};

// Finds the one scaler: `dataset.dataset_json.scaler`, else `dataset.scaler` (a null value
// counts as absent: the v1/v2 writer stored null for a data set without one). When both are
// present they must be equal JSON; otherwise throws srmpc::Error naming `where` and both
// paths, since the runtime cannot know which one the model was fitted with.
FrontScalerJson FindFrontScaler(const nlohmann::json& front_dataset, const std::string& where);

// `front_dataset` in the form v3 writes: the copy `dataset.scaler` dropped when it is null or
// duplicates `dataset.dataset_json.scaler` (checked as FindFrontScaler does). Everything else
// is kept as it is.
nlohmann::json WithScalerOnce(const nlohmann::json& front_dataset, const std::string& where);

}  // namespace srmpc::narx
