// `srmpc front <action>`: work with Pareto-front JSON files. Actions are sub-subcommands in
// the table below (`show` now; `select` will join it).
#include <iostream>
#include <map>

#include "command.h"
#include "srmpc/common/error.h"
#include "srmpc/sr_engine/pareto.h"

namespace srmpc::cli {
namespace {

namespace po = boost::program_options;

int RunShow(int argc, char** argv) {
  po::options_description flags("srmpc front show flags");
  flags.add_options()
      ("front", po::value<std::string>()->required(), "Pareto-front JSON file")
      ("select", po::value<std::string>(), "selection rule: best, accuracy or score (default: the file's)")
      ("latex", "print LaTeX instead of infix equations");
  po::positional_options_description positional;
  positional.add("front", 1);
  po::variables_map vm;
  int exit_code = kExitOk;
  if (!ParseFlags(argv[0], "FRONT.json [--select RULE] [--latex]", flags, argc, argv, &vm, &exit_code,
                  &positional)) {
    return exit_code;
  }
  return RunGuarded(argv[0], [&]() -> int {
    const sr::ParetoFront front = sr::ReadFront(vm["front"].as<std::string>());
    const std::string rule = vm.count("select") ? vm["select"].as<std::string>() : front.model_selection;
    if (vm.count("latex")) {
      const int pick = sr::SelectMember(front, rule);
      for (int i = 0; i < static_cast<int>(front.members.size()); ++i) {
        std::cout << (i == pick ? ">> " : "   ") << front.members[i].complexity << "  "
                  << sr::ToLatex(front.members[i].expr, front.features) << "\n";
      }
      return kExitOk;
    }
    std::cout << sr::FrontTable(front, rule);
    return kExitOk;
  });
}

using Action = int (*)(int, char**);
const std::map<std::string, std::pair<Action, const char*>>& Actions() {
  static const std::map<std::string, std::pair<Action, const char*>> table = {
      {"show", {RunShow, "print the front as a table"}},
  };
  return table;
}

int RunFront(int argc, char** argv) {
  auto usage = [&](std::ostream& out) {
    out << "usage: " << argv[0] << " <action> [flags]\n\nactions:\n";
    for (const auto& [name, a] : Actions()) out << "  " << name << "  " << a.second << "\n";
  };
  if (argc < 2) {
    usage(std::cerr);
    return kExitUsage;
  }
  const std::string action = argv[1];
  if (action == "--help" || action == "-h") {
    usage(std::cout);
    return kExitOk;
  }
  const auto it = Actions().find(action);
  if (it == Actions().end()) {
    std::cerr << argv[0] << ": unknown action '" << action << "'\n";
    usage(std::cerr);
    return kExitUsage;
  }
  std::string name = std::string(argv[0]) + " " + action;
  argv[1] = name.data();
  return it->second.first(argc - 1, argv + 1);
}

SRMPC_REGISTER_COMMAND("front", "inspect Pareto-front JSON files (front show)", RunFront);

}  // namespace
}  // namespace srmpc::cli
