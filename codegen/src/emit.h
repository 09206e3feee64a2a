// The emitters of the generated package (codegen.cpp assembles their input): the size header,
// the model file, the build and README files, plus the fixed runtime sources embedded at build
// time (runtime_sources.cpp, from codegen/runtime/).
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "srmpc/codegen/codegen.h"
#include "srmpc/narx/predictor.h"

namespace srmpc::codegen {

// One model of the generated controller: a manifest pair, whether its envelope rows are
// constraints, and for RNMPC_MZ its zone (0 otherwise).
struct ModelChoice {
  std::string pair;
  bool constrained = true;
  int zone = 0;
};

struct EmitInput {
  const esp::Model& plant_model;
  const CodegenOptions& options;
  std::vector<ModelChoice> choices;
  std::vector<narx::NarxPredictor> pairs;  // one per choice
};

std::vector<GeneratedFile> EmitPackage(const EmitInput& in);

// Pieces of the package (package_files.cpp): RNMPC_MZ's set-point zone function (a stub
// returning 0 for the other controllers), the package's CMakeLists.txt and README.md.
void EmitZoneSchedule(const EmitInput& in, std::ostream& out);
std::string PackageCMake();
std::string PackageReadme(const EmitInput& in);

// The runtime sources, verbatim from codegen/runtime/ (file name, content).
const std::vector<GeneratedFile>& RuntimeSources();

}  // namespace srmpc::codegen
