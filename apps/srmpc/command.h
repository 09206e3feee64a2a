// The subcommand table of the `srmpc` program. Each cmd_<name>.cpp registers one entry with
// SRMPC_REGISTER_COMMAND; main.cpp dispatches on argv[1]. Keeping one file per subcommand lets
// the modules grow their CLI without touching each other.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <boost/program_options.hpp>
#include <nlohmann/json.hpp>

namespace srmpc::cli {

// Exit codes shared by every subcommand.
inline constexpr int kExitOk = 0;
inline constexpr int kExitError = 1;  // bad input file, infeasible settings, failed run
inline constexpr int kExitUsage = 2;  // unknown or malformed flags

struct Command {
  std::string summary;  // one line for `srmpc --help`
  // Receives the arguments after the subcommand name; argv[0] is "srmpc <name>".
  std::function<int(int argc, char** argv)> run;
};

std::map<std::string, Command>& Commands();

struct Registrar {
  Registrar(const std::string& name, const std::string& summary,
            std::function<int(int, char**)> run) {
    Commands()[name] = Command{summary, std::move(run)};
  }
};

#define SRMPC_CONCAT_INNER(a, b) a##b
#define SRMPC_CONCAT(a, b) SRMPC_CONCAT_INNER(a, b)
#define SRMPC_REGISTER_COMMAND(name, summary, fn) \
  static const ::srmpc::cli::Registrar SRMPC_CONCAT(srmpc_command_, __LINE__)(name, summary, fn)

// Parses flags into `vm`. Handles --help (prints usage, returns kExitOk through *exit_code) and
// parse errors (prints the error and usage to stderr, kExitUsage). Returns true when the caller
// should go on.
bool ParseFlags(const std::string& command, const std::string& usage,
                const boost::program_options::options_description& flags, int argc, char** argv,
                boost::program_options::variables_map* vm, int* exit_code,
                const boost::program_options::positional_options_description* positional = nullptr);

// Runs `body`, turning srmpc::Error and other exceptions into "srmpc <command>: error: ..." on
// stderr and kExitError.
int RunGuarded(const std::string& command, const std::function<int()>& body);

// The models manifest named by a --models flag, or when `flag` is empty the shipped one:
// models/manifest.json in the current folder, else the installed copy
// (<prefix>/share/srmpc/models/manifest.json beside <prefix>/bin/srmpc), else in the source
// tree the program was built from. Throws srmpc::Error naming the places when none exists.
std::filesystem::path FindManifest(const std::string& flag);

// "a,b,,c" -> {"a", "b", "c"}: a comma-separated flag value, empty items dropped.
std::vector<std::string> SplitList(const std::string& text);

// Prints JSON with round-trip precision for doubles.
void PrintJson(const nlohmann::json& j);

}  // namespace srmpc::cli
