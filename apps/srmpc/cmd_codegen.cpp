// srmpc codegen — an SR controller written out as a dependency-free C99 package
// (docs/codegen.md).
#include <cstdio>

#include "command.h"
#include "srmpc/codegen/codegen.h"
#include "srmpc/common/error.h"

namespace srmpc::cli {
namespace {

namespace po = boost::program_options;
using namespace srmpc::rnmpc;

int Codegen(int argc, char** argv) {
  po::options_description flags("flags");
  flags.add_options()("models", po::value<std::string>(),
                      "models manifest (default: models/manifest.json here, else the installed "
                      "share/srmpc/models, else in the source tree)")(
      "controller", po::value<std::string>()->required(),
      "NMPC_SRM, RNMPC_SZ or RNMPC_MZ, optionally with the manifest entry it reads "
      "(KIND:ENTRY); NMPC_MM is not generated")("ensemble",
                                                po::value<std::string>()->default_value("1,2,3,4"),
                                                "RNMPC_MZ constraint zones, e.g. 1,2")(
      "constraint-correction", po::value<std::string>()->default_value("none"),
      "offset correction of the constraint models: none (the paper's form), own or nominal")(
      "envelope-backoff", po::value<double>()->default_value(0.0),
      "tighten the predicted envelope band by this much on each side [m]")(
      "out", po::value<std::string>()->required(), "output folder of the package");
  po::variables_map vm;
  int code = kExitOk;
  if (!ParseFlags(argv[0],
                  "--controller NMPC_SRM|RNMPC_SZ|RNMPC_MZ[:ENTRY] [--ensemble 1,2,3,4] "
                  "[--constraint-correction none|own|nominal] [--envelope-backoff M] "
                  "[--models manifest.json] --out DIR",
                  flags, argc, argv, &vm, &code)) {
    return code;
  }
  return RunGuarded(argv[0], [&] {
    codegen::CodegenOptions options;
    try {
      options.controller = ParseControllerSpec(vm["controller"].as<std::string>());
    } catch (const Error& e) {
      throw Error(std::string("--controller: ") + e.what());
    }
    options.controller.ensemble = ParseIntList("ensemble", vm["ensemble"].as<std::string>(), 1, 4);
    const std::string form = vm["constraint-correction"].as<std::string>();
    if (!Parse(form, &options.nmpc.constraint_correction)) {
      throw Error("--constraint-correction: unknown form '" + form +
                  "' (use none, own or nominal)");
    }
    options.nmpc.envelope_backoff_m = vm["envelope-backoff"].as<double>();
    const auto manifest = FindManifest(vm.count("models") ? vm["models"].as<std::string>() : "");
    const std::string out = vm["out"].as<std::string>();
    OutputGuard guard;  // outputs never destroy an input (docs/reliability.md)
    guard.Input("--models", manifest).OutputFolder("--out", out).Check();
    const codegen::GeneratedPackage p = codegen::WriteControllerPackage(manifest, options, out);
    std::printf(
        "codegen %s: %zu files in %s, %zu models:", vm["controller"].as<std::string>().c_str(),
        p.files.size(), out.c_str(), p.model_names.size());
    for (std::size_t i = 0; i < p.model_names.size(); ++i) {
      std::printf(" %s%s", p.model_names[i].c_str(), p.constrained[i] ? "" : " (cost only)");
    }
    std::printf("\n");
    return kExitOk;
  });
}

}  // namespace

SRMPC_REGISTER_COMMAND("codegen",
                       "write an SR controller as a dependency-free C99 package (docs/codegen.md)",
                       Codegen);

}  // namespace srmpc::cli
