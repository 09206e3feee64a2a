#include "srmpc/rnmpc/study_folder.h"

#include <set>

#include "srmpc/common/error.h"
#include "srmpc/common/json_io.h"
#include "srmpc/common/json_reader.h"
#include "srmpc/common/run_identity.h"
#include "srmpc/rnmpc/robustness.h"

namespace srmpc::rnmpc {

const std::vector<std::string>& StudyIdentityKeys() {
  static const std::vector<std::string> keys = {"rng", "seed", "controllers", "config", "models"};
  return keys;
}

namespace {

// "models": null, or the manifest's and the fronts' content hashes (narx::ManifestIdentity).
void CheckModelsIdentity(const JsonReader& in) {
  const JsonReader models = in.At("models");
  if (models.json().is_null()) return;
  models.RequireObject();
  if (models.String("manifest").empty()) models.Fail("manifest", "empty hash");
  for (const auto& [name, hash] : models.Object("fronts").Members()) {
    if (name.empty()) models.Fail("fronts", "a front with an empty name");
    if (hash.AsString().empty()) hash.Fail("empty hash");
  }
}

}  // namespace

nlohmann::json StudyIdentityFromJson(const nlohmann::json& j, const std::string& source) {
  CheckSchema(j, kStudySchema, kRobustnessSchemaVersion, source);
  const JsonReader in(j, source);
  in.Unsigned("seed");
  // Version 1 folders (before srmpc::Rng) have no "rng"; they are read, and a resume refuses
  // them because the identity differs.
  if ((in.Has("rng") || j["schema_version"] != 1) && in.String("rng").empty()) {
    in.Fail("rng", "empty name");
  }
  const std::vector<std::string> controllers = in.StringArray("controllers");
  if (controllers.empty()) in.Fail("controllers", "no controller");
  std::set<std::string> seen;
  for (std::size_t i = 0; i < controllers.size(); ++i) {
    const std::string key = "controllers[" + std::to_string(i) + "]";
    if (controllers[i].empty()) in.Fail(key, "empty name");
    if (!seen.insert(controllers[i]).second) in.Fail(key, "'" + controllers[i] + "' twice");
  }
  in.Object("config");
  if (in.Has("models")) CheckModelsIdentity(in);
  return j;
}

nlohmann::json ReadStudyIdentity(const std::filesystem::path& campaign_json) {
  return StudyIdentityFromJson(ReadJsonFile(campaign_json), campaign_json.string());
}

void CheckStudyResume(const nlohmann::json& stored, const nlohmann::json& current,
                      const std::string& source) {
  const std::string diff = IdentityDifference(stored, current, StudyIdentityKeys());
  if (diff.empty()) return;
  throw Error("--resume: " + source + ": " + diff +
              " (resume with the same --seed, --controllers, --ensembles, --config and --models, "
              "the same manifest and fronts, and a folder written by this version)");
}

}  // namespace srmpc::rnmpc
