#include "srmpc/common/atomic_file.h"

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "srmpc/common/error.h"
#include "srmpc/common/output_guard.h"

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

// --- the output guard and all-or-nothing file sets (docs/reliability.md) ---------------------

TEST(CommonOutputGuard, RefusesSymlinksDirectoriesAndInputs) {
  test::TempDir dir;
  WriteFileAtomically(dir / "in.csv", "data");
  std::filesystem::create_symlink(dir / "in.csv", dir / "link");
  std::filesystem::create_directory(dir / "sub");
  EXPECT_THROW(WriteFileAtomically(dir / "link", "x"), Error);
  EXPECT_THROW(WriteFileAtomically(dir / "sub", "x"), Error);
  ProtectInput(dir / "in.csv", "--in");
  try {
    WriteFileAtomically(dir / "sub" / ".." / "in.csv", "x");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--in"), std::string::npos) << e.what();
  }
  EXPECT_THROW(CheckOutputTarget(dir.path(), OutputKind::kDirectory), Error);  // contains in.csv
  EXPECT_NO_THROW(CheckOutputTarget(dir.path(), OutputKind::kFolder));         // written into: fine
  EXPECT_NO_THROW(CheckOutputTarget(dir / "new.csv"));
  ClearProtectedInputs();
  EXPECT_EQ(test::ReadFile(dir / "in.csv"), "data");
  EXPECT_TRUE(std::filesystem::is_symlink(dir / "link"));
  EXPECT_EQ(test::ListDir(dir.path()), (std::vector<std::string>{"in.csv", "link", "sub"}));
}

TEST(CommonAtomicFileSet, NothingIsWrittenWhenOneTargetIsRefused) {
  test::TempDir dir;
  std::filesystem::create_directory(dir / "c.json");
  try {
    AtomicFileSet set;
    set.Add(dir / "a.csv", "a");
    set.Add(dir / "b.json", "b");
    set.Add(dir / "c.json", "c");  // a directory: refused before anything is renamed
    set.Commit();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("c.json"), std::string::npos) << e.what();
  }
  EXPECT_EQ(test::ListDir(dir.path()), std::vector<std::string>{"c.json"});
}

TEST(CommonAtomicFileSet, AFailedRenameRollsBackTheOthers) {
  test::TempDir dir;
  WriteFileAtomically(dir / "old.csv", "previous");
  AtomicFileSet set;
  set.Add(dir / "old.csv", "replacement");
  set.Add(dir / "new.json", "new");
  set.Add(dir / "late.json", "late");
  // late.json becomes a directory after it was opened: its commit fails after the first two
  // were renamed, and those are rolled back (old.csv restored, new.json removed).
  std::filesystem::create_directory(dir / "late.json");
  EXPECT_THROW(set.Commit(), Error);
  EXPECT_EQ(test::ReadFile(dir / "old.csv"), "previous");
  EXPECT_EQ(test::ListDir(dir.path()), (std::vector<std::string>{"late.json", "old.csv"}));
}

TEST(CommonAtomicFileSet, CommitsEveryFile) {
  test::TempDir dir;
  WriteFileAtomically(dir / "a", "1");
  AtomicFileSet set;
  set.Add(dir / "a", "2");
  set.Add(dir / "b") << "3";
  set.Commit();
  EXPECT_EQ(test::ReadFile(dir / "a"), "2");
  EXPECT_EQ(test::ReadFile(dir / "b"), "3");
  EXPECT_EQ(test::ListDir(dir.path()), (std::vector<std::string>{"a", "b"}));
}

}  // namespace
}  // namespace srmpc
