// srmpc qp — solves one QP in the JSON format of docs/formats.md ("QP problem JSON") with
// srmpc::qp::Solver.
#include <cstdio>
#include <iostream>

#include "command.h"
#include "srmpc/qp/problem_io.h"
#include "srmpc/qp/solver.h"

namespace srmpc::cli {
namespace {

namespace po = boost::program_options;

int Qp(int argc, char** argv) {
  po::options_description flags("flags");
  flags.add_options()("problem", po::value<std::string>()->required(),
                      "QP file (JSON, format of docs/formats.md, \"QP problem JSON\")")(
      "time-limit", po::value<double>()->default_value(0.0),
      "wall-clock limit of the solve in seconds (0: none)")("json",
                                                            "print a JSON object instead of text");
  po::variables_map vm;
  int code = kExitOk;
  if (!ParseFlags(argv[0], "--problem FILE.json [--time-limit S] [--json]", flags, argc, argv, &vm,
                  &code)) {
    return code;
  }
  return RunGuarded(argv[0], [&] {
    const qp::Problem p = qp::ReadProblemJson(vm["problem"].as<std::string>());
    qp::Settings settings;
    settings.time_limit_s = vm["time-limit"].as<double>();
    qp::Solver solver;
    solver.Setup(p.P, p.q, p.A, p.l, p.u, settings);
    const qp::Status status = solver.Solve();
    const qp::Info& info = solver.info();
    const qp::Solution& sol = solver.solution();
    const double objective = info.objective + p.r;
    const double solve_time_us = info.solve_time_s * 1e6;
    if (vm.count("json")) {
      nlohmann::json j;
      j["problem"] = p.name;
      j["status"] = qp::ToString(status);
      j["objective"] = objective;
      j["x"] = std::vector<double>(sol.x.data(), sol.x.data() + sol.x.size());
      j["y"] = std::vector<double>(sol.y.data(), sol.y.data() + sol.y.size());
      j["iterations"] = info.iterations;
      j["prox_iterations"] = info.prox_iterations;
      j["solve_time_us"] = solve_time_us;
      j["setup_time_us"] = info.setup_time_s * 1e6;
      j["primal_residual"] = info.primal_residual;
      j["dual_residual"] = info.dual_residual;
      if (p.reference_objective) j["reference_objective"] = *p.reference_objective;
      if (status == qp::Status::kPrimalInfeasible) {
        const auto& c = info.primal_certificate;
        j["primal_certificate"] = std::vector<double>(c.data(), c.data() + c.size());
      }
      if (status == qp::Status::kDualInfeasible) {
        const auto& c = info.dual_certificate;
        j["dual_certificate"] = std::vector<double>(c.data(), c.data() + c.size());
      }
      PrintJson(j);
    } else {
      std::printf("problem        %s (n = %d, m = %d)\n", p.name.c_str(),
                  static_cast<int>(p.q.size()), static_cast<int>(p.A.rows()));
      std::printf("status         %s\n", qp::ToString(status));
      std::printf("objective      %.12g\n", objective);
      if (p.reference_objective) std::printf("reference      %.12g\n", *p.reference_objective);
      std::printf("iterations     %d (proximal %d)\n", info.iterations, info.prox_iterations);
      std::printf("solve_time_us  %.1f\n", solve_time_us);
      std::printf("residuals      primal %.3g, dual %.3g\n", info.primal_residual,
                  info.dual_residual);
      std::printf("x             ");
      for (int i = 0; i < sol.x.size(); ++i) std::printf(" %.12g", sol.x[i]);
      std::printf("\n");
    }
    return IsSolutionUsable(status) ? kExitOk : kExitError;
  });
}

SRMPC_REGISTER_COMMAND("qp", "solve a QP from a JSON file with the in-house active-set solver", Qp);

}  // namespace
}  // namespace srmpc::cli
