#include "srmpc/narx/pipeline.h"

#include <fstream>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/test_util.h"
#include "srmpc/common/error.h"
#include "srmpc/narx/dataset_io.h"

namespace srmpc::narx {
namespace {

using srmpc::test::ListDir;
using srmpc::test::ReadFile;
using srmpc::test::TempDir;

std::vector<Campaign> SmallCampaigns(const std::vector<std::string>& names, int samples,
                                     std::uint64_t seed = 1) {
  std::vector<CampaignOptions> o;
  for (const auto& n : names) {
    o.push_back(DefaultCampaignOptions(n));
    o.back().excitation.num_samples = samples;
    o.back().seed = seed;
  }
  return RunCampaigns(esp::Model(), o, 2);
}

TEST(NarxPipeline, CampaignCsvReadsBackBitExactly) {
  TempDir dir;
  const auto c = SmallCampaigns({"zone4"}, 200);
  CampaignFiles(c).Commit(dir / "dg");
  SeriesCsvOptions o;
  o.time_column = "t_s";
  o.inputs = {"f_Hz", "zc", "pm_Pa"};
  o.outputs = {"H_m", "qc_m3h", "p_c_Pa"};
  const TimeSeries from_file = ReadSeriesCsv(dir / "dg/zone4/campaign.csv", o);
  const TimeSeries in_memory = CampaignSeries(c[0], o.inputs, o.outputs);
  EXPECT_EQ(from_file.sample_time_s, 30.0);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(from_file.outputs[i].values, in_memory.outputs[i].values);
    EXPECT_EQ(from_file.inputs[i].values, in_memory.inputs[i].values);
  }
}

TEST(NarxPipeline, DatasetRowsAreTheCampaignSamplesWithTheDocumentedLags) {
  TempDir dir;
  const auto c = SmallCampaigns({"zone1"}, 400);
  CampaignFiles(c).Commit(dir / "dg");
  const OutputSet files = DatasetsFromCampaignDirs(dir / "dg" / "zone1", NarxRunOptions());
  files.Commit(dir / "ds");
  EXPECT_EQ(ListDir(dir / "ds"), (std::vector<std::string>{"H", "qc"}));
  const LoadedDataset ld = ReadDataset(dir / "ds" / "H");
  const int first = ld.meta["lags"]["first_target_sample"].get<int>();
  EXPECT_EQ(first, 2);
  const auto& s = c[0].samples;
  // Chronological split: train row r predicts campaign sample first + r.
  for (size_t r = 0; r < ld.train.rows.size(); ++r) {
    const size_t k = first + r;
    const auto raw = [&](int col) {
      const std::string name = ld.train.columns[col];
      return ld.scaler.Unscale(name.substr(0, name.rfind("_t")), ld.train.rows[r][col]);
    };
    ASSERT_NEAR(raw(0), s[k].y.H_m, 1e-9);       // H_t0 = H(t)
    ASSERT_NEAR(raw(1), s[k - 1].y.H_m, 1e-9);   // H_t1 = H(t-1)
    ASSERT_NEAR(raw(2), s[k - 1].u.f_Hz, 1e-9);  // f_t0: applied from t-1, produced H(t)
    ASSERT_NEAR(raw(3), s[k - 2].u.f_Hz, 1e-9);  // f_t1
    ASSERT_NEAR(raw(4), s[k - 1].u.zc, 1e-12);   // zc_t0
    ASSERT_NEAR(raw(5), s[k - 2].u.zc, 1e-12);   // zc_t1
  }
  EXPECT_EQ(ld.meta["source"]["campaign"], "zone1");
  EXPECT_EQ(ld.meta["source"]["box"]["f_min_Hz"], 45.0);
}

TEST(NarxPipeline, CampaignFolderAndCsvPathsGiveTheSameDatasets) {
  TempDir dir;
  CampaignFiles(SmallCampaigns({"zone2"}, 300)).Commit(dir / "dg");
  DatasetOptions d;
  d.scaling = ScalingMethod::kMinMax;
  d.split = SplitOptions::Defaults(SplitMethod::kStratified);
  NarxRunOptions run;
  run.dataset = d;
  DatasetsFromCampaignDirs(dir / "dg", run).Commit(dir / "a");
  SeriesCsvOptions csv;
  csv.time_column = "t_s";
  DatasetsFromCsv(dir / "dg/zone2/campaign.csv", csv, d).Commit(dir / "b");
  for (const char* f : {"H/train.csv", "H/validation.csv", "H/test.csv", "qc/train.csv"}) {
    EXPECT_EQ(ReadFile(dir / "a/zone2" / f), ReadFile(dir / "b" / f)) << f;
    EXPECT_FALSE(ReadFile(dir / "b" / f).empty());
  }
}

// campaign.json is read through JsonReader, the provenance fields copied into the data sets
// too: an ill-typed one fails naming the file and the field.
TEST(NarxPipeline, IllTypedCampaignMetaFieldIsNamed) {
  TempDir dir;
  CampaignFiles(SmallCampaigns({"zone2"}, 200)).Commit(dir / "dg");
  const auto meta_path = dir / "dg/zone2/campaign.json";
  const std::string text = ReadFile(meta_path);
  for (const auto& [key, bad] : std::vector<std::pair<std::string, nlohmann::json>>{
           {"seed", "one"}, {"box", 3}, {"num_samples", -5}, {"producer", 1}}) {
    nlohmann::json meta = nlohmann::json::parse(text);
    meta[key] = bad;
    std::ofstream(meta_path) << meta.dump();
    const std::string m =
        srmpc::test::ErrorMessage([&] { DatasetsFromCampaignDirs(dir / "dg", NarxRunOptions{}); });
    EXPECT_NE(m.find(meta_path.string() + ": " + key + ": must be"), std::string::npos) << m;
  }
}

TEST(NarxPipeline, ThreadCountDoesNotChangeAnyFile) {
  TempDir dir;
  CampaignFiles(SmallCampaigns({"single", "zone3", "zone4"}, 250, 9)).Commit(dir / "dg");
  NarxRunOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const OutputSet a = DatasetsFromCampaignDirs(dir / "dg", one);
  const OutputSet b = DatasetsFromCampaignDirs(dir / "dg", two);
  ASSERT_EQ(a.files().size(), 3u * 2u * 4u);  // campaigns x outputs x files
  EXPECT_EQ(a.files(), b.files());
  EXPECT_EQ(a.files().front().first.begin()->string(), "single");  // nested layout
}

TEST(NarxPipeline, MissingCampaignsAndFailedCampaignsAreErrors) {
  TempDir dir;
  EXPECT_THROW(FindCampaignDirs(dir / "none"), Error);
  EXPECT_THROW(FindCampaignDirs(dir.path()), Error);
  Campaign failed;
  failed.summary.status = CampaignStatus::kIntegratorFailure;
  failed.summary.message = "boom";
  EXPECT_THROW(CampaignFiles({failed}), Error);
}

}  // namespace
}  // namespace srmpc::narx
