// The models manifest (models/manifest.json, schema "srmpc.models_manifest" v1): which fronts
// and members make up each model pair (one model per output), and which pairs each controller
// uses as its nominal model, its constraint models or its per-zone models.
//
//   { "schema": "srmpc.models_manifest", "schema_version": 1,
//     "inputs": ["f", "zc"], "outputs": ["H", "qc"],
//     "pairs": { "single_nominal": { "H":  {"front": "fronts/single_H.json", "select": {"rule":
//     "best"}},
//                                    "qc": {"front": "fronts/single_qc.json", "select":
//                                    {"complexity": 11}}, "zone": 0 }, ... },
//     "controllers": { "NMPC_SRM": {"nominal": "single_nominal", "constraints":
//     ["single_nominal"]},
//                      "RNMPC_MZ": {"zones": {"1": "zone1", "2": "zone2", "3": "zone3", "4":
//                      "zone4"}} } }
//
// Front paths are relative to the manifest file (absolute paths are kept as they are). "select"
// is optional (default {"rule": "best"}); "zone" is 1..4 for a zone pair and 0 (default) for a
// single-zone pair.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "srmpc/narx/model.h"
#include "srmpc/narx/predictor.h"

namespace srmpc::narx {

inline constexpr const char* kManifestSchema = "srmpc.models_manifest";
inline constexpr int kManifestSchemaVersion = 1;

struct ManifestModel {
  std::string front;  // as written in the manifest (relative to the manifest's folder)
  MemberSelection select;
};

struct ManifestPair {
  std::map<std::string, ManifestModel> models;  // keyed by output name; one per output
  int zone = 0;                                 // 1..4 zone pair, 0 single-zone
};

struct ManifestController {
  std::string nominal;                   // pair name ("" for a zone-scheduled controller)
  std::vector<std::string> constraints;  // pair names
  std::map<int, std::string> zones;      // zone (1..4) -> pair name
};

struct ModelsManifest {
  std::filesystem::path base_dir;  // folder the front paths are relative to
  std::string source;              // file it was read from (for messages)
  std::vector<std::string> inputs, outputs;
  std::map<std::string, ManifestPair> pairs;
  std::map<std::string, ManifestController> controllers;
  // "controller_options" (optional object): settings every controller built from this manifest
  // applies (the disturbance estimator and the calibrated back-off table of `srmpc calibrate`,
  // with their provenance). Kept as JSON here; the controllers read it strictly
  // (rnmpc::ApplyManifestControllerOptions). Null when absent.
  nlohmann::json controller_options;

  // Absolute (or base-relative) path of a front named in the manifest.
  std::filesystem::path ResolveFront(const std::string& front) const;
};

// Parses and validates: schema/version, every pair has exactly one model per output and names
// existing front files, every controller names existing pairs. Errors name `source` and the
// JSON path ("pairs.zone1.H.front").
ModelsManifest ManifestFromJson(const nlohmann::json& j, const std::filesystem::path& base_dir,
                                const std::string& source);
ModelsManifest ReadManifest(const std::filesystem::path& path);

// What a run on this manifest depends on, by content: {"manifest": FileContentHash(path),
// "fronts": {front as written in the manifest: FileContentHash of the front file}}. A resumed
// run compares it with the one it stored (docs/reliability.md), so that one study never holds
// rows of two model sets. Throws srmpc::Error naming a front that cannot be read.
nlohmann::json ManifestIdentity(const ModelsManifest& manifest, const std::filesystem::path& path);
nlohmann::json ManifestToJson(const ModelsManifest& manifest);
// Writes atomically (temporary file + rename).
void WriteManifest(const std::filesystem::path& path, const ModelsManifest& manifest);

// The models of pair `name`, in the manifest's output order, as one predictor over the
// manifest's inputs. Throws srmpc::Error naming the manifest, the pair and the front.
NarxPredictor LoadPair(const ModelsManifest& manifest, const std::string& name);

}  // namespace srmpc::narx
