// `srmpc validate`: the paper's three-step validation of one front member on a data set's test
// split (srmpc::narx::ValidateModel). Prints a summary (or JSON) and optionally writes
// validation.json and validation.csv, all-or-nothing.
#include <iomanip>
#include <iostream>

#include "command.h"
#include "srmpc/common/error.h"
#include "srmpc/narx/dataset_io.h"
#include "srmpc/narx/model.h"
#include "srmpc/narx/output_set.h"
#include "srmpc/narx/validation.h"

namespace srmpc::cli {
namespace {

namespace po = boost::program_options;

int RunValidate(int argc, char** argv) {
  po::options_description flags("srmpc validate flags");
  flags.add_options()("front", po::value<std::string>()->required(),
                      "Pareto-front JSON (srmpc fit --dataset)")(
      "dataset", po::value<std::string>()->required(), "data-set folder (dataset.json, test.csv)")(
      "select", po::value<std::string>(), "selection rule: best (default), accuracy or score")(
      "complexity", po::value<int>(), "the member of this complexity")(
      "index", po::value<int>(), "the member at this index (increasing complexity)")(
      "split", po::value<std::string>()->default_value("test"),
      "split to validate on: test or validation")("out", po::value<std::string>(),
                                                  "folder for validation.json and validation.csv")(
      "json", "print the result as JSON");
  po::variables_map vm;
  int exit_code = kExitOk;
  if (!ParseFlags(argv[0],
                  "--front F --dataset DIR [--select RULE | --complexity N | --index I] [--out "
                  "DIR] [--json]",
                  flags, argc, argv, &vm, &exit_code)) {
    return exit_code;
  }
  const int picks =
      static_cast<int>(vm.count("select") + vm.count("complexity") + vm.count("index"));
  if (picks > 1) {
    std::cerr << argv[0] << ": give at most one of --select, --complexity, --index (see " << argv[0]
              << " --help)\n";
    return kExitUsage;
  }
  return RunGuarded(argv[0], [&]() -> int {
    narx::MemberSelection selection;
    if (vm.count("select")) selection = narx::MemberSelection::Rule(vm["select"].as<std::string>());
    if (vm.count("complexity"))
      selection = narx::MemberSelection::Complexity(vm["complexity"].as<int>());
    if (vm.count("index")) selection = narx::MemberSelection::Index(vm["index"].as<int>());
    narx::ValidationOptions options;
    options.split = vm["split"].as<std::string>();
    std::string error;
    if (!options.IsValid(&error)) UsageError("--split: " + error);

    OutputGuard guard;
    guard.Input("--front", vm["front"].as<std::string>())
        .InputDataset("--dataset", vm["dataset"].as<std::string>());
    if (vm.count("out")) guard.OutputFolder("--out", vm["out"].as<std::string>());
    guard.Check();
    const narx::NarxModel model =
        narx::NarxModel::FromFile(vm["front"].as<std::string>(), selection);
    const narx::LoadedDataset data = narx::ReadDataset(vm["dataset"].as<std::string>());
    const narx::ValidationSummary s = narx::ValidateModel(model, data, options);
    const nlohmann::json j = narx::ValidationJson(s, model);
    if (vm.count("out")) {
      narx::OutputSet files;
      files.Add("validation.json", j.dump(2) + "\n");
      files.Add("validation.csv", narx::ValidationCsv(s));
      files.Commit(vm["out"].as<std::string>());
    }
    if (vm.count("json")) {
      PrintJson(j);
    } else {
      std::cout << "model     " << model.source() << "  (complexity " << model.complexity() << ")\n"
                << "equation  " << model.output() << " = " << model.Infix() << "\n"
                << "split     " << s.split << ": " << s.rows << " rows from sample "
                << s.first_sample << "\n"
                << std::setprecision(4) << "(1) test MSE " << s.test_mse << ", MAE " << s.test_mae
                << "  (z-scored)\n"
                << "(2) one-step MSE " << s.one_step_mse << ", MAE " << s.one_step_mae << "  ("
                << s.one_step_method << ")\n"
                << "(3) free-run NRMSE " << s.free_run_nrmse << " %  (RMSE " << s.free_run_rmse
                << " over a range of " << s.measured_range << ")\n"
                << "status    " << narx::ToString(s.status) << ": " << s.message << "\n";
    }
    return kExitOk;
  });
}

SRMPC_REGISTER_COMMAND("validate",
                       "three-step validation of a NARX model on a data set's test split",
                       RunValidate);

}  // namespace
}  // namespace srmpc::cli
