#include "common/test_util.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>

#include "srmpc/common/error.h"

namespace srmpc::test {

std::filesystem::path TestDataDir() { return SRMPC_TEST_DATA_DIR; }

std::filesystem::path TestDataFile(const std::filesystem::path& relative) {
  return TestDataDir() / relative;
}

std::filesystem::path SrmpcBinary() { return std::filesystem::path(SRMPC_BIN_DIR) / "srmpc"; }

namespace {
std::string ShellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'') {
      q += "'\\''";
    } else {
      q += c;
    }
  }
  return q + "'";
}
}  // namespace

TempDir::TempDir() {
  static std::atomic<int> counter{0};
  path_ = std::filesystem::temp_directory_path() /
          ("srmpc_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  std::filesystem::remove_all(path_);
  std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) return "";
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> ListDir(const std::filesystem::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    names.push_back(e.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

CommandResult RunSrmpc(const std::vector<std::string>& args) {
  TempDir capture;
  std::string cmd = ShellQuote(SrmpcBinary().string());
  for (const auto& a : args) cmd += " " + ShellQuote(a);
  cmd += " >" + ShellQuote((capture / "out").string()) + " 2>" +
         ShellQuote((capture / "err").string()) + " </dev/null";
  const int status = std::system(cmd.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadFile(capture / "out");
  r.err = ReadFile(capture / "err");
  return r;
}

std::string ErrorMessage(const std::function<void()>& f) { return ErrorMessageOf<Error>(f); }

}  // namespace srmpc::test
