#include "srmpc/codegen/codegen.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "emit.h"
#include "srmpc/common/atomic_file.h"
#include "srmpc/common/error.h"
#include "srmpc/common/json_io.h"
#include "srmpc/common/output_guard.h"
#include "srmpc/common/validation.h"
#include "srmpc/esp_model/steady_state.h"

namespace srmpc::codegen {
namespace {

using rnmpc::ControllerKind;

// The keys of a manifest controller entry whose meaning the generated controller implements.
const std::set<std::string>& ImplementedEntryKeys() {
  static const std::set<std::string> keys = {"nominal", "constraints", "zones"};
  return keys;
}

const narx::ManifestController& Entry(const narx::ModelsManifest& manifest,
                                      const std::string& name) {
  const auto it = manifest.controllers.find(name);
  if (it == manifest.controllers.end()) {
    throw Error(manifest.source + ": controllers." + name + " is missing");
  }
  return it->second;
}

std::string EntryName(const rnmpc::ControllerConfig& c) {
  return c.entry.empty() ? rnmpc::ToString(c.kind) : c.entry;
}

// NMPC_SRM and RNMPC_SZ (rnmpc::MakeController's SingleZoneModels): the nominal pair first,
// then the entry's constraint pairs; NMPC_SRM keeps its own pair only.
void SingleZoneModels(const narx::ModelsManifest& manifest, const CodegenOptions& o,
                      std::vector<ModelChoice>* out) {
  const narx::ManifestController& entry = Entry(manifest, EntryName(o.controller));
  if (entry.nominal.empty()) {
    throw Error(manifest.source + ": controllers." + EntryName(o.controller) + ".nominal is empty");
  }
  std::vector<std::string> pairs = {entry.nominal};
  for (const auto& p : entry.constraints) {
    if (std::find(pairs.begin(), pairs.end(), p) == pairs.end()) pairs.push_back(p);
  }
  if (o.controller.kind == ControllerKind::kNmpcSrm) pairs.resize(1);
  for (const auto& p : pairs) out->push_back({p, true, 0});
}

// RNMPC_MZ: the ensemble zones' pairs (constraint models, in the ensemble's order), then every
// other zone's pair as a cost-only model (any set-point can schedule it; the library adds the
// zones its scenario's set-points schedule), then the entry's extra constraint pairs.
void MultiZoneModels(const narx::ModelsManifest& manifest, const CodegenOptions& o,
                     std::vector<ModelChoice>* out) {
  const narx::ManifestController& entry = Entry(manifest, EntryName(o.controller));
  std::set<int> seen;
  for (int z : o.controller.ensemble) {
    if (z < 1 || z > 4)
      throw Error("RNMPC_MZ: ensemble zone " + std::to_string(z) + " is not 1..4");
    if (!seen.insert(z).second) {
      throw Error("RNMPC_MZ: zone " + std::to_string(z) + " is listed twice");
    }
  }
  if (seen.empty()) throw Error("RNMPC_MZ: the ensemble has no zone");
  std::vector<int> zones = o.controller.ensemble;
  for (int z = 1; z <= 4; ++z) {
    if (!seen.count(z)) zones.push_back(z);
  }
  for (int z : zones) {
    const auto it = entry.zones.find(z);
    if (it == entry.zones.end()) {
      throw Error(manifest.source + ": controllers." + EntryName(o.controller) +
                  ".zones has no pair for zone " + std::to_string(z));
    }
    out->push_back({it->second, seen.count(z) > 0, z});
  }
  for (const auto& p : entry.constraints) out->push_back({p, true, 0});
}

// The pair `name` as the generator needs it: outputs (H, qc) from inputs (f, zc).
narx::NarxPredictor LoadCheckedPair(const narx::ModelsManifest& manifest, const std::string& name) {
  narx::NarxPredictor pair = narx::LoadPair(manifest, name);
  const std::vector<std::string> outputs = {"H", "qc"}, inputs = {"f", "zc"};
  if (pair.output_names() != outputs || pair.input_names() != inputs) {
    throw Error("codegen: pair '" + name +
                "' must predict outputs (H, qc) from inputs (f, zc), in that order");
  }
  return pair;
}

}  // namespace

bool CodegenOptions::IsValid(std::string* error) const {
  if (!nmpc.IsValid(error)) return false;
  if (controller.kind == ControllerKind::kNmpcMm) {
    return Fail(error,
                "codegen.controller: NMPC_MM is not generated (its predictor is the mechanistic "
                "plant integrated by CVODES); use NMPC_SRM, RNMPC_SZ or RNMPC_MZ");
  }
  if (nmpc.solver != rnmpc::NlpSolver::kSqp) {
    return Fail(error, "codegen.solver: only the SQP is generated (not ipopt)");
  }
  if (nmpc.tuning.offset_filter != rnmpc::OffsetFilterKind::kPaper) {
    return Fail(error,
                "codegen.tuning.offset_filter: only the paper's filter is generated (not kalman)");
  }
  if (!nmpc.backoff_table.empty()) {
    return Fail(error,
                "codegen.backoff_table: per-step back-off tables are not generated (only the "
                "scalar envelope_backoff_m)");
  }
  if (!nmpc.sqp.qp.warm_start) {
    return Fail(error, "codegen.sqp.qp.warm_start: must be true (the generated QP warm-starts)");
  }
  if (nmpc.sqp.qp.time_limit_s != 0) {
    return Fail(error, "codegen.sqp.qp.time_limit_s: must be 0 (the generated QP has no clock)");
  }
  return true;
}

void CheckManifestEntryKeys(const nlohmann::json& manifest_json, const std::string& entry,
                            const std::string& source) {
  if (!manifest_json.is_object() || !manifest_json.contains("controllers") ||
      !manifest_json["controllers"].is_object() || !manifest_json["controllers"].contains(entry)) {
    throw Error(source + ": controllers." + entry + " is missing");
  }
  const nlohmann::json& e = manifest_json["controllers"][entry];
  if (!e.is_object()) throw Error(source + ": controllers." + entry + ": expected an object");
  for (const auto& [key, value] : e.items()) {
    if (!ImplementedEntryKeys().count(key)) {
      throw Error(source + ": controllers." + entry + "." + key +
                  ": not implemented by srmpc codegen (the generated controller supports "
                  "nominal, constraints and zones only); refusing rather than dropping it");
    }
  }
}

GeneratedPackage GenerateController(const esp::Model& plant_model,
                                    const narx::ModelsManifest& manifest,
                                    const CodegenOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw Error(error);
  if (!manifest.controller_options.is_null()) {
    throw Error(manifest.source +
                ": controller_options (the estimator and back-off table of srmpc calibrate) is "
                "not implemented by srmpc codegen; refusing rather than dropping it");
  }
  std::vector<ModelChoice> choices;
  if (options.controller.kind == ControllerKind::kRnmpcMz) {
    MultiZoneModels(manifest, options, &choices);
  } else {
    SingleZoneModels(manifest, options, &choices);
  }
  EmitInput in{plant_model, options, {}, {}};
  for (const ModelChoice& c : choices) {
    in.choices.push_back(c);
    in.pairs.push_back(LoadCheckedPair(manifest, c.pair));
  }
  GeneratedPackage package;
  package.files = EmitPackage(in);
  for (const ModelChoice& c : choices) {
    package.model_names.push_back(c.pair);
    package.constrained.push_back(c.constrained);
  }
  return package;
}

void WritePackage(const GeneratedPackage& package, const std::filesystem::path& dir) {
  CheckOutputTarget(dir, OutputKind::kFolder, "--out");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error("cannot create folder " + dir.string() + ": " + ec.message());
  AtomicFileSet set;
  for (const GeneratedFile& f : package.files) set.Add(dir / f.name, f.content);
  set.Commit();
}

GeneratedPackage WriteControllerPackage(const std::filesystem::path& manifest_path,
                                        const CodegenOptions& options,
                                        const std::filesystem::path& out) {
  std::string error;
  if (!options.IsValid(&error)) throw Error(error);
  const narx::ModelsManifest manifest = narx::ReadManifest(manifest_path);
  CheckManifestEntryKeys(ReadJsonFile(manifest_path), EntryName(options.controller),
                         manifest_path.string());
  const GeneratedPackage package = GenerateController(esp::Model(), manifest, options);
  WritePackage(package, out);
  return package;
}

}  // namespace srmpc::codegen
