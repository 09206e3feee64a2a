// `srmpc extrapolation`: every member of a zone front with its in-zone figures (validation
// split of the zone's data set) and its multi-step prediction error on a whole-envelope data set,
// and the member the extrapolation rule picks (srmpc::narx::SelectExtrapolatingMember;
// docs/narx.md, "Extrapolation criterion"). Writes nothing.
#include <cmath>
#include <cstdio>
#include <iostream>

#include "command.h"
#include "srmpc/common/error.h"
#include "srmpc/narx/dataset_io.h"
#include "srmpc/narx/extrapolation.h"
#include "srmpc/narx/model.h"
#include "srmpc/sr_engine/pareto.h"

namespace srmpc::cli {
namespace {

namespace po = boost::program_options;

nlohmann::json Num(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

struct MemberRow {
  narx::ZoneMemberFigures figures;
  double envelope_nrmse = 0;
  std::string equation;
};

MemberRow Measure(const std::string& front_file, int index, const narx::LoadedDataset& zone,
                  const narx::LoadedDataset& envelope, int horizon) {
  const narx::NarxModel model =
      narx::NarxModel::FromFile(front_file, narx::MemberSelection::Index(index));
  MemberRow row;
  row.figures = narx::MeasureZoneMember(model, zone, envelope, horizon, &row.envelope_nrmse);
  row.equation = model.Infix();
  return row;
}

int RunExtrapolation(int argc, char** argv) {
  po::options_description flags("srmpc extrapolation flags");
  flags.add_options()("front", po::value<std::string>()->required(),
                      "Pareto front of a zone model (srmpc fit --dataset)")(
      "dataset", po::value<std::string>()->required(),
      "the zone's data-set folder (its validation split)")(
      "envelope-dataset", po::value<std::string>()->required(),
      "data-set folder spanning the whole envelope, e.g. the single-zone campaign's (its "
      "validation split)")("horizon", po::value<int>()->default_value(8),
                           "steps of each prediction (the controllers' Np)")(
      "loss-window", po::value<double>()->default_value(3.0),
      "eligible: in-zone loss <= this x the lowest")(
      "max-free-run-nrmse", po::value<double>()->default_value(5.0),
      "eligible: in-zone free-run NRMSE <= this [%]")(
      "tie-tolerance", po::value<double>()->default_value(0.05),
      "envelope errors within (1 + this) x the lowest count as equal")("json",
                                                                       "print the result as JSON");
  po::variables_map vm;
  int exit_code = kExitOk;
  if (!ParseFlags(argv[0],
                  "--front F --dataset ZONE_DIR --envelope-dataset DIR [--horizon 8] [--json]",
                  flags, argc, argv, &vm, &exit_code)) {
    return exit_code;
  }
  narx::ExtrapolationRule rule;
  rule.loss_window = vm["loss-window"].as<double>();
  rule.max_free_run_nrmse = vm["max-free-run-nrmse"].as<double>();
  rule.envelope_tie_tolerance = vm["tie-tolerance"].as<double>();
  const int horizon = vm["horizon"].as<int>();
  // Flag errors name the flag (the rule's own check names its fields).
  const char* bad = nullptr;
  if (horizon < 1) bad = "--horizon must be >= 1";
  if (!(rule.loss_window >= 1)) bad = "--loss-window must be >= 1";
  if (!(rule.max_free_run_nrmse > 0)) bad = "--max-free-run-nrmse must be > 0";
  if (!(rule.envelope_tie_tolerance >= 0)) bad = "--tie-tolerance must be >= 0";
  std::string error;
  if (bad != nullptr || !rule.IsValid(&error)) {
    std::cerr << argv[0] << ": " << (bad != nullptr ? bad : error) << " (see " << argv[0]
              << " --help)\n";
    return kExitUsage;
  }
  return RunGuarded(argv[0], [&]() -> int {
    const std::string front_file = vm["front"].as<std::string>();
    OutputGuard guard;
    guard.Input("--front", front_file)
        .InputDataset("--dataset", vm["dataset"].as<std::string>())
        .InputDataset("--envelope-dataset", vm["envelope-dataset"].as<std::string>());
    guard.Check();
    const sr::ParetoFront front = sr::ReadFront(front_file);
    const narx::LoadedDataset zone = narx::ReadDataset(vm["dataset"].as<std::string>());
    const narx::LoadedDataset envelope =
        narx::ReadDataset(vm["envelope-dataset"].as<std::string>());
    std::vector<MemberRow> rows;
    std::vector<narx::ZoneMemberFigures> figures;
    for (int i = 0; i < static_cast<int>(front.members.size()); ++i) {
      rows.push_back(Measure(front_file, i, zone, envelope, horizon));
      figures.push_back(rows.back().figures);
    }
    const int pick = narx::SelectExtrapolatingMember(figures, rule);
    if (vm.count("json")) {
      nlohmann::json members = nlohmann::json::array();
      for (const MemberRow& r : rows) {
        members.push_back({{"complexity", r.figures.complexity},
                           {"in_zone_loss", Num(r.figures.in_zone_loss)},
                           {"in_zone_free_run_nrmse", Num(r.figures.in_zone_free_run_nrmse)},
                           {"envelope_mse", Num(r.figures.envelope_error)},
                           {"envelope_nrmse", Num(r.envelope_nrmse)},
                           {"equation", r.equation}});
      }
      PrintJson({{"schema", "srmpc.extrapolation"},
                 {"schema_version", 1},
                 {"front", front_file},
                 {"horizon", horizon},
                 {"rule",
                  {{"loss_window", rule.loss_window},
                   {"max_free_run_nrmse", rule.max_free_run_nrmse},
                   {"envelope_tie_tolerance", rule.envelope_tie_tolerance}}},
                 {"members", members},
                 {"selected_complexity", pick >= 0 ? nlohmann::json(rows[pick].figures.complexity)
                                                   : nlohmann::json(nullptr)}});
    } else {
      std::printf(
          "   complexity  in-zone MSE  in-zone free-run %%  envelope %d-step MSE  envelope NRMSE "
          "%%\n",
          horizon);
      for (int i = 0; i < static_cast<int>(rows.size()); ++i) {
        const MemberRow& r = rows[i];
        std::printf("%s %-11d %-12.3g %-18.3g %-20.3g %.3g\n", i == pick ? ">>" : "  ",
                    r.figures.complexity, r.figures.in_zone_loss, r.figures.in_zone_free_run_nrmse,
                    r.figures.envelope_error, r.envelope_nrmse);
      }
      if (pick < 0) std::printf("no member is eligible\n");
    }
    return kExitOk;
  });
}

SRMPC_REGISTER_COMMAND("extrapolation",
                       "rank a zone front's members by their error over the whole envelope",
                       RunExtrapolation);

}  // namespace
}  // namespace srmpc::cli
