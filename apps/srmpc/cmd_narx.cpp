// srmpc narx: build NARX-MISO data sets (one folder per output: train/validation/test CSV and
// dataset.json) from datagen campaign folders or from a user's measured CSV. See docs/narx.md.
#include <filesystem>
#include <sstream>

#include "command.h"
#include "srmpc/common/error.h"
#include "srmpc/narx/pipeline.h"

namespace {

namespace po = boost::program_options;
using srmpc::Error;
using srmpc::cli::FlagError;
using srmpc::cli::ParseNameList;
using srmpc::cli::ParseNumberList;
using srmpc::cli::UsageError;

int Run(int argc, char** argv) {
  const std::string cmd = "srmpc narx";
  std::string campaign_dir, from_csv, out, inputs, outputs, time_column, scaling, split, fractions,
      timing;
  int ny = 1, nu = 1, bins = 4, threads = 0;
  unsigned long long split_seed = 1;
  double sample_time = 0, tolerance = 0.01;
  po::options_description flags("Options");
  flags.add_options()("campaign-dir", po::value(&campaign_dir),
                      "a datagen output folder (one campaign or several)")(
      "from-csv", po::value(&from_csv), "a measured time series CSV instead of campaigns")(
      "out", po::value(&out)->required(), "output directory")(
      "inputs", po::value(&inputs)->default_value("f_Hz,zc"), "input columns, comma separated")(
      "outputs", po::value(&outputs)->default_value("H_m,qc_m3h"),
      "output columns (one data set each)")(
      "time-column", po::value(&time_column)->default_value(""),
      "--from-csv: time column [s] to check regular sampling")(
      "sample-time", po::value(&sample_time)->default_value(0.0),
      "--from-csv: sampling interval [s]; 0 = from the time column, else 30")(
      "sampling-tolerance", po::value(&tolerance)->default_value(0.01),
      "--from-csv: relative tolerance on each time step")(
      "input-timing", po::value(&timing)->default_value("from"),
      "--from-csv: from = a row's input is applied from its time on; until = it was held up to it")(
      "ny", po::value(&ny)->default_value(1), "output lags (>= 1)")(
      "nu", po::value(&nu)->default_value(1), "input lags beyond the current input (>= 0)")(
      "cross-lags", po::bool_switch(), "also use the other outputs' lags as regressors")(
      "scaling", po::value(&scaling)->default_value("zscore"),
      "zscore or minmax (fitted on train rows)")(
      "raw", po::bool_switch(), "store raw physical values in the CSVs instead of scaled ones")(
      "split", po::value(&split)->default_value("chrono"),
      "chrono (50/25/25) or stratified (80/20/0)")(
      "fractions", po::value(&fractions),
      "train,validation,test fractions (override the split's defaults)")(
      "bins", po::value(&bins)->default_value(4), "stratified: bins per input")(
      "split-seed", po::value(&split_seed)->default_value(1), "stratified: shuffle seed")(
      "threads", po::value(&threads)->default_value(0), "TBB worker threads (0 = all cores)");
  po::variables_map vm;
  int exit_code = 0;
  if (!srmpc::cli::ParseFlags(cmd, "(--campaign-dir DIR | --from-csv FILE) --out DIR [options]",
                              flags, argc, argv, &vm, &exit_code)) {
    return exit_code;
  }
  return srmpc::cli::RunGuarded(cmd, [&] {
    if (campaign_dir.empty() == from_csv.empty()) {
      UsageError("give exactly one of --campaign-dir and --from-csv");
    }
    // Outputs never destroy an input (docs/reliability.md): every file of the campaign folders
    // (or the CSV) is registered, so no data-set folder may replace one.
    srmpc::cli::OutputGuard guard;
    if (!campaign_dir.empty()) {
      for (const auto& dir : srmpc::narx::FindCampaignDirs(campaign_dir)) {
        std::error_code ec;
        for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
          if (!e.is_directory(ec)) guard.Input("--campaign-dir", e.path());
        }
      }
    } else {
      guard.Input("--from-csv", from_csv);
    }
    guard.OutputFolder("--out", out).Check();
    srmpc::narx::DatasetOptions d;
    d.narx.ny = ny;
    d.narx.nu = nu;
    d.narx.cross_output_lags = vm["cross-lags"].as<bool>();
    d.scaling = srmpc::narx::ParseScalingMethod(scaling);
    d.split = srmpc::narx::SplitOptions::Defaults(srmpc::narx::ParseSplitMethod(split));
    if (vm.count("fractions")) {
      const auto f = ParseNumberList("fractions", fractions, 0.0, 1.0);
      if (f.size() != 3) throw FlagError("--fractions: expected train,validation,test");
      d.split.train = f[0];
      d.split.validation = f[1];
      d.split.test = f[2];
    }
    d.split.bins = bins;
    d.split.seed = split_seed;
    d.store_scaled = !vm["raw"].as<bool>();
    std::string error;
    if (!d.IsValid(&error)) throw Error(error);

    nlohmann::json sizes;
    srmpc::narx::OutputSet files;
    if (!campaign_dir.empty()) {
      srmpc::narx::NarxRunOptions run;
      run.dataset = d;
      run.inputs = ParseNameList("inputs", inputs);
      run.outputs = ParseNameList("outputs", outputs);
      run.threads = threads;
      files = srmpc::narx::DatasetsFromCampaignDirs(campaign_dir, run, &sizes);
    } else {
      srmpc::narx::SeriesCsvOptions csv;
      csv.inputs = ParseNameList("inputs", inputs);
      csv.outputs = ParseNameList("outputs", outputs);
      csv.time_column = time_column;
      csv.sample_time_s = (time_column.empty() && sample_time == 0) ? 30.0 : sample_time;
      csv.sampling_tolerance = tolerance;
      if (timing == "until") {
        csv.input_timing = srmpc::narx::InputTiming::kUntilSample;
      } else if (timing != "from") {
        UsageError("--input-timing: expected from or until, got '" + timing + "'");
      }
      files = srmpc::narx::DatasetsFromCsv(from_csv, csv, d, &sizes);
    }
    files.Commit(out);
    srmpc::cli::PrintJson({{"out", out}, {"datasets", sizes}, {"files", files.files().size()}});
    return srmpc::cli::kExitOk;
  });
}

SRMPC_REGISTER_COMMAND("narx", "build NARX-MISO data sets from campaigns or a measured CSV", Run);

}  // namespace
