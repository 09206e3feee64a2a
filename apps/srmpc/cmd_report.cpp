// srmpc report — one self-contained report.html over every run folder under a directory.
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "command.h"
#include "srmpc/common/error.h"
#include "srmpc/results/report.h"

namespace srmpc::cli {
namespace {

namespace po = boost::program_options;
namespace fs = std::filesystem;

// The running program, for finding the plot script shipped beside it and for handing the
// script the same srmpc (its envelope curves) rather than whichever one is on PATH.
fs::path SelfExecutable(const char* argv0) {
  std::error_code ec;
  fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec || self.empty()) self = fs::absolute(argv0, ec);
  return self;
}

// The plot script: beside the executable (FindPlotScript), else in the source tree the program
// was built from (apps/CMakeLists.txt passes it), else none (the report says plots were skipped).
fs::path DefaultPlotScript(const fs::path& self) {
  fs::path found = results::FindPlotScript(self);
#ifdef SRMPC_SOURCE_DIR
  if (found.empty()) {
    const fs::path built_from = fs::path(SRMPC_SOURCE_DIR) / "scripts" / "plots" / "plot_run.py";
    std::error_code ec;
    if (fs::is_regular_file(built_from, ec)) found = built_from;
  }
#endif
  return found;
}

int Report(int argc, char** argv) {
  po::options_description flags("flags");
  flags.add_options()("runs", po::value<std::string>()->required(),
                      "folder searched (recursively) for run folders holding summary.json")(
      "out", po::value<std::string>(), "the HTML file to write (default RUNS/report.html)")(
      "title", po::value<std::string>()->default_value("srmpc run report"), "page title")(
      "no-plots", "tables only: do not run the plot script")(
      "plot-script", po::value<std::string>(),
      "scripts/plots/plot_run.py (default: from the executable's folder upwards, else the "
      "source tree it was built from)")(
      "python", po::value<std::string>(),
      "Python interpreter (default $SRMPC_PYTHON, else /usr/bin/python3, else python3)")(
      "plots-dir", po::value<std::string>(), "keep the PNG files and plots.json in this folder")(
      "json", "print the outcome as JSON");
  po::variables_map vm;
  int code = kExitOk;
  if (!ParseFlags(argv[0],
                  "--runs DIR [--out report.html] [--title T] [--no-plots] [--plot-script PY] "
                  "[--python PY] [--plots-dir DIR] [--json]",
                  flags, argc, argv, &vm, &code)) {
    return code;
  }
  return RunGuarded(argv[0], [&] {
    const fs::path runs = vm["runs"].as<std::string>();
    const fs::path out =
        vm.count("out") ? fs::path(vm["out"].as<std::string>()) : runs / "report.html";
    // The run files of every run folder are inputs: --out must not replace one
    // (docs/reliability.md).
    OutputGuard guard;
    for (const fs::path& dir : results::FindRunFolders(runs)) {
      for (const char* name : {"summary.json", "scenario.json", "samples.csv"}) {
        guard.Input("--runs", dir / name);
      }
    }
    if (vm.count("plot-script")) guard.Input("--plot-script", vm["plot-script"].as<std::string>());
    guard.Output("--out", out, /*creates_parent=*/true);
    if (vm.count("plots-dir")) guard.OutputFolder("--plots-dir", vm["plots-dir"].as<std::string>());
    guard.Check();
    const fs::path self = SelfExecutable(argv[0]);
    results::ReportOptions options;
    options.title = vm["title"].as<std::string>();
    options.plots = !vm.count("no-plots");
    options.plot_script = vm.count("plot-script") ? fs::path(vm["plot-script"].as<std::string>())
                                                  : DefaultPlotScript(self);
    options.python =
        results::ResolvePython(vm.count("python") ? vm["python"].as<std::string>() : "");
    options.srmpc_program = self;
    if (vm.count("plots-dir")) options.plots_dir = vm["plots-dir"].as<std::string>();
    const results::ReportSummary s = results::WriteReport(runs, out, options);
    if (s.status == results::ReportSummary::Status::kPlotsSkipped) {
      std::cerr << argv[0] << ": warning: " << s.message << "\n";
    }
    if (vm.count("json")) {
      PrintJson({{"status", results::ToString(s.status)},
                 {"message", s.message},
                 {"runs", s.runs},
                 {"figures", s.figures},
                 {"html", s.html.string()}});
    } else {
      std::printf("report: %d run(s), %d figure(s) -> %s\n", s.runs, s.figures,
                  s.html.string().c_str());
    }
    return kExitOk;
  });
}

}  // namespace

SRMPC_REGISTER_COMMAND("report", "write report.html comparing the run folders under a directory",
                       Report);

}  // namespace srmpc::cli
