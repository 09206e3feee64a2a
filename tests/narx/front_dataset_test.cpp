// The scaler of a front's "dataset" metadata: schema v3 stores it once (inside dataset_json);
// v1/v2 files with the copy beside it, and hand-made fronts whose dataset is a dataset.json,
// still load; two copies that differ are refused with both paths named. Also the data-set
// meta readers (chronological split, first target sample, the folder loader) name the file and
// the JSON path of a bad field.
#include "srmpc/narx/front_dataset.h"

#include <cmath>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "runtime_test_util.h"
#include "srmpc/narx/dataset_io.h"
#include "srmpc/narx/model.h"

namespace srmpc::narx {
namespace {

using namespace srmpc::narx::test;

const std::vector<std::string> kFeatures = {"H_t1", "f_t0"};
const ScaleMap kScales = {{"H", {30.0, 12.0}}, {"f", {45.0, 8.0}}};

// y_s = 0.5 H_s + 0.25 f_s on scaled values.
sr::Expression Expr() { return Add(Mul(C(0.5), V(0)), Mul(C(0.25), V(1))); }

sr::ParetoFront V3Front() {
  return MakeFront(kFeatures, "H_t0", DatasetJson("H", {"H"}, {"f"}, kScales), {Expr()});
}

// The physical prediction written out by hand: y = 30 + 12 (0.5 (H - 30)/12 + 0.25 (f - 45)/8).
double ByHand(double h, double f) { return 30 + 12 * (0.5 * (h - 30) / 12 + 0.25 * (f - 45) / 8); }

TEST(NarxFrontDataset, V3FormStoresTheScalerOnceAndLoads) {
  const sr::ParetoFront f = V3Front();
  EXPECT_FALSE(f.dataset.contains("scaler"));
  const FrontScalerJson s = FindFrontScaler(f.dataset, "v3.json");
  ASSERT_NE(s.json, nullptr);
  EXPECT_EQ(s.path, "dataset.dataset_json.scaler");
  const NarxModel m = NarxModel::FromFront(f, 0, "v3.json");
  const double x[] = {40.0, 50.0};
  EXPECT_NEAR(m.Evaluate(x), ByHand(40, 50), 1e-12);
}

TEST(NarxFrontDataset, V2FormWithEqualCopiesLoadsTheSameModel) {
  sr::ParetoFront v2 = V3Front();
  v2.dataset["scaler"] = v2.dataset["dataset_json"]["scaler"];
  const double x[] = {41.0, 38.0};
  EXPECT_EQ(NarxModel::FromFront(v2, 0, "v2.json").Evaluate(x),
            NarxModel::FromFront(V3Front(), 0, "v3.json").Evaluate(x));
  // Upgrading drops the copy and nothing else.
  const nlohmann::json once = WithScalerOnce(v2.dataset, "v2.json");
  EXPECT_EQ(once, V3Front().dataset);
}

TEST(NarxFrontDataset, CopiesThatDifferAreRefusedNamingBothPaths) {
  sr::ParetoFront f = V3Front();
  f.dataset["scaler"] = f.dataset["dataset_json"]["scaler"];
  f.dataset["scaler"]["variables"]["H"]["scale"] = 13.0;
  for (const auto& call :
       std::vector<std::function<void()>>{[&] { NarxModel::FromFront(f, 0, "two.json"); },
                                          [&] { WithScalerOnce(f.dataset, "two.json"); }}) {
    const std::string m = srmpc::test::ErrorMessage(call);
    EXPECT_EQ(m.rfind("two.json: ", 0), 0u) << m;
    EXPECT_NE(m.find("dataset.scaler"), std::string::npos) << m;
    EXPECT_NE(m.find("dataset.dataset_json.scaler"), std::string::npos) << m;
  }
}

TEST(NarxFrontDataset, OlderAndHandMadeFormsStillLoad) {
  const double x[] = {35.0, 52.0};
  // A v1/v2 front of a data set without a scaler in its dataset.json: the copy beside it (the
  // writer stored null when there was none, which counts as absent).
  sr::ParetoFront outer = V3Front();
  outer.dataset["scaler"] = outer.dataset["dataset_json"]["scaler"];
  outer.dataset["dataset_json"].erase("scaler");
  EXPECT_EQ(FindFrontScaler(outer.dataset, "o.json").path, "dataset.scaler");
  EXPECT_NEAR(NarxModel::FromFront(outer, 0, "o.json").Evaluate(x), ByHand(35, 52), 1e-12);
  EXPECT_EQ(WithScalerOnce(outer.dataset, "o.json"), outer.dataset);  // the only scaler stays
  sr::ParetoFront null_copy = V3Front();
  null_copy.dataset["scaler"] = nullptr;
  EXPECT_EQ(FindFrontScaler(null_copy.dataset, "n.json").path, "dataset.dataset_json.scaler");
  EXPECT_FALSE(WithScalerOnce(null_copy.dataset, "n.json").contains("scaler"));
  // A hand-made front whose "dataset" is a dataset.json itself.
  sr::ParetoFront hand = V3Front();
  hand.dataset = hand.dataset["dataset_json"];
  EXPECT_EQ(FindFrontScaler(hand.dataset, "h.json").path, "dataset.scaler");
  EXPECT_NEAR(NarxModel::FromFront(hand, 0, "h.json").Evaluate(x), ByHand(35, 52), 1e-12);
}

TEST(NarxFrontDataset, IllTypedDatasetFieldsNameTheirPath) {
  const auto expect = [](const sr::ParetoFront& f, const std::string& path) {
    const std::string m =
        srmpc::test::ErrorMessage([&] { NarxModel::FromFront(f, 0, "bad.json"); });
    EXPECT_EQ(m.rfind("bad.json: " + path + ": must be", 0), 0u) << m;
  };
  sr::ParetoFront f = V3Front();
  f.dataset["dataset_json"]["values"] = 1;
  expect(f, "dataset.dataset_json.values");
  f = V3Front();
  f.dataset["dataset_json"]["outputs"] = {"H", 2};
  expect(f, "dataset.dataset_json.outputs[1]");
  f = V3Front();
  f.dataset["dataset_json"]["variables"][0]["name"] = false;
  expect(f, "dataset.dataset_json.variables[0].name");
  f = V3Front();
  f.dataset["dataset_json"]["target_output"] = nlohmann::json::array();
  expect(f, "dataset.dataset_json.target_output");
}

TEST(NarxFrontDataset, InfixMetadataNeedsAFeatureArray) {
  nlohmann::json meta = DatasetJson("H", {"H"}, {"f"}, kScales);
  meta["features"] = {"H_t1", 3};
  const std::string m =
      srmpc::test::ErrorMessage([&] { NarxModel::FromInfix("H_t1", meta, true, "ds.json"); });
  EXPECT_EQ(m.rfind("ds.json: features[1]: must be a string", 0), 0u) << m;
}

// `srmpc front upgrade` reads a v2 front (the scaler twice) and writes v3 (once); it refuses an
// output over its input and a front whose copies differ, writing nothing.
TEST(NarxFrontDataset, UpgradeCommandWritesTheScalerOnce) {
  srmpc::test::TempDir dir;
  nlohmann::json v2 = sr::FrontToJson(V3Front());
  v2["schema_version"] = 2;
  v2["dataset"]["scaler"] = v2["dataset"]["dataset_json"]["scaler"];
  std::ofstream(dir / "v2.json") << v2.dump(2);
  const std::string in = (dir / "v2.json").string(), out = (dir / "v3.json").string();
  auto r = srmpc::test::RunSrmpc({"front", "upgrade", in, "--out", out});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json v3 = nlohmann::json::parse(srmpc::test::ReadFile(out));
  EXPECT_EQ(v3["schema_version"], 3);
  EXPECT_FALSE(v3["dataset"].contains("scaler"));
  EXPECT_EQ(v3["dataset"]["dataset_json"]["scaler"], v2["dataset"]["scaler"]);
  // Everything else as it was.
  v2["dataset"].erase("scaler");
  v2.erase("schema_version");
  v3.erase("schema_version");
  EXPECT_EQ(v3, v2);

  const std::string before = srmpc::test::ReadFile(in);
  r = srmpc::test::RunSrmpc({"front", "upgrade", in, "--out", in});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(srmpc::test::ReadFile(in), before);
  nlohmann::json differ = nlohmann::json::parse(before);
  differ["dataset"]["scaler"]["variables"]["f"]["offset"] = 44.0;
  std::ofstream(dir / "differ.json") << differ.dump();
  r = srmpc::test::RunSrmpc(
      {"front", "upgrade", (dir / "differ.json").string(), "--out", (dir / "d3.json").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("dataset.scaler and dataset.dataset_json.scaler differ"), std::string::npos)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "d3.json"));
  EXPECT_EQ(srmpc::test::RunSrmpc({"front", "upgrade", in}).exit_code, 2);  // --out is required
}

LoadedDataset MetaOnly(const nlohmann::json& meta) {
  LoadedDataset d;
  d.dir = "set";
  d.meta = meta;
  return d;
}

TEST(NarxDatasetMeta, ChronologicalSplitAndFirstSampleNameTheField) {
  const std::string file = (std::filesystem::path("set") / "dataset.json").string();
  EXPECT_NO_THROW(RequireChronologicalSplit(
      MetaOnly({{"split", {{"method", "chrono"}, {"rows_in_time_order", true}}}}), "x"));
  std::string m = srmpc::test::ErrorMessage([&] {
    RequireChronologicalSplit(MetaOnly({{"split", {{"method", "stratified"}}}}), "the test");
  });
  EXPECT_EQ(m.rfind(file + ": split.method: must be \"chrono\"", 0), 0u) << m;
  EXPECT_NE(m.find("the test needs a chronological split"), std::string::npos) << m;
  m = srmpc::test::ErrorMessage([&] {
    RequireChronologicalSplit(
        MetaOnly({{"split", {{"method", "chrono"}, {"rows_in_time_order", false}}}}), "x");
  });
  EXPECT_EQ(m.rfind(file + ": split.rows_in_time_order: must be true", 0), 0u) << m;
  m = srmpc::test::ErrorMessage([&] {
    RequireChronologicalSplit(MetaOnly({{"split", {{"method", 7}}}}), "x");
  });
  EXPECT_EQ(m.rfind(file + ": split.method: must be a string", 0), 0u) << m;
  EXPECT_EQ(FirstTargetSample(MetaOnly({{"lags", {{"first_target_sample", 3}}}})), 3);
  EXPECT_EQ(FirstTargetSample(MetaOnly(nlohmann::json::object())), 0);
  m = srmpc::test::ErrorMessage([&] {
    FirstTargetSample(MetaOnly({{"lags", {{"first_target_sample", "3"}}}}));
  });
  EXPECT_EQ(m.rfind(file + ": lags.first_target_sample: must be an integer", 0), 0u) << m;
}

TEST(NarxDatasetMeta, LoadDatasetDirNamesTheBadField) {
  srmpc::test::TempDir dir;
  std::ofstream(dir / "train.csv") << "H_t0,H_t1\n1,2\n";
  // A valid dataset.json with one key replaced (null: removed).
  const auto expect = [&](const std::string& key, const nlohmann::json& value,
                          const std::string& path, const std::string& what = ": must be") {
    nlohmann::json meta = {
        {"schema", "srmpc.dataset"},
        {"schema_version", 2},
        {"target", "H_t0"},
        {"splits", {{"train", "train.csv"}}},
        {"scaler", {{"method", "zscore"}, {"variables", {{"H", {{"offset", 0}, {"scale", 1}}}}}}}};
    if (value.is_null()) {
      meta.erase(key);
    } else {
      meta[key] = value;
    }
    std::ofstream(dir / "dataset.json") << meta.dump();
    const std::string m = srmpc::test::ErrorMessage([&] { LoadDatasetDir(dir.path(), "H_t0"); });
    EXPECT_EQ(m.rfind((dir / "dataset.json").string() + ": " + path + what, 0), 0u)
        << path << ": " << m;
  };
  expect("splits", {{"train", 3}}, "splits.train");
  expect("splits", nlohmann::json::array(), "splits");
  expect("outputs", {"H", 1}, "outputs[1]");
  expect("splits", {{"train", "train.csv"}, {"validation", false}}, "splits.validation");
  expect("splits", {{"train", "../train.csv"}}, "splits.train",
         ": must be a file name inside the data-set folder");
  expect("features", {"H_t1", "H_t1"}, "features[1]", ": 'H_t1' appears twice");
  expect("features", {"H_t0"}, "features", ": holds the target");
  expect("values", "cooked", "values", ": must be \"scaled\" or \"raw\"");
  expect("scaler", {{"method", "zscore"}, {"variables", {{"H", {{"offset", 0}, {"scale", 0}}}}}},
         "scaler.variables.H.scale", ": must be > 0");
  expect("lags", {{"ny", 0}}, "lags.ny", ": must be");
  expect(
      "split",
      {{"method", "chrono"}, {"fractions", {{"train", 0.5}, {"validation", 0.5}, {"test", 0.5}}}},
      "split.fractions", ": the fractions sum to 1.5");
  // The schema and an integer version are required: a missing, string or unknown version is
  // refused, as is another schema.
  const auto expect_schema = [&](const std::string& key, const nlohmann::json& value,
                                 const std::string& what) {
    nlohmann::json meta = {
        {"schema", "srmpc.dataset"},
        {"schema_version", 2},
        {"splits", {{"train", "train.csv"}}},
        {"scaler", {{"method", "zscore"}, {"variables", nlohmann::json::object()}}}};
    if (value.is_null()) {
      meta.erase(key);
    } else {
      meta[key] = value;
    }
    std::ofstream(dir / "dataset.json") << meta.dump();
    const std::string m = srmpc::test::ErrorMessage([&] { LoadDatasetDir(dir.path(), "H_t0"); });
    EXPECT_NE(m.find((dir / "dataset.json").string() + ": " + what), std::string::npos) << m;
  };
  expect_schema("schema", "other", "field 'schema' is \"other\"");
  expect_schema("schema", nullptr, "field 'schema' is missing");
  expect_schema("schema_version", nullptr, "field 'schema_version' is missing or not an integer");
  expect_schema("schema_version", "2", "field 'schema_version' is missing or not an integer");
  expect_schema("schema_version", 3, "schema_version 3 is not supported");
  expect_schema("schema_version", 4294967297ULL, "schema_version 4294967297 is not supported");
}

}  // namespace
}  // namespace srmpc::narx
