#include "srmpc/sr_engine/dataset.h"

#include <fstream>

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "srmpc/common/error.h"

namespace srmpc::sr {
namespace {

void Write(const std::filesystem::path& p, const std::string& text) { std::ofstream(p) << text; }

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const srmpc::Error& e) {
    return e.what();
  }
  return "";
}

TEST(SrDataset, CsvColumnsBecomeFeatureMajorData) {
  test::TempDir dir;
  Write(dir / "a.csv", "a,y,b\n1,10,4\n2,20,5\n3,30,6\n");
  const DatasetBundle d = LoadCsvSplits(dir / "a.csv", std::nullopt, "y", {});
  EXPECT_EQ(d.train.feature_names, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(d.train.rows, 3);
  EXPECT_EQ(d.train.x, (std::vector<double>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(d.train.y, (std::vector<double>{10, 20, 30}));
  EXPECT_FALSE(d.validation.has_value());
  const DatasetBundle only_b = LoadCsvSplits(dir / "a.csv", dir / "a.csv", "y", {"b"});
  EXPECT_EQ(only_b.train.feature_names, (std::vector<std::string>{"b"}));
  ASSERT_TRUE(only_b.validation.has_value());
  EXPECT_EQ(only_b.validation->x, (std::vector<double>{4, 5, 6}));
}

TEST(SrDataset, ClearErrorsForUnknownColumnsAndNaN) {
  test::TempDir dir;
  Write(dir / "a.csv", "a,y\n1,10\n2,nan\n");
  const std::string nan_err = ErrorOf([&] { LoadCsvSplits(dir / "a.csv", std::nullopt, "y", {}); });
  EXPECT_NE(nan_err.find("a.csv:3:2"), std::string::npos) << nan_err;
  EXPECT_NE(nan_err.find("'y'"), std::string::npos) << nan_err;
  Write(dir / "b.csv", "a,y\n1,10\n2,20\n");
  const std::string t = ErrorOf([&] { LoadCsvSplits(dir / "b.csv", std::nullopt, "z", {}); });
  EXPECT_NE(t.find("unknown target column 'z'"), std::string::npos) << t;
  const std::string f = ErrorOf([&] { LoadCsvSplits(dir / "b.csv", std::nullopt, "y", {"q"}); });
  EXPECT_NE(f.find("unknown feature column 'q'"), std::string::npos) << f;
  // A NaN in a column that is not used is fine.
  Write(dir / "c.csv", "a,y,junk\n1,10,nan\n2,20,1\n");
  EXPECT_EQ(LoadCsvSplits(dir / "c.csv", std::nullopt, "y", {"a"}).train.rows, 2);
}

TEST(SrDataset, DatasetFolderExcludesCurrentTimeTargets) {
  test::TempDir dir;
  Write(dir / "dataset.json", R"({"schema": "srmpc.dataset", "schema_version": 1,
    "outputs": ["H", "qc"], "variables": {"H": "head"}, "scaler": {"H": {"mean": 1, "std": 2}},
    "splits": {"train": "train.csv", "validation": "validation.csv", "test": "test.csv"},
    "extra_key": 42})");
  const std::string header = "H_t0,qc_t0,H_t1,qc_t1,f_t0,f_t1\n";
  Write(dir / "train.csv", header + "1,2,3,4,5,6\n7,8,9,10,11,12\n");
  Write(dir / "validation.csv", header + "1,1,1,1,1,1\n");
  const DatasetBundle d = LoadDatasetDir(dir.path(), "H_t0");
  EXPECT_EQ(d.train.feature_names, (std::vector<std::string>{"H_t1", "qc_t1", "f_t0", "f_t1"}));
  EXPECT_EQ(d.train.y, (std::vector<double>{1, 7}));
  ASSERT_TRUE(d.validation.has_value());
  EXPECT_EQ(d.validation->rows, 1);
  EXPECT_EQ(d.metadata["scaler"]["H"]["std"], 2);
  EXPECT_EQ(d.metadata["dataset_json"]["extra_key"], 42);
  const DatasetBundle q = LoadDatasetDir(dir.path(), "qc_t0");
  EXPECT_EQ(q.train.y, (std::vector<double>{2, 8}));
  EXPECT_EQ(q.train.features(), 4);
  Write(dir / "validation.csv", header);  // header-only split: no validation data
  EXPECT_FALSE(LoadDatasetDir(dir.path(), "H_t0").validation.has_value());
  const std::string e = ErrorOf([&] { LoadDatasetDir(dir / "missing", "H_t0"); });
  EXPECT_NE(e.find("dataset.json"), std::string::npos) << e;
}

}  // namespace
}  // namespace srmpc::sr
