// Timings of the data-curation stage. Run from the build folder:
//   bin/bench_narx                          (all)
//   bin/bench_narx --benchmark_filter=All   (the 200,000-sample target only)
#include <unistd.h>
#include <filesystem>

#include <benchmark/benchmark.h>

#include "srmpc/esp_model/model.h"
#include "srmpc/narx/dataset_io.h"
#include "srmpc/narx/pipeline.h"

namespace {

using namespace srmpc::narx;

std::vector<CampaignOptions> Defaults(int samples) {
  std::vector<CampaignOptions> o;
  for (const auto& name : DefaultCampaignNames()) {
    o.push_back(DefaultCampaignOptions(name));
    o.back().excitation.num_samples = samples;
  }
  return o;
}

// Per-sample cost of one campaign (one thread): LHS + CVODES interval + record.
void BM_CampaignPerSample(benchmark::State& state) {
  const srmpc::esp::Model model;
  CampaignOptions o = DefaultCampaignOptions("single");
  o.excitation.num_samples = static_cast<int>(state.range(0));
  for (auto _ : state) {
    const Campaign c = RunCampaign(model, o);
    benchmark::DoNotOptimize(c.samples.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_CampaignPerSample)->Arg(4000)->Unit(benchmark::kMillisecond);

// The target in memory: five default campaigns simulated in parallel, then both
// NARX-MISO data sets of each built (table, split, scaler) and rendered to CSV/JSON text.
void BM_AllDefaultCampaignsInMemory(benchmark::State& state) {
  const srmpc::esp::Model model;
  const auto options = Defaults(40000);
  for (auto _ : state) {
    const auto campaigns = RunCampaigns(model, options, static_cast<int>(state.range(0)));
    OutputSet files = CampaignFiles(campaigns);
    for (const auto& c : campaigns) {
      const auto series = CampaignSeries(c, {"f_Hz", "zc"}, {"H_m", "qc_m3h"});
      for (const auto& d : BuildDatasets(series, DatasetOptions(), {})) {
        AddDatasetFiles(d, c.options.name, &files);
      }
    }
    benchmark::DoNotOptimize(files.files().data());
  }
  state.SetItemsProcessed(state.iterations() * 200000);
}
BENCHMARK(BM_AllDefaultCampaignsInMemory)
    ->Arg(2)
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

// The same through files, as `srmpc datagen --campaign all` + `srmpc narx --campaign-dir` do:
// campaigns written, read back, structured, data sets written (to a temp folder).
void BM_AllDefaultCampaignsThroughFiles(benchmark::State& state) {
  const srmpc::esp::Model model;
  const auto options = Defaults(40000);
  const auto dir =
      std::filesystem::temp_directory_path() / ("srmpc_bench_narx_" + std::to_string(::getpid()));
  for (auto _ : state) {
    CampaignFiles(RunCampaigns(model, options, static_cast<int>(state.range(0))))
        .Commit(dir / "dg");
    NarxRunOptions run;
    run.threads = static_cast<int>(state.range(0));
    DatasetsFromCampaignDirs(dir / "dg", run).Commit(dir / "ds");
  }
  std::filesystem::remove_all(dir);
  state.SetItemsProcessed(state.iterations() * 200000);
}
BENCHMARK(BM_AllDefaultCampaignsThroughFiles)
    ->Arg(1)
    ->Arg(2)
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

// Structuring alone: one 40,000-sample series to two data sets (tables, splits, scalers, text).
void BM_StructureOneCampaign(benchmark::State& state) {
  const srmpc::esp::Model model;
  CampaignOptions o = DefaultCampaignOptions("zone1");
  const Campaign c = RunCampaign(model, o);
  const auto series = CampaignSeries(c, {"f_Hz", "zc"}, {"H_m", "qc_m3h"});
  for (auto _ : state) {
    OutputSet files;
    for (const auto& d : BuildDatasets(series, DatasetOptions(), {}))
      AddDatasetFiles(d, "", &files);
    benchmark::DoNotOptimize(files.files().data());
  }
}
BENCHMARK(BM_StructureOneCampaign)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
