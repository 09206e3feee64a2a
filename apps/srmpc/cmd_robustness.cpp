// srmpc robustness — a robustness campaign (docs/robustness.md): N episodes on perturbed plants,
// run by every controller with its nominal models, in parallel over (episode, controller) with
// oneTBB; rows appended to DIR/episodes.csv as they finish, so that --resume continues a killed
// campaign; the aggregates in DIR/robustness.json and DIR/robustness.md.
#include <unistd.h>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>

#include <tbb/task_arena.h>

#include "command.h"
#include "srmpc/common/atomic_file.h"
#include "srmpc/common/error.h"
#include "srmpc/common/format.h"
#include "srmpc/common/json_io.h"
#include "srmpc/common/parallel.h"
#include "srmpc/common/random.h"
#include "srmpc/mpi/mpi.h"
#include "srmpc/narx/manifest.h"
#include "srmpc/rnmpc/robustness.h"
#include "srmpc/rnmpc/study_folder.h"

namespace srmpc::cli {
namespace {

namespace po = boost::program_options;
namespace fs = std::filesystem;
namespace esp = srmpc::esp;
using namespace srmpc::rnmpc;

constexpr const char* kTrajectoryHeader = "episode,controller,k,H_m,qc_m3h,margin_m,f_Hz,zc";

// The lines of a file; a last line without its newline (a write cut by a kill) is dropped and
// reported through *cut.
std::vector<std::string> ReadLines(const fs::path& path, bool* cut) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot read " + path.string());
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  std::vector<std::string> lines;
  size_t start = 0;
  *cut = false;
  while (start < text.size()) {
    const size_t nl = text.find('\n', start);
    if (nl == std::string::npos) {
      *cut = true;
      break;
    }
    lines.push_back(text.substr(start, nl - start));
    start = nl + 1;
  }
  return lines;
}

std::string Key(int episode, const std::string& controller) {
  return std::to_string(episode) + "," + controller;
}

// One finished run: its trajectory block (possibly empty) and its episodes.csv line.
struct TaskOutput {
  std::string block, line;
};

// TaskOutput as one string and back (shipped from the ranks to rank 0 with --mpi).
std::string Pack(const TaskOutput& o) {
  return std::to_string(o.block.size()) + "\n" + o.block + o.line;
}
TaskOutput Unpack(const std::string& s) {
  const size_t nl = s.find('\n');
  const size_t n = std::stoull(s.substr(0, nl));
  return {s.substr(nl + 1, n), s.substr(nl + 1 + n)};
}

// The runs still to do, as "episode controller-index" pairs (rank 0's list, sent to the others).
std::string TodoToText(const std::vector<std::pair<int, size_t>>& todo) {
  std::string t;
  for (const auto& [e, c] : todo) t += std::to_string(e) + " " + std::to_string(c) + "\n";
  return t;
}
std::vector<std::pair<int, size_t>> TodoFromText(const std::string& text) {
  std::vector<std::pair<int, size_t>> todo;
  std::istringstream in(text);
  int e = 0;
  size_t c = 0;
  while (in >> e >> c) todo.emplace_back(e, c);
  return todo;
}

// campaign.json: what the rows of a campaign folder mean (--resume refuses a folder whose
// campaign.json differs in any of these).
nlohmann::json CampaignJson(const CampaignInfo& info) {
  return {{"schema", "srmpc.robustness_campaign"},
          {"schema_version", rnmpc::kRobustnessSchemaVersion},
          {"seed", info.seed},
          {"rng", kRngName},
          {"controllers", info.controllers},
          {"config", CampaignConfigToJson(info.config)}};
}

// Writes campaign.json and the kept rows of episodes.csv (and trajectories.csv) into `out`:
// none on a fresh campaign, on --resume the complete rows of the folder's earlier run (and
// their trajectories). Returns the finished runs' keys (Key(episode, controller)).
std::set<std::string> PrepareCampaignFolder(const fs::path& out, const nlohmann::json& campaign,
                                            bool resume, bool trajectories) {
  const fs::path campaign_path = out / "campaign.json";
  const fs::path csv_path = out / "episodes.csv";
  const fs::path traj_path = out / "trajectories.csv";
  std::set<std::string> done;
  std::vector<std::string> kept_rows, kept_traj;
  if (resume) {
    if (!fs::exists(campaign_path) || !fs::exists(csv_path)) {
      throw Error("--resume: " + out.string() + " holds no campaign (campaign.json, episodes.csv)");
    }
    CheckStudyResume(ReadStudyIdentity(campaign_path), campaign, campaign_path.string());
    bool cut = false;
    const std::vector<std::string> lines = ReadLines(csv_path, &cut);
    if (lines.empty() || lines.front() != EpisodeCsvHeader()) {
      throw Error(csv_path.string() + ": not an episodes.csv of this version (header differs)");
    }
    for (size_t i = 1; i < lines.size(); ++i) {
      if (lines[i].empty()) continue;
      const EpisodeRow r =
          ParseEpisodeRow(lines[i], csv_path.string() + " line " + std::to_string(i + 1));
      if (done.insert(Key(r.episode, r.controller)).second) kept_rows.push_back(lines[i]);
    }
    if (trajectories && fs::exists(traj_path)) {
      const std::vector<std::string> tl = ReadLines(traj_path, &cut);
      for (size_t i = 1; i < tl.size(); ++i) {
        const size_t c1 = tl[i].find(','), c2 = tl[i].find(',', c1 + 1);
        if (c1 == std::string::npos || c2 == std::string::npos) continue;
        if (done.count(tl[i].substr(0, c2))) kept_traj.push_back(tl[i]);
      }
    }
  } else if (fs::exists(csv_path)) {
    throw Error(csv_path.string() + " exists: continue it with --resume, or use another --out");
  }
  WriteJsonFile(campaign_path, campaign);
  {
    std::string text = EpisodeCsvHeader() + "\n";
    for (const auto& l : kept_rows) text += l + "\n";
    WriteFileAtomically(csv_path, text);
    if (trajectories) {
      std::string t = std::string(kTrajectoryHeader) + "\n";
      for (const auto& l : kept_traj) t += l + "\n";
      WriteFileAtomically(traj_path, t);
    }
  }
  return done;
}

// All rows are in: sorts episodes.csv (and trajectories.csv) into (episode, controller) order
// and returns the rows read back from the file, so that a resumed campaign reports exactly what
// an uninterrupted one does.
std::vector<EpisodeRow> SortCampaignFiles(const fs::path& out,
                                          const std::vector<std::string>& controllers,
                                          bool trajectories) {
  const fs::path csv_path = out / "episodes.csv";
  const fs::path traj_path = out / "trajectories.csv";
  std::map<std::string, int> order;
  for (size_t i = 0; i < controllers.size(); ++i) order[controllers[i]] = static_cast<int>(i);
  bool cut = false;
  const std::vector<std::string> lines = ReadLines(csv_path, &cut);
  std::vector<std::pair<EpisodeRow, std::string>> rows;
  for (size_t i = 1; i < lines.size(); ++i) {
    if (lines[i].empty()) continue;
    rows.emplace_back(
        ParseEpisodeRow(lines[i], csv_path.string() + " line " + std::to_string(i + 1)), lines[i]);
  }
  std::stable_sort(rows.begin(), rows.end(), [&](const auto& a, const auto& b) {
    if (a.first.episode != b.first.episode) return a.first.episode < b.first.episode;
    return order[a.first.controller] < order[b.first.controller];
  });
  {
    std::string text = EpisodeCsvHeader() + "\n";
    for (const auto& r : rows) text += r.second + "\n";
    WriteFileAtomically(csv_path, text);
  }
  if (trajectories) {
    const std::vector<std::string> tl = ReadLines(traj_path, &cut);
    std::map<std::pair<int, int>, std::string> blocks;
    for (size_t i = 1; i < tl.size(); ++i) {
      const size_t c1 = tl[i].find(','), c2 = tl[i].find(',', c1 + 1);
      if (c1 == std::string::npos || c2 == std::string::npos) continue;
      const int e = std::stoi(tl[i].substr(0, c1));
      const auto it = order.find(tl[i].substr(c1 + 1, c2 - c1 - 1));
      if (it == order.end()) continue;
      blocks[{e, it->second}] += tl[i] + "\n";
    }
    std::string t = std::string(kTrajectoryHeader) + "\n";
    for (const auto& [k, b] : blocks) t += b;
    WriteFileAtomically(traj_path, t);
  }
  std::vector<EpisodeRow> parsed;
  for (auto& r : rows) parsed.push_back(std::move(r.first));
  return parsed;
}

// The campaign's one-line result per controller on stdout.
void PrintCampaignSummary(const nlohmann::json& report, const CampaignInfo& info,
                          const fs::path& json_path) {
  std::printf("robustness: %d episodes, seed %llu, wall time %.1f s -> %s\n", info.episodes,
              static_cast<unsigned long long>(info.seed), report["wall_time_s"].get<double>(),
              json_path.c_str());
  for (const auto& key : info.controllers) {
    const auto& c = report["per_controller"][key];
    std::printf(
        "  %-14s violating episodes %d/%d (%.3f, 95%% CI [%.3f, %.3f]), worst %.3f m, "
        "min margin p5 %.2f m, solve %.3f ms mean, unfinished %d\n",
        key.c_str(), c["violation_episodes"].get<int>(), c["episodes"].get<int>(),
        c["violation_episode_rate"].get<double>(),
        c["violation_episode_rate_ci95"][0].get<double>(),
        c["violation_episode_rate_ci95"][1].get<double>(), c["worst_violation_m"].get<double>(),
        c["min_margin_m_quantiles"]["p5"].get<double>(), c["solve_time_ms"]["mean"].get<double>(),
        c["unfinished"].get<int>());
  }
}

int Robustness(int argc, char** argv) {
  po::options_description flags("flags");
  flags.add_options()("episodes", po::value<int>()->required(), "number of episodes N (>= 1)")(
      "seed", po::value<std::uint64_t>()->required(), "campaign seed: fixes every episode")(
      "controllers", po::value<std::string>()->default_value("NMPC_MM,NMPC_SRM,RNMPC_SZ,RNMPC_MZ"),
      "controllers, comma-separated (NMPC_MM costs 5-17 s per episode: leave it out of big "
      "campaigns)")("ensembles", po::value<std::string>()->default_value("1,2,3,4"),
                    "RNMPC_MZ constraint ensembles, ';'-separated, e.g. \"1;1,2;1,2,3;1,2,3,4\"")(
      "config", po::value<std::string>(), "campaign JSON overriding the draw ranges")(
      "threads", po::value<int>()->default_value(0), "worker threads (0: all cores)")(
      "resume", po::bool_switch(), "continue the campaign in --out: skip the finished rows")(
      "models", po::value<std::string>(),
      "models manifest (default: models/manifest.json here, else in the source tree)")(
      "no-trajectories", po::bool_switch(), "do not write DIR/trajectories.csv")(
      "stop-after", po::value<int>(),
      "test only: stop (as if killed) after this many runs have finished, without a report")(
      "mpi", po::bool_switch(),
      "distribute the runs over the ranks of mpirun/srun; rank 0 writes the files (docs/mpi.md)")(
      "out", po::value<std::string>()->required(), "campaign folder");
  po::variables_map vm;
  int code = kExitOk;
  if (!ParseFlags(argv[0],
                  "--episodes N --seed S [--controllers NMPC_MM,NMPC_SRM,RNMPC_SZ,RNMPC_MZ] "
                  "[--ensembles \"1;1,2;1,2,3;1,2,3,4\"] [--config campaign.json] [--threads T] "
                  "[--resume] [--models manifest.json] [--no-trajectories] --out DIR",
                  flags, argc, argv, &vm, &code)) {
    return code;
  }
  std::optional<mpi::MpiSession> session;
  const int exit_code = RunGuarded(argv[0], [&] {
    if (vm["mpi"].as<bool>()) session.emplace();
    const bool root = !session || session->root();  // the rank that reads and writes the folder
    const auto t_start = std::chrono::steady_clock::now();
    const int episodes = vm["episodes"].as<int>();
    if (episodes < 1) throw Error("--episodes must be >= 1");
    const std::uint64_t seed = vm["seed"].as<std::uint64_t>();
    const int threads = vm["threads"].as<int>();
    if (threads < 0) throw Error("--threads must be >= 0");
    const bool resume = vm["resume"].as<bool>();
    const bool trajectories = !vm["no-trajectories"].as<bool>();
    const int stop_after = vm.count("stop-after") ? vm["stop-after"].as<int>() : -1;
    const fs::path out = vm["out"].as<std::string>();
    std::vector<CampaignController> controllers;
    try {
      controllers = ParseCampaignControllers(vm["controllers"].as<std::string>(),
                                             vm["ensembles"].as<std::string>());
    } catch (const Error& e) {
      UsageError(e.what());  // an unknown controller or a bad ensemble list: exit 2
    }
    const CampaignConfig config =
        LoadCampaignConfig(vm.count("config") ? vm["config"].as<std::string>() : "");

    CampaignInfo info;
    info.seed = seed;
    info.episodes = episodes;
    for (const auto& c : controllers) info.controllers.push_back(c.key);
    info.config = config;
    std::optional<narx::ModelsManifest> manifest;
    nlohmann::json models_identity;  // null: no controller uses models
    bool needs_models = false;
    for (const auto& c : controllers) needs_models |= NeedsModels(c.config.kind);
    if (needs_models) {
      const fs::path m = FindManifest(vm.count("models") ? vm["models"].as<std::string>() : "");
      manifest = narx::ReadManifest(m);
      info.models = m.string();
      models_identity = narx::ManifestIdentity(*manifest, m);
    }

    struct Task {
      int episode;
      size_t controller;
    };
    std::vector<Task> todo;
    // The campaign folder (rank 0 only): campaign.json fixes what the rows mean.
    const fs::path csv_path = out / "episodes.csv";
    const fs::path traj_path = out / "trajectories.csv";
    if (root) {
      fs::create_directories(out);
      nlohmann::json campaign = CampaignJson(info);
      campaign["models"] = models_identity;  // rnmpc/study_folder.h: part of the identity
      const std::set<std::string> done = PrepareCampaignFolder(out, campaign, resume, trajectories);
      for (int e = 0; e < episodes; ++e) {
        for (size_t c = 0; c < controllers.size(); ++c) {
          if (!done.count(Key(e, controllers[c].key))) todo.push_back({e, c});
        }
      }
    }
    if (session) {  // every rank runs its share of rank 0's list
      std::vector<std::pair<int, size_t>> pairs;
      for (const Task& t : todo) pairs.emplace_back(t.episode, t.controller);
      std::string text = TodoToText(pairs);
      session->Broadcast(&text);
      todo.clear();
      for (const auto& [e, c] : TodoFromText(text)) todo.push_back({e, c});
    }
    const size_t total = static_cast<size_t>(episodes) * controllers.size();
    if (root) {
      std::fprintf(
          stderr, "robustness: %zu runs (%d episodes x %zu controllers), %zu done, %zu to go%s\n",
          total, episodes, controllers.size(), total - todo.size(), todo.size(),
          session ? (" over " + std::to_string(session->size()) + " MPI ranks").c_str() : "");
    }

    std::FILE* csv = root ? std::fopen(csv_path.c_str(), "ab") : nullptr;
    if (root && !csv) throw Error("cannot append to " + csv_path.string());
    std::FILE* traj = root && trajectories ? std::fopen(traj_path.c_str(), "ab") : nullptr;
    if (root && trajectories && !traj) {
      std::fclose(csv);
      throw Error("cannot append to " + traj_path.string());
    }
    std::mutex io;
    std::atomic<int> finished{0};
    std::atomic<bool> stop{false};
    bool write_failed = false;
    const bool tty = ::isatty(STDERR_FILENO);
    auto last_print = std::chrono::steady_clock::now() - std::chrono::seconds(10);
    const esp::Model nominal;

    const auto compute_task = [&](const Task& t) {
      const CampaignController& ctrl = controllers[t.controller];
      std::vector<TrajectoryPoint> points;
      EpisodeRow row;
      try {
        const EpisodeDraw draw = DrawEpisode(config, nominal, seed, t.episode);
        row = RunEpisode(draw, nominal, ctrl, manifest ? &*manifest : nullptr,
                         trajectories ? &points : nullptr);
      } catch (const std::exception& e) {
        row = EpisodeRow();
        row.episode = t.episode;
        row.controller = ctrl.key;
        row.error = e.what();
        for (char& ch : row.error) {
          if (ch == ',' || ch == '\n' || ch == '\r') ch = ';';
        }
      }
      std::string block;
      if (trajectories) {
        // 9 significant digits: the trajectories are for plotting, not read back exactly.
        const auto d9 = [](double v) { return "," + FormatNumberDigits(v, 9); };
        for (const auto& p : points) {
          block += std::to_string(t.episode) + "," + ctrl.key + "," + std::to_string(p.k) +
                   d9(p.H_m) + d9(p.qc_m3h) + d9(p.margin_m) + d9(p.f_Hz) + d9(p.zc) + "\n";
        }
      }
      return TaskOutput{block, FormatEpisodeRow(row) + "\n"};
    };
    const auto write_output = [&](const Task& t, const TaskOutput& o) {
      const CampaignController& ctrl = controllers[t.controller];
      const std::string& block = o.block;
      const std::string& line = o.line;
      std::lock_guard<std::mutex> lock(io);
      // An interrupt waits until this episode's records are complete: --resume keeps them.
      const auto commit_lock = LockOutputCommit();
      if (stop.load()) return;
      // The trajectory first, then the row: a row in episodes.csv means its trajectory is
      // complete; --resume drops trajectories without a row.
      if (traj && (std::fwrite(block.data(), 1, block.size(), traj) != block.size() ||
                   std::fflush(traj) != 0)) {
        write_failed = true;
      }
      if (std::fwrite(line.data(), 1, line.size(), csv) != line.size() || std::fflush(csv) != 0) {
        write_failed = true;
      }
      const int n = ++finished;
      if (write_failed || (stop_after >= 0 && n >= stop_after)) stop = true;
      const auto now = std::chrono::steady_clock::now();
      if (now - last_print >= std::chrono::seconds(1) || n == static_cast<int>(todo.size())) {
        last_print = now;
        const double el = std::chrono::duration<double>(now - t_start).count();
        const double eta = el / n * (static_cast<double>(todo.size()) - n);
        std::fprintf(stderr,
                     "%srobustness: %zu/%zu runs, %.0f s elapsed, ETA %.0f s (episode %d %s)%s",
                     tty ? "\r" : "", total - todo.size() + n, total, el, eta, t.episode,
                     ctrl.key.c_str(), tty ? "   " : "\n");
      }
    };
    {
      std::optional<tbb::task_arena> arena;
      if (threads > 0) {
        arena.emplace(threads);
      } else {
        arena.emplace();
      }
      if (session) {
        // Rounds of two runs per thread and rank; rank 0 appends each round's rows in run order.
        const size_t per_rank = 2 * static_cast<size_t>(arena->max_concurrency());
        mpi::DistributedFor(
            *session, todo.size(), per_rank,
            [&](const std::vector<size_t>& mine, std::vector<std::string>* results) {
              arena->execute([&] {
                srmpc::ParallelFor(size_t{0}, mine.size(), [&](size_t k) {
                  (*results)[k] = Pack(compute_task(todo[mine[k]]));
                });
              });
            },
            [&](size_t i, const std::string& result) {
              write_output(todo[i], Unpack(result));
              return !stop.load();
            });
      } else {
        arena->execute([&] {
          srmpc::ParallelFor(size_t{0}, todo.size(), [&](size_t i) {
            if (!stop.load()) write_output(todo[i], compute_task(todo[i]));
          });
        });
      }
    }
    if (!root) return kExitOk;
    if (tty) std::fprintf(stderr, "\n");
    std::fclose(csv);
    if (traj) std::fclose(traj);
    if (write_failed) throw Error("writing " + csv_path.string() + " failed (disk full?)");
    if (stop_after >= 0 && finished.load() >= stop_after &&
        static_cast<size_t>(finished.load()) < todo.size()) {
      std::fprintf(stderr,
                   "robustness: stopped after %d runs (--stop-after); continue with --resume\n",
                   finished.load());
      return kExitOk;
    }

    std::vector<EpisodeRow> parsed = SortCampaignFiles(out, info.controllers, trajectories);
    nlohmann::json report = AggregateCampaign(info, std::move(parsed));
    report["wall_time_s"] =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    WriteJsonFile(out / "robustness.json", report);
    WriteFileAtomically(out / "robustness.md", CampaignMarkdown(report));

    PrintCampaignSummary(report, info, out / "robustness.json");
    return kExitOk;
  });
  if (session) session->Finish(exit_code);
  return exit_code;
}

}  // namespace

SRMPC_REGISTER_COMMAND("robustness", "robustness campaign on perturbed plants (docs/robustness.md)",
                       Robustness);

}  // namespace srmpc::cli
