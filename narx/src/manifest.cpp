#include "srmpc/narx/manifest.h"

#include <algorithm>
#include <set>

#include "srmpc/common/error.h"
#include "srmpc/common/json_io.h"

namespace srmpc::narx {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> StringList(const nlohmann::json& j, const char* key,
                                    const std::string& source) {
  const std::string at = source + ": " + key;
  if (!j.contains(key) || !j[key].is_array() || j[key].empty()) {
    throw Error(at + ": expected a non-empty array of names");
  }
  std::vector<std::string> out;
  std::set<std::string> seen;
  for (std::size_t i = 0; i < j[key].size(); ++i) {
    const auto& v = j[key][i];
    if (!v.is_string() || v.get<std::string>().empty()) {
      throw Error(at + "[" + std::to_string(i) + "]: expected a non-empty string");
    }
    if (!seen.insert(v.get<std::string>()).second) {
      throw Error(at + "[" + std::to_string(i) + "]: '" + v.get<std::string>() + "' appears twice");
    }
    out.push_back(v.get<std::string>());
  }
  return out;
}

void RejectUnknownKeys(const nlohmann::json& j, const std::set<std::string>& allowed,
                       const std::string& at) {
  for (const auto& [key, value] : j.items()) {
    if (!allowed.count(key)) throw Error(at + ": unknown key '" + key + "'");
  }
}

const std::string& RequirePair(const ModelsManifest& m, const nlohmann::json& v,
                               const std::string& at) {
  if (!v.is_string()) throw Error(at + ": expected a pair name (string)");
  const auto it = m.pairs.find(v.get<std::string>());
  if (it == m.pairs.end()) {
    throw Error(at + ": names pair '" + v.get<std::string>() +
                "', which \"pairs\" does not define");
  }
  return it->first;
}

}  // namespace

fs::path ModelsManifest::ResolveFront(const std::string& front) const {
  const fs::path p(front);
  return p.is_absolute() ? p : base_dir / p;
}

ModelsManifest ManifestFromJson(const nlohmann::json& j, const fs::path& base_dir,
                                const std::string& source) {
  if (!j.is_object()) throw Error(source + ": expected a JSON object");
  CheckSchema(j, kManifestSchema, kManifestSchemaVersion, source);
  RejectUnknownKeys(j,
                    {"schema", "schema_version", "producer", "description", "inputs", "outputs",
                     "pairs", "controllers", "regenerate"},
                    source);
  ModelsManifest m;
  m.base_dir = base_dir;
  m.source = source;
  m.inputs = StringList(j, "inputs", source);
  m.outputs = StringList(j, "outputs", source);
  if (!j.contains("pairs") || !j["pairs"].is_object() || j["pairs"].empty()) {
    throw Error(source + ": pairs: expected a non-empty object");
  }
  for (const auto& [name, pj] : j["pairs"].items()) {
    const std::string at = source + ": pairs." + name;
    if (!pj.is_object()) throw Error(at + ": expected an object");
    ManifestPair pair;
    for (const auto& [key, v] : pj.items()) {
      if (key == "zone") {
        if (!v.is_number_integer() || v.get<int>() < 0 || v.get<int>() > 4) {
          throw Error(at + ".zone: expected an integer 0..4 (0 = single-zone)");
        }
        pair.zone = v.get<int>();
        continue;
      }
      if (std::find(m.outputs.begin(), m.outputs.end(), key) == m.outputs.end()) {
        throw Error(at + ": unknown key '" + key + "' (not an output of \"outputs\" nor \"zone\")");
      }
      const std::string mat = at + "." + key;
      if (!v.is_object()) throw Error(mat + ": expected {\"front\": FILE, \"select\": {...}}");
      RejectUnknownKeys(v, {"front", "select"}, mat);
      if (!v.contains("front") || !v["front"].is_string() ||
          v["front"].get<std::string>().empty()) {
        throw Error(mat + ".front: expected a file name");
      }
      ManifestModel model;
      model.front = v["front"].get<std::string>();
      if (v.contains("select"))
        model.select = MemberSelection::FromJson(v["select"], mat + ".select");
      const fs::path file = m.ResolveFront(model.front);
      std::error_code ec;
      if (!fs::is_regular_file(file, ec)) {
        throw Error(mat + ".front: file " + file.string() + " does not exist");
      }
      // The front (read in full: a malformed front, a selection it cannot satisfy, is an error
      // of this manifest now, not of a later run) must predict the output it is listed under.
      const std::string predicts = NarxModel::FromFile(file, model.select).output();
      if (predicts != key) {
        throw Error(mat + ".front: " + file.string() + " predicts '" + predicts + "', not '" + key +
                    "'");
      }
      pair.models[key] = model;
    }
    for (const std::string& out : m.outputs) {
      if (!pair.models.count(out)) throw Error(at + ": no model for output '" + out + "'");
    }
    m.pairs[name] = pair;
  }
  if (j.contains("controllers")) {
    if (!j["controllers"].is_object()) throw Error(source + ": controllers: expected an object");
    for (const auto& [name, cj] : j["controllers"].items()) {
      const std::string at = source + ": controllers." + name;
      if (!cj.is_object()) throw Error(at + ": expected an object");
      RejectUnknownKeys(cj, {"nominal", "constraints", "zones"}, at);
      ManifestController c;
      if (cj.contains("nominal")) c.nominal = RequirePair(m, cj["nominal"], at + ".nominal");
      if (cj.contains("constraints")) {
        if (!cj["constraints"].is_array())
          throw Error(at + ".constraints: expected an array of pair names");
        for (std::size_t i = 0; i < cj["constraints"].size(); ++i) {
          c.constraints.push_back(
              RequirePair(m, cj["constraints"][i], at + ".constraints[" + std::to_string(i) + "]"));
        }
      }
      if (cj.contains("zones")) {
        if (!cj["zones"].is_object() || cj["zones"].empty()) {
          throw Error(at + ".zones: expected an object {\"1\": pair, ...}");
        }
        for (const auto& [zone, zv] : cj["zones"].items()) {
          if (zone.size() != 1 || zone[0] < '1' || zone[0] > '4') {
            throw Error(at + ".zones: key '" + zone + "' is not a zone 1..4");
          }
          c.zones[zone[0] - '0'] = RequirePair(m, zv, at + ".zones." + zone);
        }
      }
      if (c.nominal.empty() && c.zones.empty()) {
        throw Error(at + ": needs \"nominal\" (and \"constraints\") or \"zones\"");
      }
      m.controllers[name] = c;
    }
  }
  return m;
}

