#include "command.h"

#include <cmath>
#include <iostream>
#include <new>
#include <sstream>

#include "srmpc/common/error.h"
#include "srmpc/common/json_io.h"
#include "srmpc/common/output_guard.h"

namespace srmpc::cli {

namespace po = boost::program_options;

std::map<std::string, Command>& Commands() {
  static std::map<std::string, Command> table;
  return table;
}

namespace {

std::string Num(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

// The flag limits of command.h; returns "" or the complaint.
std::string CheckFlagValues(const po::variables_map& vm) {
  struct IntLimit {
    const char* name;
    long min, max;
    const char* what;
  };
  static const IntLimit int_limits[] = {
      {"threads", 0, kMaxThreads, "worker threads, 0 = all cores"},
      {"ny", 1, kMaxLag, "output lags"},
      {"nu", 0, kMaxLag, "input lags"},
      {"episodes", 1, kMaxEpisodes, "episodes"},
      {"points", 2, kMaxCurvePoints, "points per curve"},
      {"iterations", 1, kMaxIterations, "iterations"},
      {"niterations", 1, kMaxIterations, "iterations"},
      {"samples", 1, kMaxSamples, "samples"},
  };
  struct DoubleLimit {
    const char* name;
    double min, max;
    const char* what;
  };
  static const DoubleLimit double_limits[] = {
      {"timeout", kMinTimeoutSeconds, kMaxTimeoutSeconds, "seconds"},
      {"noise-sigma-H", 0, kMaxNoiseSigma, "m"},
      {"noise-sigma-qc", 0, kMaxNoiseSigma, "m3/h"},
      {"checkpoint-interval", 0, kMaxIntervalSeconds, "seconds"},
      {"progress-interval", 0, kMaxIntervalSeconds, "seconds"},
  };
  for (const auto& [name, value] : vm) {
    if (const double* d = boost::any_cast<double>(&value.value())) {
      if (!std::isfinite(*d)) return "--" + name + " must be a finite number, got " + Num(*d);
    }
  }
  for (const auto& l : int_limits) {
    if (!vm.count(l.name)) continue;
    const int* v = boost::any_cast<int>(&vm[l.name].value());
    if (v && (*v < l.min || *v > l.max)) {
      return std::string("--") + l.name + " must be in " + std::to_string(l.min) + ".." +
             std::to_string(l.max) + " (" + l.what + "), got " + std::to_string(*v);
    }
  }
  for (const auto& l : double_limits) {
    if (!vm.count(l.name)) continue;
    const double* v = boost::any_cast<double>(&vm[l.name].value());
    if (v && !(*v >= l.min && *v <= l.max)) {
      return std::string("--") + l.name + " must be in [" + Num(l.min) + ", " + Num(l.max) + "] " +
             l.what + ", got " + Num(*v);
    }
  }
  return "";
}

// True for the flags whose value is an unsigned integer (seeds): boost::program_options reads
// "-1" into one as 2^64 - 1 without a word, so the sign is checked on the raw token.
bool IsUnsignedFlag(const po::value_semantic* s) {
  return dynamic_cast<const po::typed_value<unsigned long long>*>(s) ||
         dynamic_cast<const po::typed_value<unsigned long>*>(s) ||
         dynamic_cast<const po::typed_value<unsigned int>*>(s);
}

// "" or the complaint about an unsigned flag given a negative value ("--seed -1").
std::string CheckUnsignedTokens(const po::parsed_options& parsed,
                                const po::options_description& flags) {
  for (const po::basic_option<char>& o : parsed.options) {
    const po::option_description* d = flags.find_nothrow(o.string_key, false);
    if (!d || !IsUnsignedFlag(d->semantic().get())) continue;
    for (const std::string& v : o.value) {
      const std::size_t first = v.find_first_not_of(" \t");
      if (first != std::string::npos && v[first] == '-') {
        return "--" + o.string_key + " must be a non-negative integer, got '" + v + "'";
      }
    }
  }
  return "";
}

}  // namespace

void UsageError(const std::string& message) { throw FlagError(message); }

void RequireChoice(const std::string& flag, const std::string& value,
                   const std::vector<std::string>& choices) {
  std::string list;
  for (const std::string& c : choices) {
    if (c == value) return;
    list += (list.empty() ? "" : ", ") + c;
  }
  UsageError(flag + ": unknown value '" + value + "' (one of " + list + ")");
}

bool ParseFlags(const std::string& command, const std::string& usage,
                const po::options_description& flags, int argc, char** argv, po::variables_map* vm,
                int* exit_code, const po::positional_options_description* positional) {
  po::options_description all(flags);
  all.add_options()("help,h", "print this help and exit");
  // Positional arguments beyond those the command takes (without `positional`: any) are
  // collected into a hidden option and refused, instead of being silently ignored.
  const char* const kStray = "srmpc-unexpected-argument";
  po::options_description parsed(all);
  parsed.add_options()(kStray, po::value<std::vector<std::string>>());
  po::positional_options_description pos =
      positional ? *positional : po::positional_options_description();
  pos.add(kStray, -1);
  std::string unsigned_error;
  try {
    auto parser = po::command_line_parser(argc, argv).options(parsed);
    parser.positional(pos);
    const po::parsed_options parsed_options = parser.run();
    po::store(parsed_options, *vm);
    if (vm->count("help")) {
      std::cout << "usage: " << command << " " << usage << "\n\n" << all << "\n";
      *exit_code = kExitOk;
      return false;
    }
    if (vm->count(kStray)) {
      std::string list;
      for (const auto& a : (*vm)[kStray].as<std::vector<std::string>>()) list += " '" + a + "'";
      throw po::error("unexpected argument(s) without a flag:" + list);
    }
    po::notify(*vm);
    unsigned_error = CheckUnsignedTokens(parsed_options, flags);
  } catch (const po::error& e) {
    std::cerr << command << ": " << e.what() << "\n\nusage: " << command << " " << usage << "\n\n"
              << all << "\n";
    *exit_code = kExitUsage;
    return false;
  }
  const std::string bad = unsigned_error.empty() ? CheckFlagValues(*vm) : unsigned_error;
  if (!bad.empty()) {
    std::cerr << command << ": " << bad << " (see " << command << " --help)\n";
    *exit_code = kExitUsage;
    return false;
  }
  return true;
}

int RunGuarded(const std::string& command, const std::function<int()>& body) {
  try {
    return body();
  } catch (const FlagError& e) {
    std::cerr << command << ": error: " << e.what() << " (see " << command << " --help)\n";
    return kExitUsage;
  } catch (const srmpc::Error& e) {
    std::cerr << command << ": error: " << e.what() << "\n";
  } catch (const std::bad_alloc&) {
    std::cerr << command << ": error: out of memory while running " << command
              << " (the inputs or the settings ask for more memory than is available)\n";
  } catch (const std::length_error& e) {
    std::cerr << command << ": error: out of memory while running " << command
              << " (a size is too large: " << e.what() << ")\n";
  } catch (const std::exception& e) {
    std::cerr << command << ": internal error: " << e.what() << "\n";
  } catch (...) {
    std::cerr << command << ": internal error: unknown exception\n";
  }
  return kExitError;
}

OutputGuard& OutputGuard::Input(const std::string& flag, const std::filesystem::path& file) {
  ProtectInput(file, flag);
  return *this;
}

OutputGuard& OutputGuard::InputDataset(const std::string& flag, const std::filesystem::path& dir) {
  const auto meta = dir / "dataset.json";
  ProtectInput(meta, flag);
  try {
    const nlohmann::json j = ReadJsonFile(meta);
    if (j.is_object() && j.contains("splits") && j["splits"].is_object()) {
      for (const auto& [name, file] : j["splits"].items()) {
        if (file.is_string()) ProtectInput(dir / file.get<std::string>(), flag);
      }
    }
  } catch (const std::exception&) {
    // Unreadable or invalid: the loader reports it, naming the file.
  }
  return *this;
}

OutputGuard& OutputGuard::Output(const std::string& flag, const std::filesystem::path& file,
                                 bool creates_parent) {
  if (!file.empty()) outputs_.push_back({flag, file, false, creates_parent});
  return *this;
}

OutputGuard& OutputGuard::OutputFolder(const std::string& flag, const std::filesystem::path& dir,
                                       const std::vector<std::string>& files) {
  if (dir.empty()) return *this;
  outputs_.push_back({flag, dir, true, true});
  for (const auto& f : files) outputs_.push_back({flag, dir / f, false, true});
  return *this;
}

void OutputGuard::Check() const {
  for (size_t i = 0; i < outputs_.size(); ++i) {
    const Out& o = outputs_[i];
    CheckOutputTarget(o.path, o.folder ? OutputKind::kFolder : OutputKind::kFile, o.flag);
    const auto parent = o.path.parent_path();
    std::error_code ec;
    if (!o.creates_parent && !parent.empty() && !std::filesystem::is_directory(parent, ec)) {
      throw Error("cannot write " + o.flag + " '" + o.path.string() + "': directory '" +
                  parent.string() + "' does not exist");
    }
    for (size_t j = 0; j < i; ++j) {
      if (SamePath(o.path, outputs_[j].path)) {
        throw Error(o.flag + " '" + o.path.string() + "' and " + outputs_[j].flag + " '" +
                    outputs_[j].path.string() + "' name the same path; give different outputs");
      }
    }
  }
}

void PrintJson(const nlohmann::json& j) { std::cout << j.dump(2) << "\n"; }

int RunAction(int argc, char** argv, const char* usage, const std::string& action,
              const std::function<int(int, char**)>& run) {
  if (argc < 2) {
    std::cerr << usage;
    return kExitUsage;
  }
  const std::string given = argv[1];
  if (given == "--help" || given == "-h") {
    std::cout << usage;
    return kExitOk;
  }
  if (given != action) {
    std::cerr << argv[0] << ": unknown action '" << given << "'\n" << usage;
    return kExitUsage;
  }
  std::string name = std::string(argv[0]) + " " + action;
  argv[1] = name.data();
  return run(argc - 1, argv + 1);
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
              (self.empty() ? std::string("<prefix>/share/srmpc/models/manifest.json")
                            : installed.string()) +
              " and " + shipped.string() + ")");
}

}  // namespace srmpc::cli
