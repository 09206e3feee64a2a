// srmpc — the command-line front door. Dispatches `srmpc <subcommand> [flags]` to the table of
// registered subcommands (see command.h).
#include <cstring>
#include <iostream>

#include "command.h"
#include "srmpc/common/interrupt.h"
#include "srmpc/common/version.h"

namespace {

void PrintUsage(std::ostream& out) {
  out << "usage: srmpc <subcommand> [flags]    (srmpc <subcommand> --help for its flags)\n\n"
      << "subcommands:\n";
  for (const auto& [name, cmd] : srmpc::cli::Commands()) {
    out << "  " << name << std::string(name.size() < 16 ? 16 - name.size() : 1, ' ') << cmd.summary
        << "\n";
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
