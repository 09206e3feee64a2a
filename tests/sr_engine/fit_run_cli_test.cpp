// `srmpc fit` as a long-running process: stop signals (SIGINT, SIGTERM, SIGHUP) end a long run
// soon and keep its front; checkpoints know the data and options of their run (--resume with
// other ones is refused, naming what differs).
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <thread>

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "srmpc/common/json_io.h"
#include "srmpc/sr_engine/pareto.h"

extern char** environ;

namespace srmpc::sr {
namespace {

using test::RunSrmpc;
using Clock = std::chrono::steady_clock;

// The target is about 1 s on an idle machine; one iteration of the runs below takes minutes, so
// a bound of a few times that still tells "stopped at the signal" from "ran on". The margin is
// for a machine with five jobs per core (3 s was exceeded there) and for sanitizer builds, which
// run several times slower.
// The promise itself is checked on the time the program reports from the signal to its outputs
// (measured inside the process, so a slow start of the test's wait loop cannot count), with the
// sanitizers' slowdown allowed for.
#ifdef SRMPC_SR_SMALL_BUDGET
constexpr double kStopBoundSeconds = 30;
constexpr double kPromisedStopSeconds = 10;
#else
constexpr double kStopBoundSeconds = 12;
constexpr double kPromisedStopSeconds = 1;
#endif

// "stopped 0.146 s after the signal" from stderr; -1 when absent.
double ReportedStopSeconds(const std::string& err) {
  const std::string key = "s after the signal";
  const std::size_t end = err.find(key);
  if (end == std::string::npos || end < 2) return -1;
  const std::size_t start = err.rfind("stopped ", end);
  if (start == std::string::npos) return -1;
  return std::stod(err.substr(start + 8, end - start - 8));
}

// y = 2.5 x0^2 - x1 + 0.7, with an unused column.
void WriteLawCsv(const std::filesystem::path& p, int rows, double shift = 0) {
  std::ofstream out(p);
  out.precision(17);
  out << "x0,x1,x2,y\n";
  for (int i = 0; i < rows; ++i) {
    const double a = std::sin(0.37 * i + shift) * 2, b = std::cos(0.11 * i) * 1.5,
                 c = std::sin(0.05 * i);
    out << a << "," << b << "," << c << "," << 2.5 * a * a - b + 0.7 << "\n";
  }
}

// Starts `srmpc args...` with stdout and stderr to files in `dir`; returns its pid.
pid_t Spawn(const std::vector<std::string>& args, const test::TempDir& dir) {
  std::vector<std::string> all = {test::SrmpcBinary().string()};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, (dir / "stdout.txt").c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, STDERR_FILENO, (dir / "stderr.txt").c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0 ? pid : -1;
}

// Waits up to `seconds` for `pid`; returns its exit status, or -1 (and kills it) when it did not
// end in time.
int WaitFor(pid_t pid, double seconds, double* took) {
  const auto t0 = Clock::now();
  while (true) {
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) {
      *took = std::chrono::duration<double>(Clock::now() - t0).count();
      return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    if (std::chrono::duration<double>(Clock::now() - t0).count() > seconds) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      *took = seconds;
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

// Waits (up to 20 s) until `pid` has a handler for `signal` (the SigCgt mask of
// /proc/<pid>/status), so that a loaded machine cannot make the test send the signal before the
// program is ready.
bool WaitUntilCatches(pid_t pid, int signal) {
  for (int i = 0; i < 2000; ++i) {
    std::ifstream in("/proc/" + std::to_string(pid) + "/status");
    std::string line;
    while (std::getline(in, line)) {
      if (line.rfind("SigCgt:", 0) == 0 &&
          ((std::stoull(line.substr(7), nullptr, 16) >> (signal - 1)) & 1))
        return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

// Runs a fit with `options`, waits until it handles `signal` and `running_for` seconds more,
// sends `signal` and checks that it ends with exit 128 + signal and a front written, reporting
// a stop within kPromisedStopSeconds (and within kStopBoundSeconds on the test's clock).
void ExpectStopsSoon(int signal, const std::string& options, double running_for,
                     bool resumable = true) {
  test::TempDir dir;
  WriteLawCsv(dir / "train.csv", 2000);
  std::ofstream(dir / "opts.json") << options;
  const pid_t pid = Spawn({"fit", "--train", (dir / "train.csv").string(), "--target", "y",
                           "--options", (dir / "opts.json").string(), "--seed", "3", "--threads",
                           "2", "--out", (dir / "front.json").string(), "--quiet"},
                          dir);
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(WaitUntilCatches(pid, signal)) << test::ReadFile(dir / "stderr.txt");
  std::this_thread::sleep_for(std::chrono::duration<double>(running_for));
  ASSERT_EQ(kill(pid, signal), 0);
  double took = 0;
  const int code = WaitFor(pid, kStopBoundSeconds, &took);
  const std::string err = test::ReadFile(dir / "stderr.txt");
  ASSERT_EQ(code, 128 + signal) << "signal " << signal << ": "
                                << (code < 0 ? "still running after the bound\n" : "") << err;
  EXPECT_LT(took, kStopBoundSeconds);
  EXPECT_NE(err.find("interrupted"), std::string::npos) << err;
  const double reported = ReportedStopSeconds(err);
  std::cerr << "signal " << signal << ": stopped " << reported << " s after the signal (test clock "
            << took << " s)\n";
  EXPECT_GE(reported, 0) << err;
  EXPECT_LT(reported, kPromisedStopSeconds) << err;
  const ParetoFront f = ReadFront(dir / "front.json");
  EXPECT_FALSE(f.members.empty());
  EXPECT_FALSE(test::ReadFile(dir / "front.csv").empty());
  // A run stopped after its first populations leaves a checkpoint; one stopped while creating
  // them has nothing to continue and leaves none.
  EXPECT_EQ(std::filesystem::exists(dir / "front.json.checkpoint.json"), resumable);
}

// One iteration of this run takes minutes (2 islands of 3000 members, 5000 cycles). Its state
// (6000 members, some 14 MB) is larger than an interrupted run saves
// (kMaxCheckpointNodesOnStop), so the stopped run writes its front but no checkpoint.
constexpr const char* kLongIteration =
    R"({"populations": 2, "population_size": 3000, "ncycles_per_iteration": 5000, "maxsize": 20})";

TEST(SrFitRun, SigtermStopsALongIterationAndKeepsTheFront) {
  ExpectStopsSoon(SIGTERM, kLongIteration, 1.5, /*resumable=*/false);
}
TEST(SrFitRun, SighupStopsALongIterationAndKeepsTheFront) {
  ExpectStopsSoon(SIGHUP, kLongIteration, 1.5, /*resumable=*/false);
}
TEST(SrFitRun, SigintStopsALongIterationAndKeepsTheFront) {
  ExpectStopsSoon(SIGINT, kLongIteration, 1.5, /*resumable=*/false);
}

// A small state is saved on a stop: the run can be resumed.
TEST(SrFitRun, SigtermKeepsTheCheckpointOfASmallRun) {
  ExpectStopsSoon(SIGTERM,
                  R"({"populations": 2, "population_size": 200, "ncycles_per_iteration": 100000,
                      "maxsize": 10})",
                  1.5, /*resumable=*/true);
}

TEST(SrFitRun, SigtermStopsTheCreationOfManyPopulations) {
  // Creating 100,000 populations of 30 members takes minutes: the signal arrives during it.
  ExpectStopsSoon(SIGTERM, R"({"populations": 100000, "population_size": 30, "maxsize": 20})", 2.0,
                  /*resumable=*/false);
}

TEST(SrFitRun, SigtermStopsOneIterationOfManyPopulationsWithinASecond) {
  // 3000 populations of 100: the first populations are made in about a second, then the signal
  // arrives inside the first iteration. The islands poll the stop between populations and
  // cycles; the 300 000 members are more than an interrupted run saves
  // (kMaxCheckpointNodesOnStop; SrCheckpoint.AStoppedRunSavesOnlyASmallState), so no checkpoint
  // is written.
  ExpectStopsSoon(SIGTERM, R"({"populations": 3000, "population_size": 100, "maxsize": 20})", 3.0,
                  /*resumable=*/false);
}

class SrFitResume : public ::testing::Test {
 protected:
  void SetUp() override {
    WriteLawCsv(dir_ / "train.csv", 200);
    WriteLawCsv(dir_ / "other.csv", 200, 0.5);
    std::ofstream(dir_ / "opts.json")
        << R"({"populations": 3, "population_size": 20, "ncycles_per_iteration": 20, "maxsize": 15})";
    const auto r =
        Fit("train.csv", {"--options", (dir_ / "opts.json").string(), "--niterations", "2"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    ASSERT_TRUE(std::filesystem::exists(Checkpoint()));
  }
  test::CommandResult Fit(const std::string& train, std::vector<std::string> extra) {
    std::vector<std::string> args = {"fit",
                                     "--train",
                                     (dir_ / train).string(),
                                     "--target",
                                     "y",
                                     "--seed",
                                     "2",
                                     "--threads",
                                     "1",
                                     "--out",
                                     (dir_ / "front.json").string(),
                                     "--quiet",
                                     "--checkpoint-interval",
                                     "0"};
    args.insert(args.end(), extra.begin(), extra.end());
    return RunSrmpc(args);
  }
  std::filesystem::path Checkpoint() const { return dir_ / "front.json.checkpoint.json"; }
  test::TempDir dir_;
};

TEST_F(SrFitResume, RecordsTheRunInTheCheckpoint) {
  const nlohmann::json j = ReadJsonFile(Checkpoint());
  ASSERT_TRUE(j.contains("run"));
  EXPECT_EQ(j["run"]["data_hash"].get<std::string>().size(), 16u);
  EXPECT_EQ(j["run"]["options_hash"].get<std::string>().size(), 16u);
}

TEST_F(SrFitResume, MoreIterationsOfTheSameRunAreAllowed) {
  const auto r = Fit("train.csv", {"--niterations", "3", "--resume"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadFront(dir_ / "front.json").search["iterations"], 3);
}

TEST_F(SrFitResume, OtherDataIsRefused) {
  const std::string before = test::ReadFile(Checkpoint());
  const auto r = Fit("other.csv", {"--niterations", "3", "--resume"});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("training data differs"), std::string::npos) << r.err;
  EXPECT_EQ(test::ReadFile(Checkpoint()), before);  // the checkpoint is left as it was
}

TEST_F(SrFitResume, OtherOptionsAreRefusedByName) {
  std::ofstream(dir_ / "more.json") << R"({"parsimony": 0.01, "topn": 5})";
  const auto r = Fit("train.csv", {"--options", (dir_ / "more.json").string(), "--resume"});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("parsimony (checkpoint 0.0, now 0.01)"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("topn (checkpoint 12, now 5)"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("niterations ("), std::string::npos) << r.err;  // not named as a difference
}

TEST_F(SrFitResume, CheckpointsWithoutARunRecordAreResumedUnchecked) {
  nlohmann::json j = ReadJsonFile(Checkpoint());
  j.erase("run");  // as written by earlier versions
  std::ofstream(Checkpoint()) << j.dump();
  const auto r = Fit("other.csv", {"--niterations", "3", "--resume"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("no record of its run"), std::string::npos) << r.err;
  EXPECT_TRUE(ReadJsonFile(Checkpoint()).contains("run"));  // rewritten with one
}

}  // namespace
}  // namespace srmpc::sr
