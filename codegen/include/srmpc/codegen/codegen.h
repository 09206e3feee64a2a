// The embedded controller generator (`srmpc codegen`, docs/codegen.md): one SR controller of the
// models manifest written out as a self-contained C99 package that needs only libm. The package
// holds the chosen NARX pairs (values and first derivatives generated from their expression
// trees by sr_engine's C exporter), the offset-free filter, the envelope rows, the SQP as the
// controllers set it up and the dense active-set QP with its warm start: the library's
// algorithm (rnmpc::MultiModelNmpc on nlp::SqpSolver and qp::Solver), not a new one.
//
// What the generator does not implement it refuses (srmpc::Error naming the option): NMPC_MM
// (its predictor is the mechanistic plant with CVODES), a manifest controller entry with a key
// other than nominal / constraints / zones, the IPOPT backend, and QP settings other than
// warm-started solves without a time limit.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "srmpc/esp_model/model.h"
#include "srmpc/narx/manifest.h"
#include "srmpc/rnmpc/controllers.h"
#include "srmpc/rnmpc/nmpc.h"

namespace srmpc::codegen {

inline rnmpc::ControllerConfig DefaultController() {
  rnmpc::ControllerConfig c;
  c.kind = rnmpc::ControllerKind::kRnmpcMz;
  return c;
}

struct CodegenOptions {
  // Kind (NMPC_SRM, RNMPC_SZ, RNMPC_MZ), manifest entry and RNMPC_MZ's constraint zones.
  // Default RNMPC_MZ on every zone (a valid default: NMPC_MM is not generated).
  rnmpc::ControllerConfig controller = DefaultController();
  // The controller's options as the library would run it: tuning (horizons, weights, limits,
  // filter, cost scaling), constraint form, envelope back-off and the SQP / QP settings. The
  // envelope itself is an argument of every step of the generated controller.
  rnmpc::NmpcOptions nmpc;

  bool IsValid(std::string* error) const;
};

struct GeneratedFile {
  std::string name;  // file name inside the package folder
  std::string content;
};

struct GeneratedPackage {
  std::vector<GeneratedFile> files;
  std::vector<std::string> model_names;  // the pairs, in the generated model order
  std::vector<bool> constrained;         // per model: constraint model (else cost only)
  int first_nominal = 0;                 // the nominal before any set-point schedules one
};

// The package for `options` on `manifest` (the envelope constants and RNMPC_MZ's set-point zones
// come from `plant_model`). Throws srmpc::Error for invalid options, an unsupported controller or
// option (named), or models that do not load.
GeneratedPackage GenerateController(const esp::Model& plant_model,
                                    const narx::ModelsManifest& manifest,
                                    const CodegenOptions& options);

// The manifest controller entry's keys must all be ones the generator implements; throws
// srmpc::Error naming the first other key (`manifest_json` is the manifest file's JSON).
void CheckManifestEntryKeys(const nlohmann::json& manifest_json, const std::string& entry,
                            const std::string& source);

// Writes every file of the package into `dir` (created if missing) as one all-or-nothing set
// of atomic writes. Throws srmpc::Error.
void WritePackage(const GeneratedPackage& package, const std::filesystem::path& dir);

// `srmpc codegen` in one call: reads the manifest, refuses entry keys it does not implement
// (CheckManifestEntryKeys), generates for the nominal plant (esp::Model()) and writes the
// package into `out`. Returns the package written. Throws srmpc::Error.
GeneratedPackage WriteControllerPackage(const std::filesystem::path& manifest_path,
                                        const CodegenOptions& options,
                                        const std::filesystem::path& out);

}  // namespace srmpc::codegen
