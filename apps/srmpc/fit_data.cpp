#include "fit_data.h"

#include <filesystem>
#include <optional>
#include <vector>

#include "command.h"
#include "srmpc/common/error.h"
#include "srmpc/narx/dataset_io.h"

namespace srmpc::cli {

void CheckFitDataFlags(const boost::program_options::variables_map& vm) {
  const bool from_dir = vm.count("dataset") > 0;
  if (from_dir == (vm.count("train") > 0)) UsageError("give exactly one of --dataset or --train");
  if (from_dir && (vm.count("valid") || vm.count("features"))) {
    UsageError("--valid and --features apply to the --train form only");
  }
}

sr::DatasetBundle LoadFitData(const boost::program_options::variables_map& vm,
                              const std::string& target) {
  if (vm.count("dataset")) return narx::LoadDatasetDir(vm["dataset"].as<std::string>(), target);
  const std::optional<std::filesystem::path> valid =
      vm.count("valid") ? std::optional<std::filesystem::path>(vm["valid"].as<std::string>())
                        : std::nullopt;
  const std::vector<std::string> features =
      vm.count("features") ? ParseNameList("features", vm["features"].as<std::string>())
                           : std::vector<std::string>{};
  return sr::LoadCsvSplits(vm["train"].as<std::string>(), valid, target, features);
}

}  // namespace srmpc::cli
