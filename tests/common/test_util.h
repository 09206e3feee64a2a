// Helpers shared by the test suite.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace srmpc::test {

// tests/data in the source tree: the test problems that ship with the project (see
// tests/data/README.md). The data is part of the repository, so a test never skips for it.
std::filesystem::path TestDataDir();

// TestDataDir() / relative. The caller checks it with SRMPC_ASSERT_DATA_FILE.
std::filesystem::path TestDataFile(const std::filesystem::path& relative);

// Fails the current test (never skips) when a file of tests/data is missing.
#define SRMPC_ASSERT_DATA_FILE(path)                  \
  ASSERT_TRUE(std::filesystem::is_regular_file(path)) \
      << (path) << " is missing: tests/data is part of the repository"

// The built srmpc program.
std::filesystem::path SrmpcBinary();

struct CommandResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

// Runs `srmpc <args...>` (arguments are shell-quoted) and captures its output.
CommandResult RunSrmpc(const std::vector<std::string>& args);

// A fresh empty directory under the system temp dir, removed by the destructor.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// Reads a whole file; returns "" if it does not exist.
std::string ReadFile(const std::filesystem::path& path);

// The message of the srmpc::Error that `f` throws, "" when it returns normally (any other
// exception propagates and fails the test). For tests that check what an error names.
std::string ErrorMessage(const std::function<void()>& f);

// As ErrorMessage for one kind of error E (e.g. FlagError): "" when `f` returns normally; any
// other exception, another srmpc::Error included, propagates and fails the test.
template <class E>
std::string ErrorMessageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "";
}

// Files in `dir` (names only), sorted; used to check that nothing half-written is left.
std::vector<std::string> ListDir(const std::filesystem::path& dir);

}  // namespace srmpc::test
