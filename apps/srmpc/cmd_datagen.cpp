// srmpc datagen: simulate Latin-hypercube excitation campaigns on the ESP plant and write their
// time series (DIR/<campaign>/campaign.csv + campaign.json). See docs/narx.md.
#include <chrono>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <sstream>

#include "command.h"
#include "srmpc/common/error.h"
#include "srmpc/common/json_io.h"
#include "srmpc/common/json_reader.h"
#include "srmpc/esp_model/model.h"
#include "srmpc/esp_model/perturbation.h"
#include "srmpc/narx/campaign.h"
#include "srmpc/narx/pipeline.h"

namespace {

namespace po = boost::program_options;
using srmpc::Error;

int Run(int argc, char** argv) {
  const std::string cmd = "srmpc datagen";
  std::string campaign, out, box, disturbances;
  int samples = 0, hold_min = 0, hold_max = 0, threads = 0, period = 0;
  unsigned long long seed = 1;
  double sigma_H = 0, sigma_qc = 0;
  po::options_description flags("Options");
  flags.add_options()("campaign", po::value(&campaign)->required(),
                      "single, zone1, zone2, zone3, zone4 or all")(
      "samples", po::value(&samples)->default_value(40000),
      "recorded samples (30 s each) per campaign")(
      "seed", po::value(&seed)->default_value(1),
      "seed; streams derive from (seed, campaign name)")(
      "out", po::value(&out)->required(), "output directory (one subfolder per campaign)")(
      "noise", po::bool_switch(), "add seeded Gaussian measurement noise to H and q_c")(
      "noise-sigma-H", po::value(&sigma_H)->default_value(0.1),
      "noise standard deviation on H [m]")("noise-sigma-qc",
                                           po::value(&sigma_qc)->default_value(0.01),
                                           "noise standard deviation on q_c [m3/h]")(
      "disturbances", po::value(&disturbances)->default_value("nominal"),
      "nominal (constant p_m, p_r) or slow (piecewise-linear random p_m, p_r)")(
      "disturbance-period", po::value(&period)->default_value(240),
      "slow disturbances: samples between random knots")(
      "box", po::value(&box), "level box f_min,f_max,zc_min,zc_max (overrides the campaign's)")(
      "hold-min", po::value(&hold_min)->default_value(1), "shortest hold of a level [samples]")(
      "hold-max", po::value(&hold_max)->default_value(150), "longest hold of a level [samples]")(
      "threads", po::value(&threads)->default_value(0), "TBB worker threads (0 = all cores)")(
      "perturb", po::value<std::string>(),
      "perturbation JSON (wear, mu_scale, rho_scale, IP_scale, kc_scale, dpr_Pa, dpm_Pa): record "
      "the data on that perturbed plant (docs/robustness.md)")("quiet", po::bool_switch(),
                                                               "no progress line on stderr");
  po::variables_map vm;
  int exit_code = 0;
  if (!srmpc::cli::ParseFlags(cmd, "--campaign NAME|all --out DIR [options]", flags, argc, argv,
                              &vm, &exit_code)) {
    return exit_code;
  }
  return srmpc::cli::RunGuarded(cmd, [&] {
    std::vector<std::string> names;
    if (campaign == "all") {
      names = srmpc::narx::DefaultCampaignNames();
    } else {
      names = {campaign};
      std::vector<std::string> known = srmpc::narx::DefaultCampaignNames();
      known.push_back("all");
      srmpc::cli::RequireChoice("--campaign", campaign, known);
    }
    srmpc::cli::OutputGuard guard;
    guard.OutputFolder("--out", out);
    // --perturb: the plant the data come from, and its pressures (the offsets shift the nominal
    // disturbances and the slow-disturbance ranges alike).
    srmpc::esp::Perturbation perturbation;
    nlohmann::json perturbation_json;
    if (vm.count("perturb")) {
      const std::string path = vm["perturb"].as<std::string>();
      perturbation_json = srmpc::ReadJsonFile(path);
      const srmpc::JsonReader in(perturbation_json, path);
      in.RequireObject();
      for (const auto& [key, value] : in.Members()) {
        double* field = key == "wear"        ? &perturbation.wear
                        : key == "mu_scale"  ? &perturbation.mu_scale
                        : key == "rho_scale" ? &perturbation.rho_scale
                        : key == "IP_scale"  ? &perturbation.IP_scale
                        : key == "kc_scale"  ? &perturbation.kc_scale
                        : key == "dpr_Pa"    ? &perturbation.dpr_Pa
                        : key == "dpm_Pa"    ? &perturbation.dpm_Pa
                                             : nullptr;
        if (!field) {
          in.Fail(key, "unknown key '" + key +
                           "' (a perturbation has wear, mu_scale, rho_scale, IP_scale, kc_scale, "
                           "dpr_Pa, dpm_Pa)");
        }
        *field = value.AsNumber();
      }
      std::string error;
      if (!perturbation.IsValid(srmpc::esp::Parameters(), srmpc::esp::Disturbances(), &error)) {
        throw Error(path + ": " + error);
      }
      guard.Input("--perturb", path);
    }
    guard.Check();  // docs/reliability.md
    std::vector<srmpc::narx::CampaignOptions> options;
    for (const auto& name : names) {
      auto o = srmpc::narx::DefaultCampaignOptions(name);
      o.seed = seed;
      o.excitation.num_samples = samples;
      o.excitation.hold_min_samples = hold_min;
      o.excitation.hold_max_samples = hold_max;
      o.noise.enabled = vm["noise"].as<bool>();
      o.noise.sigma_H_m = sigma_H;
      o.noise.sigma_qc_m3h = sigma_qc;
      if (disturbances == "slow") {
        o.disturbances.mode = srmpc::narx::DisturbanceMode::kSlowRandom;
      } else if (disturbances != "nominal") {
        srmpc::cli::UsageError("--disturbances: expected nominal or slow, got '" + disturbances +
                               "'");
      }
      o.disturbances.period_samples = period;
      o.disturbances.nominal = perturbation.Apply(o.disturbances.nominal);
      o.disturbances.pm_min_Pa += perturbation.dpm_Pa;
      o.disturbances.pm_max_Pa += perturbation.dpm_Pa;
      o.disturbances.pr_min_Pa += perturbation.dpr_Pa;
      o.disturbances.pr_max_Pa += perturbation.dpr_Pa;
      if (vm.count("box")) {
        const auto b = srmpc::cli::ParseNumberList("box", box);
        if (b.size() != 4) throw srmpc::cli::FlagError("--box: expected f_min,f_max,zc_min,zc_max");
        o.excitation.box = {b[0], b[1], b[2], b[3]};
      }
      std::string error;
      if (!o.IsValid(&error)) throw Error(error);
      options.push_back(o);
    }

    // Progress: one stderr line per 10 % on long runs.
    const long total = static_cast<long>(samples) * static_cast<long>(options.size());
    const bool show = !vm["quiet"].as<bool>() && total >= 20000;
    std::mutex mutex;
    long done = 0;
    int reported = 0;
    const auto progress = [&](long n) {
      if (!show) return;
      std::lock_guard<std::mutex> lock(mutex);
      done += n;
      const int tenth = static_cast<int>(10 * done / total);
      if (tenth > reported) {
        reported = tenth;
        std::cerr << cmd << ": " << done << "/" << total << " samples simulated\n";
      }
    };
    const auto t0 = std::chrono::steady_clock::now();
    const srmpc::esp::Model model(perturbation.Apply(srmpc::esp::Parameters()));
    const auto campaigns = srmpc::narx::RunCampaigns(model, options, threads, progress);
    const double sim_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto files = srmpc::narx::CampaignFiles(campaigns);  // throws on a failed campaign
    files.Commit(out);
    if (vm.count("perturb")) {
      // The perturbed plant, next to the campaign folders (campaign.json records the pressures).
      const srmpc::esp::Parameters& pp = model.params();
      srmpc::WriteJsonFile(
          std::filesystem::path(out) / "perturbation.json",
          {{"schema", "srmpc.perturbation"},
           {"schema_version", 1},
           {"perturbation", perturbation_json},
           {"parameters",
            {{"wear", pp.wear}, {"mu", pp.mu}, {"rho", pp.rho}, {"IP", pp.IP}, {"k_c", pp.k_c}}},
           {"nominal_pm_Pa", options.front().disturbances.nominal.pm_Pa},
           {"nominal_pr_Pa", options.front().disturbances.nominal.pr_Pa}});
    }
    const double total_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    nlohmann::json summary = {{"out", out}, {"simulation_s", sim_s}, {"total_s", total_s}};
    for (const auto& c : campaigns) {
      summary["campaigns"][c.options.name] = {
          {"samples", c.summary.samples},
          {"segments", c.excitation.segments.size()},
          {"integrator_steps", c.summary.integrator_steps},
          {"wall_time_s", c.summary.wall_time_s},
          {"csv", out + "/" + c.options.name + "/campaign.csv"}};
    }
    srmpc::cli::PrintJson(summary);
    return srmpc::cli::kExitOk;
  });
}

SRMPC_REGISTER_COMMAND("datagen", "simulate LHS excitation campaigns on the ESP plant", Run);

}  // namespace
