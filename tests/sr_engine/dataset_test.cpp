#include "srmpc/sr_engine/dataset.h"

#include <fstream>

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "srmpc/common/error.h"

namespace srmpc::sr {
namespace {

void Write(const std::filesystem::path& p, const std::string& text) { std::ofstream(p) << text; }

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
  const std::string nan_err =
      srmpc::test::ErrorMessage([&] { LoadCsvSplits(dir / "a.csv", std::nullopt, "y", {}); });
  EXPECT_NE(nan_err.find("a.csv:3:2"), std::string::npos) << nan_err;
  EXPECT_NE(nan_err.find("'y'"), std::string::npos) << nan_err;
  Write(dir / "b.csv", "a,y\n1,10\n2,20\n");
  const std::string t =
      srmpc::test::ErrorMessage([&] { LoadCsvSplits(dir / "b.csv", std::nullopt, "z", {}); });
  EXPECT_NE(t.find("unknown target column 'z'"), std::string::npos) << t;
  const std::string f =
      srmpc::test::ErrorMessage([&] { LoadCsvSplits(dir / "b.csv", std::nullopt, "y", {"q"}); });
  EXPECT_NE(f.find("unknown feature column 'q'"), std::string::npos) << f;
  // A NaN in a column that is not used is fine.
  Write(dir / "c.csv", "a,y,junk\n1,10,nan\n2,20,1\n");
  EXPECT_EQ(LoadCsvSplits(dir / "c.csv", std::nullopt, "y", {"a"}).train.rows, 2);
}

}  // namespace
}  // namespace srmpc::sr
