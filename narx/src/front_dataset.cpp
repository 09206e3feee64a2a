#include "srmpc/narx/front_dataset.h"

#include "srmpc/common/error.h"

namespace srmpc::narx {
namespace {

bool Nested(const nlohmann::json& front_dataset) {
  return front_dataset.is_object() && front_dataset.contains("dataset_json") &&
         front_dataset["dataset_json"].is_object();
}

// The member `key` of `j` unless absent or null.
const nlohmann::json* Present(const nlohmann::json& j, const char* key) {
  if (!j.is_object()) return nullptr;
  const auto it = j.find(key);
  return it == j.end() || it->is_null() ? nullptr : &*it;
}

}  // namespace

const nlohmann::json& FrontDatasetJson(const nlohmann::json& front_dataset) {
  return Nested(front_dataset) ? front_dataset["dataset_json"] : front_dataset;
}

JsonReader FrontDatasetReader(const nlohmann::json& front_dataset, const std::string& where) {
  return JsonReader(FrontDatasetJson(front_dataset), where,
                    Nested(front_dataset) ? "dataset.dataset_json" : "dataset");
}

FrontScalerJson FindFrontScaler(const nlohmann::json& front_dataset, const std::string& where) {
  const nlohmann::json* outer = Present(front_dataset, "scaler");
  if (!Nested(front_dataset)) return {outer, outer ? "dataset.scaler" : ""};
  const nlohmann::json* inner = Present(front_dataset["dataset_json"], "scaler");
  if (inner && outer && *inner != *outer) {
    throw Error(where +
                ": dataset.scaler and dataset.dataset_json.scaler differ; a front stores its "
                "data set's scaler once (dataset.dataset_json.scaler): remove dataset.scaler, "
                "or make it equal");
  }
  if (inner) return {inner, "dataset.dataset_json.scaler"};
  return {outer, outer ? "dataset.scaler" : ""};
}

nlohmann::json WithScalerOnce(const nlohmann::json& front_dataset, const std::string& where) {
  const FrontScalerJson found = FindFrontScaler(front_dataset, where);
  nlohmann::json out = front_dataset;
  if (!Nested(front_dataset) || !out.contains("scaler")) return out;
  // A null copy says nothing; a non-null one equals the nested scaler (checked above) unless
  // the nested one is absent, in which case the copy is the only scaler and stays.
  if (out["scaler"].is_null() || found.path == "dataset.dataset_json.scaler") out.erase("scaler");
  return out;
}

}  // namespace srmpc::narx
