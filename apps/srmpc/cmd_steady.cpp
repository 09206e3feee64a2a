// srmpc steady / srmpc inverse — steady states of the ESP and the set-point inverse.
#include <cstdio>
#include <iostream>

#include "command.h"
#include "srmpc/esp_model/steady_state.h"
#include "srmpc/esp_model/zones.h"

namespace srmpc::cli {
namespace {

namespace po = boost::program_options;
namespace esp = srmpc::esp;

void AddDisturbanceFlags(po::options_description* flags) {
  flags->add_options()("pm", po::value<double>()->default_value(esp::kNominalPm),
                       "manifold pressure p_m [Pa g]")(
      "pr", po::value<double>()->default_value(esp::kNominalPr), "reservoir pressure p_r [Pa g]")(
      "json", "print a JSON object instead of a table");
}

nlohmann::json OutputsJson(const esp::Outputs& y) {
  return {{"H_m", y.H_m}, {"qc_m3h", y.qc_m3h},   {"p_in_Pa", y.p_in_Pa}, {"p_c_Pa", y.p_c_Pa},
          {"h_m", y.h_m}, {"q_m_m3s", y.q_m_m3s}, {"p_bh_Pa", y.p_bh_Pa}};
}

int Steady(int argc, char** argv) {
  po::options_description flags("flags");
  flags.add_options()("f", po::value<double>()->required(), "pump frequency [Hz]")(
      "zc", po::value<double>()->required(), "choke opening, fraction in (0, 1]");
  AddDisturbanceFlags(&flags);
  po::variables_map vm;
  int code = kExitOk;
  if (!ParseFlags(argv[0], "--f HZ --zc FRAC [--pm PA] [--pr PA] [--json]", flags, argc, argv, &vm,
                  &code)) {
    return code;
  }
  return RunGuarded(argv[0], [&] {
    const esp::Model model;
    const esp::Inputs u{vm["f"].as<double>(), vm["zc"].as<double>()};
    const esp::Disturbances d{vm["pm"].as<double>(), vm["pr"].as<double>()};
    const esp::SteadyState ss = esp::SolveSteadyState(model, u, d);
    if (!ss.IsSolutionUsable()) {
      std::cerr << argv[0] << ": error: " << ss.message << "\n";
      return kExitError;
    }
    const int zone = esp::ClassifyZone(u);
    const bool in_box = esp::InputBox().Contains(u);
    if (vm.count("json")) {
      nlohmann::json j = OutputsJson(ss.y);
      j["f_Hz"] = u.f_Hz;
      j["zc"] = u.zc;
      j["pm_Pa"] = d.pm_Pa;
      j["pr_Pa"] = d.pr_Pa;
      j["zone"] = zone;
      j["in_input_box"] = in_box;
      PrintJson(j);
    } else {
      std::printf("steady state at f = %.6g Hz, Zc = %.6g (p_m = %.6g Pa, p_r = %.6g Pa)\n", u.f_Hz,
                  u.zc, d.pm_Pa, d.pr_Pa);
      std::printf(
          "  H     %14.6f m\n  q_c   %14.6f m3/h\n  p_in  %14.3f Pa\n"
          "  p_c   %14.3f Pa\n  h     %14.6f m\n  q_m   %14.9g m3/s\n  zone  %14d%s\n",
          ss.y.H_m, ss.y.qc_m3h, ss.y.p_in_Pa, ss.y.p_c_Pa, ss.y.h_m, ss.y.q_m_m3s, zone,
          in_box ? "" : "   (inputs outside the 30-60 Hz / 0.10-0.58 box)");
    }
    return kExitOk;
  });
}

int Inverse(int argc, char** argv) {
  po::options_description flags("flags");
  flags.add_options()("H", po::value<double>()->required(), "head set-point [m]")(
      "qc", po::value<double>()->required(), "flow set-point [m3/h]");
  AddDisturbanceFlags(&flags);
  po::variables_map vm;
  int code = kExitOk;
  if (!ParseFlags(argv[0], "--H M --qc M3H [--pm PA] [--pr PA] [--json]", flags, argc, argv, &vm,
                  &code)) {
    return code;
  }
  return RunGuarded(argv[0], [&] {
    const esp::Model model;
    const esp::Disturbances d{vm["pm"].as<double>(), vm["pr"].as<double>()};
    const esp::InverseSolution inv =
        esp::SolveInverse(model, vm["H"].as<double>(), vm["qc"].as<double>(), d);
    if (!inv.IsSolutionUsable()) {
      std::cerr << argv[0] << ": error: " << inv.message << "\n";
      return kExitError;
    }
    if (vm.count("json")) {
      nlohmann::json j = {
          {"f_Hz", inv.u.f_Hz}, {"zc", inv.u.zc}, {"zone", inv.zone}, {"reachable", inv.reachable}};
      j["steady_state"] = OutputsJson(inv.y);
      PrintJson(j);
    } else {
      std::printf(
          "set-point H = %.6g m, q_c = %.6g m3/h needs\n  f     %12.6f Hz\n"
          "  Zc    %12.6f\n  zone  %12d\n  %s\n",
          vm["H"].as<double>(), vm["qc"].as<double>(), inv.u.f_Hz, inv.u.zc, inv.zone,
          inv.reachable ? "reachable inside 30-60 Hz, Zc 0.10-0.58"
                        : "NOT reachable: outside 30-60 Hz, Zc 0.10-0.58");
    }
    return kExitOk;
  });
}

}  // namespace

SRMPC_REGISTER_COMMAND("steady", "steady state of the ESP for given f, Zc (and p_m, p_r)", Steady);
SRMPC_REGISTER_COMMAND("inverse", "inputs (f, Zc) that hold a set-point (H, q_c) at steady state",
                       Inverse);

}  // namespace srmpc::cli
