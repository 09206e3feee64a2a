#include "srmpc/narx/manifest.h"

#include <algorithm>
#include <set>

#include "srmpc/common/error.h"
#include "srmpc/common/json_io.h"
#include "srmpc/common/run_identity.h"

namespace srmpc::narx {
namespace {

namespace fs = std::filesystem;

// A non-empty array of distinct non-empty names.
std::vector<std::string> NameList(const JsonReader& j, const std::string& key) {
  const JsonReader list = j.Array(key);
  if (list.size() == 0) list.Fail("expected a non-empty array of names");
  std::vector<std::string> out;
  std::set<std::string> seen;
  for (const JsonReader& e : list.Elements()) {
    const std::string name = e.AsString();
    if (name.empty()) e.Fail("expected a non-empty string");
    if (!seen.insert(name).second) e.Fail("'" + name + "' appears twice");
    out.push_back(name);
  }
  return out;
}

void RejectUnknownKeys(const JsonReader& j, const std::set<std::string>& allowed) {
  for (const auto& [key, value] : j.Members()) {
    if (!allowed.count(key)) j.Fail("unknown key '" + key + "'");
  }
}

const std::string& RequirePair(const ModelsManifest& m, const JsonReader& v) {
  const std::string name = v.AsString();
  const auto it = m.pairs.find(name);
  if (it == m.pairs.end()) v.Fail("names pair '" + name + "', which \"pairs\" does not define");
  return it->first;
}

// pairs.<name>.<output>: the front file and member selection of one output's model. The front
// is read in full now (a malformed front, a selection it cannot satisfy, is an error of this
// manifest, not of a later run) and must predict the output it is listed under.
ManifestModel ReadPairModel(const ModelsManifest& m, const JsonReader& v,
                            const std::string& output) {
  if (!v.IsObject()) v.Fail("expected {\"front\": FILE, \"select\": {...}}");
  RejectUnknownKeys(v, {"front", "select"});
  ManifestModel model;
  model.front = v.String("front");
  if (model.front.empty()) v.Fail("front", "expected a file name");
  if (v.Has("select")) model.select = MemberSelection::FromJson(v.At("select"));
  const fs::path file = m.ResolveFront(model.front);
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) v.Fail("front", "file " + file.string() + " does not exist");
  const std::string predicts = NarxModel::FromFile(file, model.select).output();
  if (predicts != output) {
    v.Fail("front", file.string() + " predicts '" + predicts + "', not '" + output + "'");
  }
  return model;
}

ManifestPair ReadPair(const ModelsManifest& m, const JsonReader& pj) {
  pj.RequireObject();
  ManifestPair pair;
  for (const auto& [key, v] : pj.Members()) {
    if (key == "zone") {
      pair.zone = static_cast<int>(v.AsInteger(0, 4));  // 0 = single-zone
    } else if (std::find(m.outputs.begin(), m.outputs.end(), key) == m.outputs.end()) {
      pj.Fail("unknown key '" + key + "' (not an output of \"outputs\" nor \"zone\")");
    } else {
      pair.models[key] = ReadPairModel(m, v, key);
    }
  }
  for (const std::string& out : m.outputs) {
    if (!pair.models.count(out)) pj.Fail("no model for output '" + out + "'");
  }
  return pair;
}

ManifestController ReadController(const ModelsManifest& m, const JsonReader& cj) {
  cj.RequireObject();
  RejectUnknownKeys(cj, {"nominal", "constraints", "zones"});
  ManifestController c;
  if (cj.Has("nominal")) c.nominal = RequirePair(m, cj.At("nominal"));
  if (const auto constraints = cj.OptionalArray("constraints")) {
    for (const JsonReader& e : constraints->Elements()) c.constraints.push_back(RequirePair(m, e));
  }
  if (const auto zones = cj.OptionalObject("zones")) {
    if (zones->size() == 0) zones->Fail("expected an object {\"1\": pair, ...}");
    for (const auto& [zone, zv] : zones->Members()) {
      if (zone.size() != 1 || zone[0] < '1' || zone[0] > '4') {
        zones->Fail("key '" + zone + "' is not a zone 1..4");
      }
      c.zones[zone[0] - '0'] = RequirePair(m, zv);
    }
  }
  if (c.nominal.empty() && c.zones.empty()) {
    cj.Fail("needs \"nominal\" (and \"constraints\") or \"zones\"");
  }
  return c;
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
  const JsonReader r(j, source);
  RejectUnknownKeys(r, {"schema", "schema_version", "producer", "description", "inputs", "outputs",
                        "pairs", "controllers", "regenerate", "controller_options"});
  ModelsManifest m;
  m.base_dir = base_dir;
  m.source = source;
  m.inputs = NameList(r, "inputs");
  m.outputs = NameList(r, "outputs");
  const JsonReader pairs = r.Object("pairs");
  if (pairs.size() == 0) pairs.Fail("expected a non-empty object");
  for (const auto& [name, pj] : pairs.Members()) m.pairs[name] = ReadPair(m, pj);
  if (const auto controllers = r.OptionalObject("controllers")) {
    for (const auto& [name, cj] : controllers->Members()) {
      m.controllers[name] = ReadController(m, cj);
    }
  }
  if (const auto options = r.OptionalObject("controller_options"))
    m.controller_options = options->json();
  return m;
}

ModelsManifest ReadManifest(const fs::path& path) {
  const nlohmann::json j = ReadJsonFile(path);
  return ManifestFromJson(j, path.parent_path(), path.string());
}

nlohmann::json ManifestIdentity(const ModelsManifest& manifest, const fs::path& path) {
  nlohmann::json fronts = nlohmann::json::object();
  for (const auto& [name, pair] : manifest.pairs) {
    for (const auto& [out, model] : pair.models) {
      if (!fronts.contains(model.front)) {
        fronts[model.front] = FileContentHash(manifest.ResolveFront(model.front));
      }
    }
  }
  return {{"manifest", FileContentHash(path)}, {"fronts", fronts}};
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
  nlohmann::json j = {{"schema", kManifestSchema},
                      {"schema_version", kManifestSchemaVersion},
                      {"inputs", m.inputs},
                      {"outputs", m.outputs},
                      {"pairs", pairs},
                      {"controllers", controllers}};
  if (!m.controller_options.is_null()) j["controller_options"] = m.controller_options;
  return j;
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
