// The identity file of a robustness study folder, DIR/campaign.json (docs/formats.md,
// "campaign.json of a robustness study"): what the rows of DIR/episodes.csv mean. `srmpc
// robustness --resume` continues a folder only when the identity it would write now equals the
// stored one in every key below, so that one study never holds rows of two model sets, configs,
// seeds or controller lists.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace srmpc::rnmpc {

inline constexpr const char* kStudySchema = "srmpc.robustness_campaign";

// The keys that fix a study's rows: the seed and its generator, the controllers (with their
// ensembles), the campaign config (the draw ranges, as read), and the models (the manifest and
// every front it names, by content hash; null when no controller uses models).
const std::vector<std::string>& StudyIdentityKeys();

// campaign.json read strictly: schema kStudySchema, an integer version 1..
// kRobustnessSchemaVersion, "seed" an unsigned integer, "rng" a non-empty string (absent in
// version 1),
// "controllers" unique non-empty names (at least one), "config" an object, "models" (when
// present) null or {"manifest": string, "fronts": {name: string}}. Throws srmpc::Error naming
// the file and the field; returns the document.
nlohmann::json StudyIdentityFromJson(const nlohmann::json& j, const std::string& source);
nlohmann::json ReadStudyIdentity(const std::filesystem::path& campaign_json);

// Throws srmpc::Error ("--resume: FILE: models.fronts.x.json: ... in the stored run, ... now;
// ...") when `stored` and `current` differ in a key of StudyIdentityKeys().
void CheckStudyResume(const nlohmann::json& stored, const nlohmann::json& current,
                      const std::string& source);

}  // namespace srmpc::rnmpc
