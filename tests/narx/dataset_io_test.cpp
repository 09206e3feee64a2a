#include "srmpc/narx/dataset_io.h"

#include <cmath>
#include <fstream>
#include <functional>

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "srmpc/common/error.h"
#include "srmpc/common/json_io.h"
#include "srmpc/common/version.h"

namespace srmpc::narx {
namespace {

using srmpc::test::TempDir;

TimeSeries Series(int n) {
  TimeSeries ts;
  SeriesVariable h{"H", "H_m", "m", {}}, q{"qc", "qc_m3h", "m3/h", {}}, f{"f", "f_Hz", "Hz", {}},
      z{"zc", "zc", "fraction", {}};
  for (int k = 0; k < n; ++k) {
    h.values.push_back(40 + std::sin(0.05 * k) + 0.001 * k);
    q.values.push_back(1.2 + 0.3 * std::cos(0.07 * k));
    f.values.push_back(30 + (k * 7 % 31));
    z.values.push_back(0.1 + 0.01 * (k * 3 % 50));
  }
  ts.outputs = {h, q};
  ts.inputs = {f, z};
  return ts;
}

TEST(NarxDatasetIo, MetadataFollowsTheSchemaTheSrEngineReads) {
  const auto sets = BuildDatasets(Series(402), DatasetOptions(), {{"kind", "test"}});
  ASSERT_EQ(sets.size(), 2u);
  const nlohmann::json j = DatasetJson(sets[0]);
  EXPECT_EQ(j["schema"], "srmpc.dataset");
  EXPECT_EQ(j["schema_version"], 2);
  EXPECT_EQ(j["rng"], "xoshiro256**");
  EXPECT_EQ(j["producer"], kProducer);
  EXPECT_EQ(j["target"], "H_t0");
  EXPECT_EQ(j["outputs"], nlohmann::json::array({"H"}));
  EXPECT_EQ(j["features"], nlohmann::json({"H_t1", "f_t0", "f_t1", "zc_t0", "zc_t1"}));
  EXPECT_EQ(j["splits"]["train"], "train.csv");
  EXPECT_EQ(j["splits"]["validation"], "validation.csv");
  EXPECT_EQ(j["splits"]["test"], "test.csv");
  EXPECT_EQ(j["values"], "scaled");
  EXPECT_EQ(j["scaler"]["method"], "zscore");
  EXPECT_EQ(j["lags"]["ny"], 1);
  EXPECT_EQ(j["lags"]["input_timing"], "from_sample");
  EXPECT_EQ(j["lags"]["first_target_sample"], 2);
  const auto& sizes = j["split"]["sizes"];
  EXPECT_EQ(sizes["train"].get<int>() + sizes["validation"].get<int>() + sizes["test"].get<int>(),
            j["rows"].get<int>());
  EXPECT_EQ(j["source"]["kind"], "test");
  // With cross lags the other output is listed, so its _t0 (if present) is never a feature.
  DatasetOptions cross;
  cross.narx.cross_output_lags = true;
  const auto j2 = DatasetJson(BuildDatasets(Series(50), cross, {})[1]);
  EXPECT_EQ(j2["outputs"], nlohmann::json({"qc", "H"}));
  EXPECT_EQ(j2["target"], "qc_t0");
}

TEST(NarxDatasetIo, ScaledFilesReadBackToTheRawTable) {
  TempDir dir;
  for (const auto method : {ScalingMethod::kZScore, ScalingMethod::kMinMax}) {
    DatasetOptions o;
    o.scaling = method;
    const auto sets = BuildDatasets(Series(202), o, {});
    OutputSet out;
    for (const auto& d : sets) AddDatasetFiles(d, "", &out);
    out.Commit(dir / "ds");
    const Dataset& d = sets[1];
    const LoadedDataset ld = ReadDataset(dir / "ds" / "qc");
    EXPECT_TRUE(ld.scaled);
    EXPECT_EQ(ld.train.columns,
              (std::vector<std::string>{"qc_t0", "qc_t1", "f_t0", "f_t1", "zc_t0", "zc_t1"}));
    ASSERT_EQ(ld.train.rows.size(), d.split.train.size());
    ASSERT_EQ(ld.test.rows.size(), d.split.test.size());
    const auto check = [&](const CsvTable& csv, const std::vector<int>& rows) {
      for (size_t i = 0; i < rows.size(); ++i) {
        for (size_t j = 0; j < csv.columns.size(); ++j) {
          const double raw = d.table.values(rows[i], j);
          const double back = ld.scaler.Unscale(d.table.columns[j].variable, csv.rows[i][j]);
          ASSERT_NEAR(back, raw, 1e-12 * std::max(1.0, std::abs(raw)));
        }
      }
    };
    check(ld.train, d.split.train);
    check(ld.validation, d.split.validation);
    check(ld.test, d.split.test);
  }
}

TEST(NarxDatasetIo, RawValuesCanBeStoredInstead) {
  DatasetOptions o;
  o.store_scaled = false;
  const auto sets = BuildDatasets(Series(30), o, {});
  const std::string csv = SplitCsv(sets[0], {0});
  const CsvTable t = ParseCsv(csv, "raw");
  for (size_t j = 0; j < t.columns.size(); ++j) EXPECT_EQ(t.rows[0][j], sets[0].table.values(0, j));
  EXPECT_EQ(DatasetJson(sets[0])["values"], "raw");
}

TEST(NarxDatasetIo, WrongSchemaOrMissingFilesAreClearErrors) {
  TempDir dir;
  const auto sets = BuildDatasets(Series(30), DatasetOptions(), {});
  OutputSet out;
  AddDatasetFiles(sets[0], "", &out);
  out.Commit(dir / "ds");
  nlohmann::json j = ReadJsonFile(dir / "ds/H/dataset.json");
  // A version 1 folder (no "rng": its split came from the former generator) still loads.
  nlohmann::json v1 = j;
  v1["schema_version"] = 1;
  v1.erase("rng");
  WriteJsonFile(dir / "ds/H/dataset.json", v1);
  EXPECT_EQ(ReadDataset(dir / "ds/H").train.rows.size(), sets[0].split.train.size());
  j["schema_version"] = 99;
  WriteJsonFile(dir / "ds/H/dataset.json", j);
  EXPECT_THROW(ReadDataset(dir / "ds/H"), Error);
  EXPECT_THROW(ReadDataset(dir / "nothing"), Error);
}

void WriteText(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

TEST(NarxDatasetIo, LoadDatasetDirExcludesCurrentTimeTargets) {
  TempDir dir;
  WriteText(dir / "dataset.json", R"({"schema": "srmpc.dataset", "schema_version": 1,
    "outputs": ["H", "qc"], "variables": {"H": "head"},
    "scaler": {"method": "zscore", "variables": {"H": {"offset": 1, "scale": 2}}},
    "splits": {"train": "train.csv", "validation": "validation.csv", "test": "test.csv"},
    "extra_key": 42})");
  const std::string header = "H_t0,qc_t0,H_t1,qc_t1,f_t0,f_t1\n";
  WriteText(dir / "train.csv", header + "1,2,3,4,5,6\n7,8,9,10,11,12\n");
  WriteText(dir / "validation.csv", header + "1,1,1,1,1,1\n");
  const sr::DatasetBundle d = LoadDatasetDir(dir.path(), "H_t0");
  EXPECT_EQ(d.train.feature_names, (std::vector<std::string>{"H_t1", "qc_t1", "f_t0", "f_t1"}));
  EXPECT_EQ(d.train.y, (std::vector<double>{1, 7}));
  ASSERT_TRUE(d.validation.has_value());
  EXPECT_EQ(d.validation->rows, 1);
  // The scaler is kept once, inside the verbatim copy of dataset.json (front schema v3).
  EXPECT_FALSE(d.metadata.contains("scaler"));
  EXPECT_EQ(d.metadata["dataset_json"]["scaler"]["variables"]["H"]["scale"], 2);
  EXPECT_EQ(d.metadata["dataset_json"]["extra_key"], 42);
  const sr::DatasetBundle q = LoadDatasetDir(dir.path(), "qc_t0");
  EXPECT_EQ(q.train.y, (std::vector<double>{2, 8}));
  EXPECT_EQ(q.train.features(), 4);
  WriteText(dir / "validation.csv", header);  // header-only split: no validation data
  EXPECT_FALSE(LoadDatasetDir(dir.path(), "H_t0").validation.has_value());
  const std::string e = srmpc::test::ErrorMessage([&] { LoadDatasetDir(dir / "missing", "H_t0"); });
  EXPECT_NE(e.find("dataset.json"), std::string::npos) << e;
}

}  // namespace
}  // namespace srmpc::narx
