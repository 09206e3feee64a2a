// srmpc envelope — the operating envelope's curve constants, corners and iso-frequency curves.
#include <cmath>
#include <cstdio>

#include "srmpc/common/error.h"

#include "command.h"
#include "srmpc/esp_model/envelope.h"

namespace srmpc::cli {
namespace {

namespace po = boost::program_options;
namespace esp = srmpc::esp;

nlohmann::json IsoCurve(const esp::Envelope& env, double f, int points) {
  const double q_lo = env.IsoFrequencyMinFlow(f), q_hi = env.IsoFrequencyMaxFlow(f);
  nlohmann::json pts = nlohmann::json::array();
  for (int i = 0; i < points; ++i) {
    const double q = q_lo + (q_hi - q_lo) * i / (points - 1);
    pts.push_back({{"qc_m3h", q}, {"H_m", env.IsoFrequencyHead(f, q)}});
  }
  return {{"f_Hz", f}, {"q_min_m3h", q_lo}, {"q_max_m3h", q_hi}, {"points", pts}};
}

int Envelope(int argc, char** argv) {
  po::options_description flags("flags");
  flags.add_options()("tight", "the tight envelope of scenario 2 (1.5-3.7 m3/h, H <= 115 m)")(
      "f", po::value<double>(), "also give the iso-frequency curve at this frequency [Hz]")(
      "points", po::value<int>()->default_value(21), "points on each iso-frequency curve (>= 2)")(
      "json", "print JSON (the default output is a table)");
  po::variables_map vm;
  int code = kExitOk;
  if (!ParseFlags(argv[0], "[--tight] [--f HZ] [--points N] --json", flags, argc, argv, &vm,
                  &code)) {
    return code;
  }
  return RunGuarded(argv[0], [&] {
    const esp::Model model;
    const esp::Envelope env(model,
                            vm.count("tight") ? esp::EnvelopeSpec::Tight() : esp::EnvelopeSpec());
    const auto& s = env.spec();
    const int points = vm["points"].as<int>();
    if (points < 2) UsageError("--points must be >= 2");
    if (points > 100000) UsageError("--points must be <= 100000");
    if (vm.count("f") && !(vm["f"].as<double>() > 0 && vm["f"].as<double>() <= esp::kModelFMaxHz)) {
      UsageError("--f must be in (0, 120] Hz (the model's domain, docs/plant.md section 6)");
    }
    nlohmann::json corners = nlohmann::json::array();
    for (const auto& c : env.Corners()) {
      corners.push_back({{"name", c.name}, {"qc_m3h", c.qc_m3h}, {"H_m", c.H_m}});
    }
    nlohmann::json j = {
        {"envelope", s.name},
        {"q0_min_m3h", s.q0_min_m3h},
        {"q0_max_m3h", s.q0_max_m3h},
        {"f_min_Hz", s.f_min_Hz},
        {"f_max_Hz", s.f_max_Hz},
        {"H_max_m", std::isfinite(s.H_max_m) ? nlohmann::json(s.H_max_m) : nlohmann::json()},
        {"k_dt", env.k_dt()},
        {"k_ut", env.k_ut()},
        {"H60_at_q0_min_m", env.H_at_q0_min()},
        {"H60_at_q0_max_m", env.H_at_q0_max()},
        {"corners", corners},
        {"iso_frequency", {IsoCurve(env, s.f_min_Hz, points), IsoCurve(env, s.f_max_Hz, points)}},
    };
    if (vm.count("f")) j["iso_frequency"].push_back(IsoCurve(env, vm["f"].as<double>(), points));
    if (vm.count("json")) {
      PrintJson(j);
      return kExitOk;
    }
    std::printf("%s envelope: downthrust H = %.7g q^2, upthrust H = %.7g q^2 (q in m3/h)\n",
                s.name.c_str(), env.k_dt(), env.k_ut());
    if (std::isfinite(s.H_max_m)) std::printf("head cap H <= %.6g m\n", s.H_max_m);
    std::printf("%-18s %12s %12s\n", "corner", "q_c [m3/h]", "H [m]");
    for (const auto& c : env.Corners()) {
      std::printf("%-18s %12.6f %12.6f\n", c.name.c_str(), c.qc_m3h, c.H_m);
    }
    return kExitOk;
  });
}

}  // namespace

SRMPC_REGISTER_COMMAND("envelope", "the pump's operating envelope (standard or --tight)", Envelope);

}  // namespace srmpc::cli
