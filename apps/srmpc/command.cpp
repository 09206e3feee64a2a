#include "command.h"

#include <iostream>
#include <sstream>

#include "srmpc/common/error.h"

namespace srmpc::cli {

namespace po = boost::program_options;

std::map<std::string, Command>& Commands() {
  static std::map<std::string, Command> table;
  return table;
}

bool ParseFlags(const std::string& command, const std::string& usage,
                const po::options_description& flags, int argc, char** argv,
                po::variables_map* vm, int* exit_code,
                const po::positional_options_description* positional) {
  po::options_description all(flags);
  all.add_options()("help,h", "print this help and exit");
  try {
    auto parser = po::command_line_parser(argc, argv).options(all);
    if (positional) parser.positional(*positional);
    po::store(parser.run(), *vm);
    if (vm->count("help")) {
      std::cout << "usage: " << command << " " << usage << "\n\n" << all << "\n";
      *exit_code = kExitOk;
      return false;
    }
    po::notify(*vm);
  } catch (const po::error& e) {
    std::cerr << command << ": " << e.what() << "\n\nusage: " << command << " " << usage
              << "\n\n"
              << all << "\n";
    *exit_code = kExitUsage;
    return false;
  }
  return true;
}

int RunGuarded(const std::string& command, const std::function<int()>& body) {
  try {
    return body();
  } catch (const srmpc::Error& e) {
    std::cerr << command << ": error: " << e.what() << "\n";
  } catch (const std::exception& e) {
    std::cerr << command << ": internal error: " << e.what() << "\n";
  }
  return kExitError;
}

void PrintJson(const nlohmann::json& j) { std::cout << j.dump(2) << "\n"; }

std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

std::filesystem::path FindManifest(const std::string& flag) {
  if (!flag.empty()) return flag;
  const std::filesystem::path here = "models/manifest.json";
  if (std::filesystem::exists(here)) return here;
  // An installed program (cmake --install): <prefix>/bin/srmpc and <prefix>/share/srmpc/models.
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::filesystem::path installed =
      self.parent_path().parent_path() / "share" / "srmpc" / "models" / "manifest.json";
  if (!ec && !self.empty() && std::filesystem::exists(installed, ec)) return installed;
  const std::filesystem::path shipped = std::filesystem::path(SRMPC_SOURCE_DIR) / here;
  if (std::filesystem::exists(shipped)) return shipped;
  throw Error("no models manifest: pass --models FILE (looked for " + here.string() + ", " +
              (self.empty() ? std::string("<prefix>/share/srmpc/models/manifest.json") : installed.string()) +
              " and " + shipped.string() + ")");
}

}  // namespace srmpc::cli