ModelsManifest ReadManifest(const fs::path& path) {
  const nlohmann::json j = ReadJsonFile(path);
  return ManifestFromJson(j, path.parent_path(), path.string());
}

nlohmann::json ManifestToJson(const ModelsManifest& m) {
  nlohmann::json pairs = nlohmann::json::object();
  for (const auto& [name, pair] : m.pairs) {
    nlohmann::json pj = nlohmann::json::object();
    for (const auto& [out, model] : pair.models)
      pj[out] = {{"front", model.front}, {"select", model.select.ToJson()}};
    pj["zone"] = pair.zone;
    pairs[name] = pj;
  }
  nlohmann::json controllers = nlohmann::json::object();
  for (const auto& [name, c] : m.controllers) {
    nlohmann::json cj = nlohmann::json::object();
    if (!c.nominal.empty()) cj["nominal"] = c.nominal;
    if (!c.constraints.empty()) cj["constraints"] = c.constraints;
    if (!c.zones.empty()) {
      nlohmann::json z = nlohmann::json::object();
      for (const auto& [zone, pair] : c.zones) z[std::to_string(zone)] = pair;
      cj["zones"] = z;
    }
    controllers[name] = cj;
  }
  return {{"schema", kManifestSchema},
          {"schema_version", kManifestSchemaVersion},
          {"inputs", m.inputs},
          {"outputs", m.outputs},
          {"pairs", pairs},
          {"controllers", controllers}};
}

void WriteManifest(const fs::path& path, const ModelsManifest& manifest) {
  WriteJsonFile(path, ManifestToJson(manifest));
}

NarxPredictor LoadPair(const ModelsManifest& manifest, const std::string& name) {
  const auto it = manifest.pairs.find(name);
  if (it == manifest.pairs.end()) {
    throw Error(manifest.source + ": no pair '" + name + "' in \"pairs\"");
  }
  std::vector<NarxModel> models;
  for (const std::string& out : manifest.outputs) {
    const ManifestModel& spec = it->second.models.at(out);
    NarxModel model = NarxModel::FromFile(manifest.ResolveFront(spec.front), spec.select);
    if (model.output() != out) {
      throw Error(manifest.source + ": pairs." + name + "." + out + ": front " + spec.front +
                  " predicts '" + model.output() + "', not '" + out + "'");
    }
    models.push_back(std::move(model));
  }
  try {
    return NarxPredictor(std::move(models), manifest.outputs, manifest.inputs);
  } catch (const Error& e) {
    throw Error(manifest.source + ": pairs." + name + ": " + e.what());
  }
}

}  // namespace srmpc::narx
