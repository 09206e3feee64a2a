// srmpc manifest build — the models manifest from the shipped Pareto fronts and their data sets,
// by the rules of docs/rnmpc.md ("Building the manifest"; selection/manifest_build.h). Written
// atomically; scripts/fit_models.sh calls it after the fits.
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "command.h"
#include "srmpc/common/error.h"
#include "srmpc/narx/manifest.h"
#include "srmpc/selection/manifest_build.h"

namespace srmpc::cli {
namespace {

namespace po = boost::program_options;

int Build(int argc, char** argv) {
  const selection::ManifestBuildOptions d;
  po::options_description flags("flags");
  flags.add_options()("fronts", po::value<std::string>()->required(),
                      "folder holding <campaign>_<output>.json for single, zone1..zone4 and H, qc")(
      "datasets", po::value<std::string>()->required(),
      "srmpc narx --out folder of the fits' data: <campaign>/<output>/ (the validation split is "
      "used)")("out", po::value<std::string>()->required(),
               "the manifest to write (front paths relative to it)")(
      "nominal-loss-ratio", po::value<double>()->default_value(d.nominal_loss_ratio),
      "nominal candidates: validation loss within this x the front's lowest")(
      "alternates", po::value<int>()->default_value(d.alternates),
      "RNMPC_SZ's extra single-zone pairs")(
      "alternate-min-complexity", po::value<int>()->default_value(d.alternate_min_complexity),
      "smallest complexity of an alternate")(
      "alternate-loss-ratio", po::value<double>()->default_value(d.alternate_loss_ratio),
      "alternates' validation loss at most this x the nominal's (first pass)")(
      "alternate-max-nrmse", po::value<double>()->default_value(d.alternate_max_nrmse),
      "alternates' validation free-run NRMSE at most this [%] (first pass)")(
      "zone-rule", po::value<std::string>()->default_value(d.zone_rule),
      "how a zone front's member is picked: extrapolation (the extrapolation rule on the "
      "single-zone validation split) or free-run (the nominal rule)")(
      "json", po::bool_switch(), "print the chosen complexities as JSON");
  po::variables_map vm;
  int code = kExitOk;
  if (!ParseFlags(argv[0], "--fronts DIR --datasets DIR --out manifest.json [--json]", flags, argc,
                  argv, &vm, &code)) {
    return code;
  }
  selection::ManifestBuildOptions o;
  o.nominal_loss_ratio = vm["nominal-loss-ratio"].as<double>();
  o.alternates = vm["alternates"].as<int>();
  o.alternate_min_complexity = vm["alternate-min-complexity"].as<int>();
  o.alternate_loss_ratio = vm["alternate-loss-ratio"].as<double>();
  o.alternate_max_nrmse = vm["alternate-max-nrmse"].as<double>();
  o.zone_rule = vm["zone-rule"].as<std::string>();
  std::string error;
  if (!o.IsValid(&error)) {
    std::fprintf(stderr, "%s: %s (see %s --help)\n", argv[0], error.c_str(), argv[0]);
    return kExitUsage;
  }
  return RunGuarded(argv[0], [&] {
    const std::filesystem::path fronts = vm["fronts"].as<std::string>();
    const std::filesystem::path datasets = vm["datasets"].as<std::string>();
    const std::filesystem::path out = vm["out"].as<std::string>();
    OutputGuard guard;
    for (const char* c : {"single", "zone1", "zone2", "zone3", "zone4"}) {
      for (const char* y : {"H", "qc"}) {
        guard.Input("--fronts", fronts / (std::string(c) + "_" + y + ".json"));
        guard.InputDataset("--datasets", datasets / c / y);
      }
    }
    guard.Output("--out", out).Check();
    const selection::ManifestBuildResult r = selection::BuildManifest(fronts, datasets, out, o);
    for (const auto& w : r.warnings) std::fprintf(stderr, "%s: warning: %s\n", argv[0], w.c_str());
    narx::WriteManifest(out, r.manifest);
    nlohmann::json j = nlohmann::json::object();
    for (const auto& [name, pair] : r.manifest.pairs) {
      for (const auto& [output, model] : pair.models) j[name][output] = model.select.value;
    }
    if (vm["json"].as<bool>()) {
      PrintJson(j);
    } else {
      for (const auto& [name, pair] : r.manifest.pairs) {
        std::printf("%-16s H complexity %2d, qc complexity %2d\n", name.c_str(),
                    pair.models.at("H").select.value, pair.models.at("qc").select.value);
      }
    }
    std::fflush(stdout);
    std::fprintf(stderr, "%s: wrote %s\n", argv[0], out.string().c_str());
    return kExitOk;
  });
}

int Manifest(int argc, char** argv) {
  return RunAction(
      argc, argv,
      "usage: srmpc manifest build --fronts DIR --datasets DIR --out manifest.json [--json]\n",
      "build", Build);
}

}  // namespace

SRMPC_REGISTER_COMMAND("manifest",
                       "build the models manifest from the Pareto fronts (manifest build)",
                       Manifest);

}  // namespace srmpc::cli
