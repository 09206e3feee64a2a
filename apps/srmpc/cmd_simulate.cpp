// srmpc simulate — runs the plant over a sampled input series from a CSV file.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <optional>
#include <sstream>

#include "command.h"
#include "srmpc/common/atomic_file.h"
#include "srmpc/common/csv.h"
#include "srmpc/common/error.h"
#include "srmpc/esp_model/series.h"

namespace srmpc::cli {
namespace {

namespace po = boost::program_options;
namespace esp = srmpc::esp;

esp::State ParseX0(const std::string& text) {
  const std::vector<double> v = ParseNumberList("x0", text);
  if (v.size() != 3) throw FlagError("--x0 needs three values h[m],p_c[Pa],q_m[m3/s]");
  return esp::State(v[0], v[1], v[2]);
}

int Simulate(int argc, char** argv) {
  po::options_description flags("flags");
  flags.add_options()("inputs", po::value<std::string>()->required(),
                      "input CSV: t_s,f_Hz,zc[,pm_Pa,pr_Pa]")(
      "out", po::value<std::string>()->required(), "output CSV")(
      "x0", po::value<std::string>(),
      "initial state h[m],p_c[Pa],q_m[m3/s] (default: steady state of the first row)")(
      "pm", po::value<double>()->default_value(esp::kNominalPm),
      "manifold pressure when the CSV has no pm_Pa column [Pa g]")(
      "pr", po::value<double>()->default_value(esp::kNominalPr),
      "reservoir pressure when the CSV has no pr_Pa column [Pa g]")(
      "rtol", po::value<double>()->default_value(esp::SimulatorOptions().rtol),
      "integrator relative tolerance");
  po::variables_map vm;
  int code = kExitOk;
  if (!ParseFlags(argv[0], "--inputs IN.csv --out OUT.csv [--x0 h,pc,qm] [--rtol R]", flags, argc,
                  argv, &vm, &code)) {
    return code;
  }
  return RunGuarded(argv[0], [&] {
    const std::string in_path = vm["inputs"].as<std::string>();
    OutputGuard().Input("--inputs", in_path).Output("--out", vm["out"].as<std::string>()).Check();
    const CsvTable table = ReadCsv(in_path);
    const int ct = table.RequireColumn("t_s"), cf = table.RequireColumn("f_Hz"),
              cz = table.RequireColumn("zc");
    const int cpm = table.FindColumn("pm_Pa"), cpr = table.FindColumn("pr_Pa");
    if (table.rows.empty()) throw Error(in_path + ": no data rows");
    std::vector<esp::SeriesInput> inputs;
    std::string error;
    for (size_t i = 0; i < table.rows.size(); ++i) {
      const auto& row = table.rows[i];
      esp::SeriesInput s;
      s.t_s = row[ct];
      s.u = {row[cf], row[cz]};
      s.d = {cpm >= 0 ? row[cpm] : vm["pm"].as<double>(),
             cpr >= 0 ? row[cpr] : vm["pr"].as<double>()};
      const std::string where = in_path + ":" + std::to_string(table.line_numbers[i]) + ": ";
      if (!esp::ValidateInputs(s.u, s.d, &error)) throw Error(where + error);
      if (i > 0 && !(s.t_s > inputs.back().t_s)) {
        throw Error(where + "t_s must increase strictly from row to row");
      }
      inputs.push_back(s);
    }
    esp::SimulatorOptions options;
    options.rtol = vm["rtol"].as<double>();
    if (!options.IsValid(&error)) UsageError("--rtol: " + error);
    std::optional<esp::State> x0;
    const esp::Model model;
    if (vm.count("x0")) {
      x0 = ParseX0(vm["x0"].as<std::string>());
      if (!esp::ValidateState(model.params(), *x0, &error)) throw Error("--x0: " + error);
    }
    const esp::SeriesResult result = esp::SimulateSeries(model, options, inputs, x0);
    if (!result.ok) throw Error(in_path + ": " + result.message);

    AtomicFileWriter out(vm["out"].as<std::string>());
    auto& s = out.stream();
    s << "t_s,f_Hz,zc,pm_Pa,pr_Pa,H_m,qc_m3h,p_in_Pa,p_c_Pa,h_m,q_m_m3s\n";
    static const char* kColumns[] = {"t_s",    "f_Hz",    "zc",     "pm_Pa", "pr_Pa",  "H_m",
                                     "qc_m3h", "p_in_Pa", "p_c_Pa", "h_m",   "q_m_m3s"};
    for (size_t k = 0; k < result.rows.size(); ++k) {
      const auto& r = result.rows[k];
      const double values[] = {r.t_s,      r.u.f_Hz,    r.u.zc,     r.d.pm_Pa, r.d.pr_Pa,  r.y.H_m,
                               r.y.qc_m3h, r.y.p_in_Pa, r.y.p_c_Pa, r.y.h_m,   r.y.q_m_m3s};
      for (size_t i = 0; i < std::size(values); ++i) {
        s << (i ? "," : "") << FormatFiniteNumber(values[i], [&] {
          return "--out: row " + std::to_string(k + 1) + ", column " + kColumns[i];
        });
      }
      s << '\n';
    }
    out.Commit();
    std::cerr << argv[0] << ": " << result.rows.size() << " samples written to "
              << vm["out"].as<std::string>() << " (" << result.integrator_steps << " BDF steps)\n";
    return kExitOk;
  });
}

}  // namespace

SRMPC_REGISTER_COMMAND("simulate", "simulate the ESP plant over an input series (CSV)", Simulate);

}  // namespace srmpc::cli
