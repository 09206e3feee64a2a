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

#include "srmpc/common/flag_list.h"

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

// Limits every command applies to the flags of these names (docs/reliability.md); a value
// outside them is a flag error (kExitUsage) before any work starts.
inline constexpr int kMaxThreads = 1024;            // --threads: 0 (all cores) .. kMaxThreads
inline constexpr int kMaxLag = 1000;                // --ny: 1..kMaxLag, --nu: 0..kMaxLag
inline constexpr double kMinTimeoutSeconds = 0.01;  // --timeout: kMinTimeoutSeconds ..
inline constexpr double kMaxTimeoutSeconds = 1e7;   //   kMaxTimeoutSeconds (about 115 days)
inline constexpr double kMaxNoiseSigma = 1e3;       // --noise-sigma-H [m], --noise-sigma-qc [m3/h]
inline constexpr int kMaxEpisodes = 10000000;       // --episodes: 1..kMaxEpisodes
inline constexpr int kMaxCurvePoints = 100000;      // --points: 2..kMaxCurvePoints
inline constexpr int kMaxIterations = 100000000;    // --iterations, --niterations: 1..
inline constexpr int kMaxSamples = 100000000;       // --samples: 1..kMaxSamples
inline constexpr double kMaxIntervalSeconds = 1e7;  // --checkpoint/progress-interval: 0..

// Parses flags into `vm`. Handles --help (prints usage, returns kExitOk through *exit_code) and
// parse errors (prints the error and usage to stderr, kExitUsage). Returns true when the caller
// should go on. Also kExitUsage: a positional argument the command does not take (without
// `positional`, any), a floating-point flag that is not finite, and a flag outside the limits
// above, and a negative value of an unsigned flag (a seed: "-1" would wrap to 2^64 - 1).
bool ParseFlags(const std::string& command, const std::string& usage,
                const boost::program_options::options_description& flags, int argc, char** argv,
                boost::program_options::variables_map* vm, int* exit_code,
                const boost::program_options::positional_options_description* positional = nullptr);

// Throws a FlagError: a usage error found after ParseFlags (flags that exclude or need each
// other, a value outside the flag's limits). RunGuarded prints it with a pointer to --help and
// returns kExitUsage, so every usage error exits 2 (docs/cli.md).
[[noreturn]] void UsageError(const std::string& message);

// A UsageError ("--id: unknown value '9' (one of 1, 1n, 2, 3, 3t)") unless `value` is one of
// `choices`.
void RequireChoice(const std::string& flag, const std::string& value,
                   const std::vector<std::string>& choices);

// Runs `body`, turning srmpc::Error and other exceptions into "srmpc <command>: error: ..." on
// stderr and kExitError; a FlagError (a malformed comma list) gives kExitUsage and points at
// --help; std::bad_alloc becomes "out of memory while running <command>".
int RunGuarded(const std::string& command, const std::function<int()>& body);

// The inputs and outputs of one command, checked before any work starts: outputs never destroy
// (docs/reliability.md). Input*() registers a path the command reads (srmpc::ProtectInput, so
// every later write anywhere in the process refuses to replace it); Output*() collects the
// paths it writes; Check() throws srmpc::Error, naming flag and path, when an output exists
// and is a symlink / directory / FIFO / device (a folder output: not a directory), resolves
// to or contains an input, two outputs name the same file, or a file output's folder is
// missing. Empty paths are ignored.
class OutputGuard {
 public:
  OutputGuard& Input(const std::string& flag, const std::filesystem::path& file);
  // A data-set folder (narx layout): its dataset.json and the split CSVs that file names.
  // Other files in the folder (e.g. a front written there earlier) are not inputs.
  OutputGuard& InputDataset(const std::string& flag, const std::filesystem::path& dir);
  // A file written; `creates_parent`: the writer creates its folder itself.
  OutputGuard& Output(const std::string& flag, const std::filesystem::path& file,
                      bool creates_parent = false);
  // A folder that entries are written into (the entries are checked again when written);
  // `files`: names of the files it will hold, checked now as file outputs.
  OutputGuard& OutputFolder(const std::string& flag, const std::filesystem::path& dir,
                            const std::vector<std::string>& files = {});
  void Check() const;

 private:
  struct Out {
    std::string flag;
    std::filesystem::path path;
    bool folder = false;
    bool creates_parent = false;
  };
  std::vector<Out> outputs_;
};

// The models manifest named by a --models flag, or when `flag` is empty the shipped one:
// models/manifest.json in the current folder, else the installed copy
// (<prefix>/share/srmpc/models/manifest.json beside <prefix>/bin/srmpc), else in the source
// tree the program was built from. Throws srmpc::Error naming the places when none exists.
std::filesystem::path FindManifest(const std::string& flag);

// Comma-list flags: ParseNameList, ParseNumberList, ParseIntList and FlagError
// (srmpc/common/flag_list.h).
using srmpc::FlagError;
using srmpc::ParseIntList;
using srmpc::ParseNameList;
using srmpc::ParseNumberList;

// A command with one action word (`srmpc manifest build ...`, `srmpc ensemble select ...`):
// checks argv[1] == action (usage on stdout for -h/--help, usage and kExitUsage on stderr for
// anything else or nothing) and runs `run` on the rest with argv[0] = "<command> <action>".
int RunAction(int argc, char** argv, const char* usage, const std::string& action,
              const std::function<int(int, char**)>& run);

// Prints JSON with round-trip precision for doubles.
void PrintJson(const nlohmann::json& j);

}  // namespace srmpc::cli
