// `srmpc fit`: symbolic regression of one target column. Loads a dataset folder (--dataset) or
// CSV files (--train/--valid), runs srmpc::sr::RunSearch and writes the Pareto front as JSON
// plus a CSV hall-of-fame table. Progress goes to stderr (live on a terminal).
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <optional>
#include <sstream>

#include <glog/logging.h>

#include "command.h"
#include "fit_data.h"
#include "srmpc/common/atomic_file.h"
#include "srmpc/common/error.h"
#include "srmpc/common/format.h"
#include "srmpc/common/interrupt.h"
#include "srmpc/common/json_io.h"
#include "srmpc/mpi/mpi.h"
#include "srmpc/narx/dataset_io.h"
#include "srmpc/sr_engine/dataset.h"
#include "srmpc/sr_engine/pareto.h"
#include "srmpc/sr_engine/progress.h"
#include "srmpc/sr_engine/search.h"

namespace srmpc::cli {
namespace {

namespace po = boost::program_options;
namespace fs = std::filesystem;

std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};  // the first stop signal received
timespec g_signal_time{};      // when it arrived (CLOCK_MONOTONIC)
extern "C" void OnSignal(int signal) {
  int none = 0;
  // clock_gettime is async-signal-safe; the time is read by the main thread after the search.
  if (g_signal.compare_exchange_strong(none, signal))
    clock_gettime(CLOCK_MONOTONIC, &g_signal_time);
  g_stop.store(true);
}

// After a stop signal, with every output committed: prints how long the fit took from the
// signal, and ends the process with 128 + the signal (docs/cli.md). Without MPI it ends at once
// (std::_Exit): the search state may hold millions of members, whose destructors alone would
// take longer than the one second a stop may take. With MPI it returns the code, for Finish.
int InterruptedExit(const char* command, bool mpi) {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  const double seconds = static_cast<double>(now.tv_sec - g_signal_time.tv_sec) +
                         1e-9 * static_cast<double>(now.tv_nsec - g_signal_time.tv_nsec);
  const int signal = g_signal.load();
  std::cerr << command << ": interrupted by " << SignalName(signal) << ": stopped "
            << FormatNumberDigits(seconds, 3) << " s after the signal\n";
  if (!mpi) {
    std::cout.flush();
    std::cerr.flush();
    std::_Exit(128 + signal);
  }
  return 128 + signal;
}

// The search options: those of the checkpoint with --resume (its state into *resume_state),
// then --options, then the flags that override options, then --guesses-from.
sr::SearchOptions FitOptions(const po::variables_map& vm, const std::string& checkpoint,
                             sr::SearchState* resume_state) {
  sr::SearchOptions options;
  if (vm.count("resume")) {
    if (!fs::exists(checkpoint)) throw srmpc::Error(checkpoint + ": no checkpoint to resume");
    *resume_state = sr::ReadCheckpoint(checkpoint, &options);
    if (!resume_state->run) {
      std::cerr << "srmpc fit: note: " << checkpoint
                << " has no record of its run (written by an earlier "
                << "version): the data and options are not checked against it\n";
    }
  }
  if (vm.count("options")) {
    const std::string path = vm["options"].as<std::string>();
    sr::MergeOptionsJson(ReadJsonFile(path), path, &options);
  }
  if (vm.count("seed")) options.seed = vm["seed"].as<unsigned long long>();
  if (vm.count("timeout")) options.timeout_in_seconds = vm["timeout"].as<double>();
  if (vm.count("niterations")) options.niterations = vm["niterations"].as<int>();
  if (vm.count("template")) options.template_expression = vm["template"].as<std::string>();
  if (vm.count("guesses-from") && !vm.count("resume")) {
    if (!options.guesses.is_array()) options.guesses = nlohmann::json::array();
    for (const std::string& path : vm["guesses-from"].as<std::vector<std::string>>()) {
      const sr::ParetoFront gf = sr::ReadFront(path);
      const bool same_template = !options.template_expression.empty() &&
                                 gf.template_expression == options.template_expression;
      if (!options.template_expression.empty() && !same_template) {
        throw srmpc::Error(path +
                           ": --guesses-from needs a front fitted with the same template ('" +
                           options.template_expression + "'), it has " +
                           (gf.template_expression.empty() ? std::string("none")
                                                           : "'" + gf.template_expression + "'"));
      }
      for (const sr::FrontMember& m : gf.members) {
        options.guesses.push_back(same_template && !m.parts.empty()
                                      ? sr::PartsToString(gf.Template(), m.parts)
                                      : sr::ToInfix(m.expr, gf.features));
      }
    }
  }
  std::string error;
  if (!options.IsValid(&error)) {
    throw srmpc::Error(
        "invalid options" +
        (vm.count("options") ? " in " + vm["options"].as<std::string>() : std::string()) + ": " +
        error);
  }
  return options;
}

// Rank 0's account of the island exchanges (the measured inputs of docs/mpi.md's scaling model).
void PrintExchangeStats(const mpi::MpiSession& session, const char* mode,
                        const mpi::ExchangeStats& st, double seconds) {
  const double n = st.exchanges > 0 ? static_cast<double>(st.exchanges) : 1.0;
  std::ostringstream line;
  line << "srmpc fit: mpi: " << session.size() << " ranks (" << mode << "), " << st.exchanges
       << " exchanges, "
       << "communication " << st.comm_seconds << " s (" << 1e3 * st.comm_seconds / n
       << " ms per exchange, " << static_cast<double>(st.bytes) / n / 1024.0
       << " KiB per exchange), waiting for other ranks " << st.wait_seconds
       << " s, encoding/decoding " << st.codec_seconds << " s (" << st.islands_decoded
       << " islands decoded), of " << seconds << " s\n";
  std::cerr << line.str();
}

int RunFit(int argc, char** argv) {
  po::options_description flags("srmpc fit flags");
  flags.add_options()("dataset", po::value<std::string>(),
                      "dataset folder with dataset.json (narx layout)")(
      "train", po::value<std::string>(), "training CSV (header row, numeric columns)")(
      "valid", po::value<std::string>(), "validation CSV (same columns as --train)")(
      "target", po::value<std::string>()->required(), "target column, e.g. H_t0 or y")(
      "features", po::value<std::string>(),
      "comma-separated feature columns (CSV form; default: all others)")(
      "options", po::value<std::string>(), "search options JSON (PySR option names)")(
      "seed", po::value<unsigned long long>(), "random seed (overrides options)")(
      "threads", po::value<int>()->default_value(0), "worker threads (0 = all cores)")(
      "timeout", po::value<double>(), "wall-clock limit in seconds (timeout_in_seconds)")(
      "niterations", po::value<int>(), "number of iterations (overrides options)")(
      "template", po::value<std::string>(),
      "template expression (option 'template'), e.g. \"H_t0 = H_t1 + G(f_t0, zc_t0) - G(f_t1, "
      "zc_t1)\"")(
      "guesses-from", po::value<std::vector<std::string>>(),
      "seed the populations with the members of this front (repeatable; adds to option 'guesses')")(
      "out", po::value<std::string>()->required(), "output Pareto-front JSON")(
      "csv", po::value<std::string>(),
      "output hall-of-fame CSV (default: <out without .json>.csv)")(
      "checkpoint", po::value<std::string>(), "checkpoint file (default: <out>.checkpoint.json)")(
      "checkpoint-interval", po::value<double>()->default_value(60.0),
      "seconds between checkpoints")("no-checkpoint", "write no checkpoint")(
      "resume", "continue the run saved in the checkpoint file")(
      "progress-interval", po::value<double>()->default_value(1.0),
      "seconds between progress reports")("mpi",
                                          "spread the populations over the ranks of mpirun/srun; "
                                          "rank 0 writes the outputs (docs/mpi.md)")(
      "mpi-mode", po::value<std::string>()->default_value("sync"),
      "with --mpi: sync (the front depends on seed and populations only) or async (no rank waits "
      "for another)")("quiet", "no progress output");
  po::variables_map vm;
  int exit_code = kExitOk;
  if (!ParseFlags(
          argv[0],
          "(--dataset DIR | --train A.csv [--valid B.csv]) --target T --out front.json [flags]",
          flags, argc, argv, &vm, &exit_code)) {
    return exit_code;
  }
  const std::string mode = vm["mpi-mode"].as<std::string>();
  if (mode != "sync" && mode != "async") {
    std::cerr << argv[0] << ": --mpi-mode must be sync or async, got '" << mode << "' (see "
              << argv[0] << " --help)\n";
    return kExitUsage;
  }
  std::optional<mpi::MpiSession> session;
  std::optional<mpi::SyncIslandExchange> sync_exchange;
  std::optional<mpi::AsyncIslandExchange> async_exchange;
  const int code = RunGuarded(argv[0], [&]() -> int {
    if (vm.count("mpi")) session.emplace();
    const bool root = !session || session->root();  // the rank that writes and prints
    CheckFitDataFlags(vm);
    const std::string out = vm["out"].as<std::string>();
    std::string csv = vm.count("csv") ? vm["csv"].as<std::string>() : out;
    if (!vm.count("csv")) {
      if (csv.size() > 5 && csv.compare(csv.size() - 5, 5, ".json") == 0)
        csv.resize(csv.size() - 5);
      csv += ".csv";
    }
    const std::string checkpoint =
        vm.count("no-checkpoint") ? ""
                                  : (vm.count("checkpoint") ? vm["checkpoint"].as<std::string>()
                                                            : out + ".checkpoint.json");
    if (vm.count("resume") && checkpoint.empty())
      UsageError("--resume needs a checkpoint file (not --no-checkpoint)");
    // Outputs never destroy an input (docs/reliability.md). The checkpoint is an output; with
    // --resume it is also read, and rewritten on purpose.
    OutputGuard guard;
    if (vm.count("dataset")) guard.InputDataset("--dataset", vm["dataset"].as<std::string>());
    if (vm.count("train")) guard.Input("--train", vm["train"].as<std::string>());
    if (vm.count("valid")) guard.Input("--valid", vm["valid"].as<std::string>());
    if (vm.count("options")) guard.Input("--options", vm["options"].as<std::string>());
    guard.Output("--out", out).Output("--csv", csv).Output("--checkpoint", checkpoint);
    guard.Check();

    sr::SearchState resume_state;
    const sr::SearchOptions options = FitOptions(vm, checkpoint, &resume_state);

    const std::string target = vm["target"].as<std::string>();
    sr::DatasetBundle data = LoadFitData(vm, target);
    if (options.loss_horizon > 1 && vm.count("dataset")) {
      // Free runs need consecutive rows: the narx module's chronological split keeps them.
      const fs::path meta = fs::path(vm["dataset"].as<std::string>()) / "dataset.json";
      narx::RequireChronologicalSplit(JsonReader(data.metadata["dataset_json"], meta.string()),
                                      "loss_horizon > 1 (free-run losses)");
    }

    sr::RunControl control;
    control.threads = vm["threads"].as<int>();
    control.checkpoint_path = root ? checkpoint : "";
    control.checkpoint_interval_seconds = vm["checkpoint-interval"].as<double>();
    control.resume = vm.count("resume") ? &resume_state : nullptr;
    control.progress_interval_seconds = vm["progress-interval"].as<double>();
    control.stop = &g_stop;
    sr::ProgressPrinter printer(std::cerr, ::isatty(STDERR_FILENO) == 1);
    if (!vm.count("quiet") && root)
      control.progress = [&](const sr::ProgressInfo& i) { printer(i); };
    if (session && mode == "sync")
      control.exchange = &sync_exchange.emplace(*session, data.train.features());
    if (session && mode == "async")
      control.exchange = &async_exchange.emplace(*session, data.train.features());
    // Ceres logs every early termination of a refit through glog; the outcome is already in
    // our summaries, and the lines would break the live display.
    FLAGS_minloglevel = google::GLOG_FATAL;
    std::signal(SIGINT, OnSignal);
    std::signal(SIGTERM, OnSignal);
    std::signal(SIGHUP, OnSignal);  // a closed terminal or session: stop and save like SIGINT

    const sr::SearchResult result = sr::RunSearch(data.train, options, control);
    if (!root) return g_signal.load() ? 128 + g_signal.load() : kExitOk;
    const sr::ParetoFront front = sr::MakeFront(result, options, data);
    const auto& s = result.summary;
    if (front.members.empty()) {
      if (g_signal.load()) {
        std::cerr << argv[0] << ": no member yet; nothing written\n";
        return InterruptedExit(argv[0], session.has_value());
      }
      throw srmpc::Error(
          std::string("the search ended with no member (") + sr::ToString(s.status) + ": " +
          s.message + ", " + std::to_string(s.iterations) + " iterations, " +
          std::to_string(s.evaluations) +
          " evaluations); nothing written. Give it more time (--timeout) or iterations");
    }
    // The front and its CSV table appear together or not at all.
    AtomicFileSet files;
    files.Add(out, sr::FrontToJson(front).dump(2) + "\n");
    files.Add(csv, sr::FrontCsv(front));
    files.Commit();
    std::cerr << "srmpc fit: " << sr::ToString(s.status) << " (" << s.message << "), "
              << s.iterations << " iterations, " << s.evaluations << " evaluations, " << s.seconds
              << " s, " << s.evaluations_per_second << " evals/s\n";
    if (sync_exchange) PrintExchangeStats(*session, "sync", sync_exchange->stats(), s.seconds);
    if (async_exchange) PrintExchangeStats(*session, "async", async_exchange->stats(), s.seconds);
    std::cout << sr::FrontTable(front, options.model_selection);
    std::cerr << "srmpc fit: wrote " << out << " and " << csv << "\n";
    return g_signal.load() ? InterruptedExit(argv[0], session.has_value()) : kExitOk;
  });
  sync_exchange.reset();  // before MPI ends
  async_exchange.reset();
  // An interrupted run ends normally on every rank (a non-zero code would make Finish abort the
  // job) and then exits with 128 + the signal like one process.
  const bool interrupted = g_signal.load() != 0 && code == 128 + g_signal.load();
  if (session) session->Finish(interrupted ? kExitOk : code);
  return code;
}

SRMPC_REGISTER_COMMAND("fit", "symbolic regression of one target (Pareto front JSON)", RunFit);

}  // namespace
}  // namespace srmpc::cli
