#include "srmpc/common/atomic_file.h"

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "srmpc/common/error.h"

namespace srmpc {
namespace {

TEST(CommonAtomicFile, WritesAndReplacesWholeFiles) {
  test::TempDir dir;
  WriteFileAtomically(dir / "a.txt", "first");
  WriteFileAtomically(dir / "a.txt", "second");
  EXPECT_EQ(test::ReadFile(dir / "a.txt"), "second");
  EXPECT_EQ(test::ListDir(dir.path()), std::vector<std::string>{"a.txt"});
}

TEST(CommonAtomicFile, AbandonedWriteLeavesNothing) {
  test::TempDir dir;
  WriteFileAtomically(dir / "keep.txt", "old");
  {
    AtomicFileWriter w(dir / "keep.txt");
    w.stream() << "half of the new content";
    // destroyed without Commit(), as when an exception unwinds
  }
  EXPECT_EQ(test::ReadFile(dir / "keep.txt"), "old");
  EXPECT_EQ(test::ListDir(dir.path()), std::vector<std::string>{"keep.txt"});
}

TEST(CommonAtomicFile, MissingDirectoryIsNamed) {
  test::TempDir dir;
  try {
    WriteFileAtomically(dir / "no" / "such" / "x.csv", "x");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(test::ListDir(dir.path()).empty());
}

}  // namespace
}  // namespace srmpc
