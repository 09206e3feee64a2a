// srmpc step-response — the plant study that the demo runs until the controller lands: three
// steps from the nominal operating point, a table on the terminal and one CSV with every sample.
#include <cstdio>
#include <iostream>

#include "command.h"
#include "srmpc/common/atomic_file.h"
#include "srmpc/common/csv.h"
#include "srmpc/common/error.h"
#include "srmpc/esp_model/step_response.h"

namespace srmpc::cli {
namespace {

namespace po = boost::program_options;
namespace esp = srmpc::esp;

int StepResponse(int argc, char** argv) {
  po::options_description flags("flags");
  flags.add_options()("f", po::value<double>()->default_value(30.0),
                      "initial frequency [Hz] (default: the nominal point of docs/plant.md)")(
      "zc", po::value<double>()->default_value(0.220934), "initial choke opening [-]")(
      "df", po::value<double>()->default_value(5.0), "frequency step [Hz]")(
      "dzc", po::value<double>()->default_value(0.05), "choke step [-]")(
      "samples", po::value<int>()->default_value(40), "samples of 30 s per experiment")(
      "out", po::value<std::string>()->required(), "output CSV");
  po::variables_map vm;
  int code = kExitOk;
  if (!ParseFlags(argv[0], "[--f HZ --zc FRAC --df HZ --dzc FRAC --samples N] --out FILE.csv",
                  flags, argc, argv, &vm, &code)) {
    return code;
  }
  return RunGuarded(argv[0], [&] {
    const esp::Model model;
    const esp::Inputs u0{vm["f"].as<double>(), vm["zc"].as<double>()};
    const double df = vm["df"].as<double>(), dzc = vm["dzc"].as<double>();
    const int samples = vm["samples"].as<int>();
    if (samples < 4) UsageError("--samples must be >= 4");
    std::vector<esp::StepResponseSpec> specs = {
        {"frequency step", u0, {u0.f_Hz + df, u0.zc}, {}, samples},
        {"choke step", u0, {u0.f_Hz, u0.zc + dzc}, {}, samples},
        {"both", u0, {u0.f_Hz + df, u0.zc + dzc}, {}, samples},
    };
    std::vector<esp::StepResponseResult> results;
    for (const auto& spec : specs) {
      results.push_back(esp::RunStepResponse(model, esp::SimulatorOptions(), spec));
      const auto& r = results.back();
      if (!r.IsSolutionUsable()) {
        throw Error(spec.name + ": " +
                    (r.series.ok
                         ? (r.before.IsSolutionUsable() ? r.after.message : r.before.message)
                         : r.series.message));
      }
    }

    AtomicFileWriter out(vm["out"].as<std::string>());
    auto& s = out.stream();
    s << "experiment,k,t_s,f_Hz,zc,H_m,qc_m3h,p_in_Pa,p_c_Pa,h_m,q_m_m3s\n";
    for (size_t e = 0; e < results.size(); ++e) {
      for (size_t k = 0; k < results[e].series.rows.size(); ++k) {
        const auto& r = results[e].series.rows[k];
        s << e + 1 << ',' << k;
        for (double v : {r.t_s, r.u.f_Hz, r.u.zc, r.y.H_m, r.y.qc_m3h, r.y.p_in_Pa, r.y.p_c_Pa,
                         r.y.h_m, r.y.q_m_m3s}) {
          s << ',' << FormatNumber(v);
        }
        s << '\n';
      }
    }
    out.Commit();

    std::printf("ESP step responses from f = %.4g Hz, Zc = %.4g (Ts = 30 s, step at k = 2)\n\n",
                u0.f_Hz, u0.zc);
    for (const auto& r : results) {
      std::printf("%s: (f, Zc) (%.4g, %.4g) -> (%.4g, %.4g)\n", r.spec.name.c_str(), r.spec.u0.f_Hz,
                  r.spec.u0.zc, r.spec.u1.f_Hz, r.spec.u1.zc);
      std::printf("  %4s %8s %10s %10s %10s %12s\n", "k", "t [s]", "H [m]", "q_c [m3/h]", "h [m]",
                  "p_c [bar g]");
      for (int k : {0, 2, 3, 4, 6, 10, 20, samples - 1}) {
        if (k >= samples) continue;
        const auto& row = r.series.rows[k];
        std::printf("  %4d %8.0f %10.4f %10.5f %10.4f %12.5f\n", k, row.t_s, row.y.H_m,
                    row.y.qc_m3h, row.y.h_m, row.y.p_c_Pa * 1e-5);
      }
      std::printf(
          "  steady state of the new inputs: H = %.4f m, q_c = %.5f m3/h; last sample off "
          "by %.2e / %.2e (relative)\n",
          r.after.y.H_m, r.after.y.qc_m3h, r.final_error_H, r.final_error_qc);
      std::printf("  2 %% settling after the step: H %d samples (%d s), q_c %d samples (%d s)\n\n",
                  r.settling_samples_H, 30 * r.settling_samples_H, r.settling_samples_qc,
                  30 * r.settling_samples_qc);
    }
    std::printf("wrote %s\n", vm["out"].as<std::string>().c_str());
    return kExitOk;
  });
}

}  // namespace

SRMPC_REGISTER_COMMAND("step-response", "plant step-response study (the demo's main job for now)",
                       StepResponse);

}  // namespace srmpc::cli
