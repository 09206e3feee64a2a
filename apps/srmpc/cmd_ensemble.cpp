// srmpc ensemble select — automatic choice of RNMPC_MZ's constraint ensemble from a robustness
// campaign that ran several ensembles (docs/robustness.md, "Choosing the ensemble").
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "command.h"
#include "srmpc/common/error.h"
#include "srmpc/common/json_io.h"
#include "srmpc/rnmpc/robustness.h"

namespace srmpc::cli {
namespace {

namespace po = boost::program_options;

int Select(int argc, char** argv) {
  po::options_description flags("flags");
  flags.add_options()("campaign", po::value<std::string>()->required(),
                      "a finished `srmpc robustness --ensembles ...` folder")(
      "alpha", po::value<double>()->default_value(0.05),
      "significance level: an ensemble is acceptable unless it violates significantly more "
      "often than the best one (paired exact McNemar p < alpha)")(
      "json", po::bool_switch(), "print the choice as JSON");
  po::variables_map vm;
  int code = kExitOk;
  if (!ParseFlags(argv[0], "--campaign DIR [--alpha 0.05] [--json]", flags, argc, argv, &vm,
                  &code)) {
    return code;
  }
  return RunGuarded(argv[0], [&] {
    const std::filesystem::path path =
        std::filesystem::path(vm["campaign"].as<std::string>()) / "robustness.json";
    const nlohmann::json report = ReadJsonFile(path);
    CheckSchema(report, "srmpc.robustness", 1, path.string());
    const rnmpc::EnsembleChoice c = rnmpc::SelectEnsemble(report, vm["alpha"].as<double>());
    if (vm["json"].as<bool>()) {
      nlohmann::json j = {{"best", c.best}, {"chosen", c.chosen}, {"alpha", vm["alpha"].as<double>()}};
      for (const auto& e : c.candidates) {
        if (e.key == c.chosen) j["ensemble"] = e.ensemble;
        j["candidates"].push_back({{"key", e.key}, {"ensemble", e.ensemble},
                                   {"violation_episode_rate", e.rate},
                                   {"violation_episode_rate_ci95", {e.ci95.first, e.ci95.second}},
                                   {"solve_time_ms_mean", e.solve_mean_ms},
                                   {"mcnemar_p_vs_best", e.p_vs_best},
                                   {"acceptable", e.acceptable}});
      }
      PrintJson(j);
      return kExitOk;
    }
    for (const auto& e : c.candidates) {
      std::printf("  %-16s rate %.3f [%.3f, %.3f]  p vs best %.4g  %.3f ms%s%s\n", e.key.c_str(),
                  e.rate, e.ci95.first, e.ci95.second, e.p_vs_best, e.solve_mean_ms,
                  e.acceptable ? "  acceptable" : "", e.key == c.chosen ? "  <- chosen" : "");
    }
    std::string zones;
    for (const auto& e : c.candidates) {
      if (e.key != c.chosen) continue;
      for (size_t i = 0; i < e.ensemble.size(); ++i) zones += (i ? "," : "") + std::to_string(e.ensemble[i]);
    }
    std::printf("chosen ensemble: %s (srmpc scenario --controller RNMPC_MZ --ensemble %s)\n",
                c.chosen.c_str(), zones.c_str());
    return kExitOk;
  });
}

int Ensemble(int argc, char** argv) {
  const char* usage = "usage: srmpc ensemble select --campaign DIR [--alpha 0.05] [--json]\n";
  if (argc < 2) {
    std::cerr << usage;
    return kExitUsage;
  }
  const std::string action = argv[1];
  if (action == "--help" || action == "-h") {
    std::cout << usage;
    return kExitOk;
  }
  if (action != "select") {
    std::cerr << argv[0] << ": unknown action '" << action << "'\n" << usage;
    return kExitUsage;
  }
  std::string name = std::string(argv[0]) + " select";
  argv[1] = name.data();
  return Select(argc - 1, argv + 1);
}

}  // namespace

SRMPC_REGISTER_COMMAND("ensemble",
                       "choose RNMPC_MZ's constraint ensemble from a robustness campaign "
                       "(ensemble select)",
                       Ensemble);

}  // namespace srmpc::cli
