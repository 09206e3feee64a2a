// Helpers shared by the test suite.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace srmpc::test {

// ../shared beside the project root, or an empty path when it is absent.
std::filesystem::path SharedDir();

// Skips the current test with a message when ../shared is absent.
#define SRMPC_REQUIRE_SHARED()                                                         \
  do {                                                                                 \
    if (::srmpc::test::SharedDir().empty())                                            \
      GTEST_SKIP() << "../shared is absent (" SRMPC_SHARED_DIR "); skipping this test"; \
  } while (0)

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

// Files in `dir` (names only), sorted; used to check that nothing half-written is left.
std::vector<std::string> ListDir(const std::filesystem::path& dir);

}  // namespace srmpc::test
