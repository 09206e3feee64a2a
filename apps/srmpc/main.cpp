// srmpc — the command-line front door. Dispatches `srmpc <subcommand> [flags]` to the table of
// registered subcommands (see command.h).
#include <cstring>
#include <iostream>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "command.h"
#include "srmpc/common/interrupt.h"
#include "srmpc/common/version.h"

namespace {

// The subcommands by pipeline stage (README's picture), in the order a user meets them. A
// registered command missing here is still listed, under "other", so none is ever hidden.
const std::vector<std::pair<const char*, std::vector<std::string>>>& Stages() {
  static const std::vector<std::pair<const char*, std::vector<std::string>>> stages = {
      {"plant", {"steady", "inverse", "envelope", "simulate", "step-response"}},
      {"data", {"datagen", "narx", "baseline"}},
      {"symbolic regression", {"fit", "front", "validate", "extrapolation"}},
      {"models and selection", {"manifest", "select-nominal", "ensemble", "calibrate"}},
      {"control", {"qp", "scenario", "robustness", "risk-curve", "codegen"}},
      {"results", {"bench", "report"}},
  };
  return stages;
}

void PrintCommand(std::ostream& out, const std::string& name, const std::string& summary) {
  out << "  " << name << std::string(name.size() < 16 ? 16 - name.size() : 1, ' ') << summary
      << "\n";
}

void PrintUsage(std::ostream& out) {
  out << "usage: srmpc <subcommand> [flags]    (srmpc <subcommand> --help for its flags)\n";
  const auto& commands = srmpc::cli::Commands();
  std::set<std::string> listed;
  for (const auto& [stage, names] : Stages()) {
    out << "\n" << stage << ":\n";
    for (const auto& name : names) {
      const auto it = commands.find(name);
      if (it == commands.end()) continue;
      PrintCommand(out, name, it->second.summary);
      listed.insert(name);
    }
  }
  bool other = false;
  for (const auto& [name, cmd] : commands) {
    if (listed.count(name)) continue;
    if (!other) out << "\nother:\n";
    other = true;
    PrintCommand(out, name, cmd.summary);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    PrintUsage(argc < 2 ? std::cerr : std::cout);
    return argc < 2 ? srmpc::cli::kExitUsage : srmpc::cli::kExitOk;
  }
  if (std::strcmp(argv[1], "--version") == 0) {
    std::cout << srmpc::kProducer << "\n";
    return srmpc::cli::kExitOk;
  }
  const auto& commands = srmpc::cli::Commands();
  const auto it = commands.find(argv[1]);
  if (it == commands.end()) {
    std::cerr << "srmpc: unknown subcommand '" << argv[1] << "'\n\n";
    PrintUsage(std::cerr);
    return srmpc::cli::kExitUsage;
  }
  std::string name = std::string("srmpc ") + argv[1];
  argv[1] = name.data();
  // SIGINT, SIGTERM and SIGHUP stop every command the same way: unfinished outputs removed,
  // exit 128 + signal (docs/reliability.md, "Signals"). srmpc fit installs its own SIGINT and
  // SIGTERM handler on top (it keeps the best front found so far).
  srmpc::InstallInterruptHandling(name);
  return it->second.run(argc - 1, argv + 1);
}
