#include "srmpc/narx/output_set.h"

#include <fstream>

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "srmpc/common/error.h"

namespace srmpc::narx {
namespace {

using srmpc::test::ListDir;
using srmpc::test::ReadFile;
using srmpc::test::TempDir;

TEST(NarxOutputSet, CommitWritesEverythingAndLeavesNoStaging) {
  TempDir dir;
  OutputSet set;
  set.Add("H/train.csv", "a\n1\n");
  set.Add("H/dataset.json", "{}\n");
  set.Add("qc/train.csv", "b\n2\n");
  const auto out = dir / "out";
  set.Commit(out);
  EXPECT_EQ(ListDir(out), (std::vector<std::string>{"H", "qc"}));
  EXPECT_EQ(ListDir(out / "H"), (std::vector<std::string>{"dataset.json", "train.csv"}));
  EXPECT_EQ(ReadFile(out / "qc/train.csv"), "b\n2\n");
}

TEST(NarxOutputSet, ReplacesEarlierOutputAndKeepsOtherEntries) {
  TempDir dir;
  const auto out = dir / "out";
  OutputSet first;
  first.Add("H/train.csv", "old\n");
  first.Add("H/stale.csv", "stale\n");
  first.Add("keep/x.csv", "x\n");
  first.Commit(out);
  OutputSet second;
  second.Add("H/train.csv", "new\n");
  second.Commit(out);
  EXPECT_EQ(ListDir(out), (std::vector<std::string>{"H", "keep"}));
  EXPECT_EQ(ListDir(out / "H"),
            (std::vector<std::string>{"train.csv"}));  // no stale files mixed in
  EXPECT_EQ(ReadFile(out / "H/train.csv"), "new\n");
}

TEST(NarxOutputSet, UnwritableOutputDirectoryIsAClearErrorAndCreatesNothing) {
  TempDir dir;
  std::ofstream(dir / "file") << "x";
  OutputSet set;
  set.Add("H/train.csv", "a\n");
  try {
    set.Commit(dir / "file" / "out");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot create output directory"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(set.Commit(dir / "file"), Error);  // exists and is not a directory
  EXPECT_EQ(ListDir(dir.path()), (std::vector<std::string>{"file"}));
}

TEST(NarxOutputSet, AFailureHalfWayLeavesTheOutputDirectoryAsItWas) {
  TempDir dir;
  const auto out = dir / "out";
  OutputSet before;
  before.Add("H/train.csv", "kept\n");
  before.Commit(out);
  OutputSet set;
  set.Add("H/train.csv", "new\n");
  set.Add("qc/train.csv", "q\n");
  set.Add("qc/train.csv/oops.csv", "cannot be a file and a folder\n");
  EXPECT_THROW(set.Commit(out), Error);
  EXPECT_EQ(ListDir(out), (std::vector<std::string>{"H"}));
  EXPECT_EQ(ReadFile(out / "H/train.csv"), "kept\n");
  // And a fresh output directory is not left behind.
  EXPECT_THROW(set.Commit(dir / "fresh"), Error);
  EXPECT_FALSE(std::filesystem::exists(dir / "fresh"));
}

TEST(NarxOutputSet, RejectsPathsOutsideTheOutputDirectory) {
  OutputSet set;
  EXPECT_THROW(set.Add("/abs.csv", ""), Error);
  EXPECT_THROW(set.Add("../up.csv", ""), Error);
  EXPECT_THROW(set.Add("", ""), Error);
}

}  // namespace
}  // namespace srmpc::narx
