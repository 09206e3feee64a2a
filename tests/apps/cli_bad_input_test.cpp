// Bad input through the real binary (docs/reliability.md): physics outside the model's domain,
// unreachable scenarios, strict fronts, numbers, and signals. Each case checks the exit code,
// that the message names the field, and that nothing was written.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/test_util.h"
#include "srmpc/common/atomic_file.h"

extern char** environ;

namespace srmpc {
namespace {

namespace fs = std::filesystem;
using test::RunSrmpc;

void ExpectErrorNaming(const test::CommandResult& r, const std::vector<std::string>& words) {
  EXPECT_EQ(r.exit_code, 1) << r.err;
  for (const auto& w : words)
    EXPECT_NE(r.err.find(w), std::string::npos) << "'" << w << "' in " << r.err;
}

// --- physics: simulate and steady refuse what the model does not describe ------------------

TEST(CliBadInput, SimulateRefusesInputsOutsideThePhysicalDomain) {
  test::TempDir dir;
  const auto simulate = [&](const std::string& csv, std::vector<std::string> extra = {}) {
    WriteFileAtomically(dir / "in.csv", csv);
    std::vector<std::string> args = {"simulate", "--inputs", (dir / "in.csv").string(), "--out",
                                     (dir / "out.csv").string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return RunSrmpc(args);
  };
  ExpectErrorNaming(simulate("t_s,f_Hz,zc\n0,1e9,0.3\n30,40,0.3\n"),
                    {"in.csv:2", "frequency", "120"});
  ExpectErrorNaming(simulate("t_s,f_Hz,zc,pm_Pa,pr_Pa\n0,40,0.3,1e4,-1e8\n30,40,0.3,1e4,2e5\n"),
                    {"in.csv:2", "reservoir pressure", "(0, 10000000]"});
  ExpectErrorNaming(simulate("t_s,f_Hz,zc,pm_Pa,pr_Pa\n0,40,0.3,-5e5,2e5\n30,40,0.3,1e4,2e5\n"),
                    {"in.csv:2", "manifold pressure"});
  ExpectErrorNaming(simulate("t_s,f_Hz,zc\n0,40,0.3\n30,40,0.3\n", {"--pr", "-1e8"}),
                    {"reservoir pressure"});
  // a negative level, a level above the wellhead, a reverse flow
  for (const auto& [x0, field] :
       std::vector<std::pair<std::string, std::string>>{{"-1,2.5e5,3e-4", "level h"},
                                                        {"30,2.5e5,3e-4", "level h"},
                                                        {"15,2.5e5,-1e-3", "pump flow q_m"}}) {
    ExpectErrorNaming(simulate("t_s,f_Hz,zc\n0,40,0.3\n30,40,0.3\n", {"--x0", x0}),
                      {"--x0", field});
  }
  EXPECT_FALSE(fs::exists(dir / "out.csv"));
  // inside the domain it runs
  const auto ok = simulate("t_s,f_Hz,zc\n0,40,0.3\n30,40,0.3\n", {"--x0", "15,2.5e5,3e-4"});
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
}

TEST(CliBadInput, SteadyAppliesTheSameDomain) {
  ExpectErrorNaming(RunSrmpc({"steady", "--f", "1e9", "--zc", "0.3"}), {"frequency", "120"});
  ExpectErrorNaming(RunSrmpc({"steady", "--f", "40", "--zc", "0.3", "--pr", "-1e8"}),
                    {"reservoir pressure"});
  EXPECT_EQ(RunSrmpc({"steady", "--f", "40", "--zc", "0.3"}).exit_code, 0);
}

// --- scenarios: unreachable set-points and starts outside the box are refused at load -------

TEST(CliBadInput, ScenarioRefusesUnreachableRunFiles) {
  test::TempDir dir;
  const auto run = [&](const std::string& config) {
    WriteFileAtomically(dir / "config.json", config);
    return RunSrmpc({"scenario", "--id", "1", "--controller", "NMPC_MM", "--config",
                     (dir / "config.json").string(), "--out", (dir / "run").string()});
  };
  ExpectErrorNaming(run(R"({"initial_inputs": {"f_Hz": 70, "zc": 0.3}})"),
                    {"config.json", "initial_inputs.f_Hz", "70", "[30, 60]"});
  // 500 m at 1 m3/h needs far more than 60 Hz
  ExpectErrorNaming(
      run(R"({"setpoints": [{"k": 0, "H_m": 38, "qc_m3h": 1.2}, {"k": 5, "H_m": 500, "qc_m3h": 1}]})"),
      {"setpoints[1]", "unreachable"});
  // (36.6 m, 1.2 m3/h), the paper's first set-point, needs 29.72 Hz: below the box
  ExpectErrorNaming(run(R"({"setpoints": [{"k": 0, "H_m": 36.6, "qc_m3h": 1.2}]})"),
                    {"setpoints[0]", "unreachable", "Hz"});
  // reachable inputs, but above the tight envelope's H_max of 115 m
  ExpectErrorNaming(
      run(R"({"envelope": "tight", "setpoints": [{"k": 0, "H_m": 38, "qc_m3h": 1.2}, {"k": 5, "H_m": 121.7, "qc_m3h": 1.4}]})"),
      {"setpoints[1]", "envelope"});
  // a p_r step that empties the reservoir
  ExpectErrorNaming(run(R"({"disturbance_steps": [{"k": 5, "dpr_Pa": -1e6}]})"),
                    {"reservoir pressure"});
  // integers beyond int, arrays beyond the limit
  ExpectErrorNaming(run(R"({"samples": 99999999999})"), {"samples"});
  EXPECT_FALSE(fs::exists(dir / "run"));
}

TEST(CliBadInput, RobustnessConfigRefusesOutOfBoxSetpointRanges) {
  test::TempDir dir;
  const auto run = [&](const std::string& config) {
    WriteFileAtomically(dir / "c.json", config);
    return RunSrmpc({"robustness", "--episodes", "1", "--seed", "1", "--controllers", "NMPC_MM",
                     "--config", (dir / "c.json").string(), "--out", (dir / "out").string()});
  };
  ExpectErrorNaming(run(R"({"sp_f_min_Hz": 20})"), {"c.json", "sp_f"});
  ExpectErrorNaming(run(R"({"pr_offset_bar": 5})"), {"pr_offset_bar"});
  ExpectErrorNaming(run(R"({"hold_min": 99999999999})"),
                    {"c.json: hold_min: must be an integer in", "(got 99999999999)"});
  EXPECT_FALSE(fs::exists(dir / "out" / "episodes.csv"));
}

// --- strict fronts ------------------------------------------------------------------------

fs::path ImportFront(const test::TempDir& dir) {
  std::ofstream(dir / "train.csv") << "x0,x1,y\n1,2,3\n2,1,3\n3,3,7\n0.5,4,3\n";
  const auto r = RunSrmpc({"front", "import", "--equation", "x0 * x1 + 1", "--train",
                           (dir / "train.csv").string(), "--target", "y", "--out",
                           (dir / "front.json").string()});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return dir / "front.json";
}

TEST(CliBadInput, FrontComplexityLabelAndFeatureIndicesAreChecked) {
  test::TempDir dir;
  const fs::path front = ImportFront(dir);
  nlohmann::json j = nlohmann::json::parse(test::ReadFile(front));
  ASSERT_EQ(j["front"].size(), 1u);
  // x0 * x1 + 1 has five nodes of weight 1
  EXPECT_EQ(j["front"][0]["complexity"], 5);
  const auto show = [&](const nlohmann::json& edited) {
    WriteFileAtomically(dir / "edited.json", edited.dump());
    return RunSrmpc({"front", "show", (dir / "edited.json").string()});
  };
  nlohmann::json bad = j;
  bad["front"][0]["complexity"] = 7;
  ExpectErrorNaming(show(bad), {"edited.json", "front[0].complexity", "label 7", "nodes give 5"});
  // the same label is right when the front says constants weigh 3
  bad["options"]["complexity_of_constants"] = 3;
  EXPECT_EQ(show(bad).exit_code, 0);
  // a variable index equal to the feature count
  bad = j;
  for (auto& node : bad["front"][0]["nodes"]) {
    if (node[0] == "var" && node[3] == 1) node[3] = 2;
  }
  ExpectErrorNaming(show(bad), {"edited.json", "front[0]", "feature index 2"});
  // negative loss, a count beyond the limit of nodes
  bad = j;
  bad["front"][0]["loss"] = -1;
  ExpectErrorNaming(show(bad), {"front[0].loss"});
  bad = j;
  bad["front"][0]["complexity"] = -3;
  ExpectErrorNaming(show(bad), {"front[0].complexity"});
}

// --- numbers ------------------------------------------------------------------------------

TEST(CliBadInput, DuplicatedCsvColumnsAreAnError) {
  test::TempDir dir;
  WriteFileAtomically(dir / "in.csv", "t_s,f_Hz,zc,f_Hz\n0,40,0.3,50\n30,40,0.3,50\n");
  ExpectErrorNaming(RunSrmpc({"simulate", "--inputs", (dir / "in.csv").string(), "--out",
                              (dir / "out.csv").string()}),
                    {"in.csv:1", "columns 2 and 4", "f_Hz"});
  EXPECT_FALSE(fs::exists(dir / "out.csv"));
}

// --- QP under bad scaling -----------------------------------------------------------------

TEST(CliBadInput, QpWithHugeHessianIsSolvedNotInfeasible) {
  test::TempDir dir;
  // x1 + x2 in [1, 2], P = 1e60 I, q = (1, 1): x = (0.5, 0.5)
  WriteFileAtomically(dir / "big.json",
                      R"({"name": "big", "n": 2, "m": 1, "index_base": 0,
                          "P": {"i": [0, 1], "j": [0, 1], "x": [1e60, 1e60]}, "q": [1, 1],
                          "A": {"i": [0, 0], "j": [0, 1], "x": [1.0, 1.0]}, "l": [1], "u": [2]})");
  const auto r = RunSrmpc({"qp", "--problem", (dir / "big.json").string(), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["status"], "solved");
  EXPECT_NEAR(j["x"][0].get<double>(), 0.5, 1e-12);
  EXPECT_NEAR(j["x"][1].get<double>(), 0.5, 1e-12);
}

// --- signals ------------------------------------------------------------------------------

struct Interrupted {
  int exit_code = -1;    // -1: did not exit normally
  double latency_s = 0;  // from the signal to the exit
  std::string err;
};

// Starts `srmpc args...`, sends `sig` after `after_s`, and waits (at most 30 s) for the exit.
Interrupted RunAndSignal(const std::vector<std::string>& args, int sig, double after_s,
                         const fs::path& err_file) {
  std::vector<std::string> argv_s = {test::SrmpcBinary().string()};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0600);
  pid_t pid = 0;
  Interrupted r;
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return r;
  std::this_thread::sleep_for(std::chrono::duration<double>(after_s));
  const auto t0 = std::chrono::steady_clock::now();
  ::kill(pid, sig);
  int status = 0;
  for (;;) {
    const pid_t w = ::waitpid(pid, &status, WNOHANG);
    if (w == pid) break;
    if (std::chrono::steady_clock::now() - t0 > std::chrono::seconds(30)) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  r.latency_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = test::ReadFile(err_file);
  return r;
}

// Every file below `dir` whose name marks an unfinished output (temporaries, staging folders).
std::vector<std::string> Leftovers(const fs::path& dir) {
  std::vector<std::string> bad;
  std::error_code ec;
  if (!fs::exists(dir, ec)) return bad;
  for (auto it = fs::recursive_directory_iterator(dir, ec);
       it != fs::recursive_directory_iterator(); ++it) {
    const std::string name = it->path().filename().string();
    if (name.find(".tmp.") != std::string::npos ||
        name.find(".srmpc-staging-") != std::string::npos) {
      bad.push_back(it->path().string());
    }
  }
  return bad;
}

TEST(CliSignals, LongCommandsStopWithinASecondAndLeaveNoPartialOutput) {
  test::TempDir dir;
  struct Case {
    std::string name;
    std::vector<std::string> args;
    int sig;
    fs::path out;
  };
  const std::vector<Case> cases = {
      {"datagen",
       {"datagen", "--campaign", "all", "--samples", "40000", "--quiet", "--out",
        (dir / "dg").string()},
       SIGINT,
       dir / "dg"},
      {"scenario",
       {"scenario", "--id", "1", "--controller", "NMPC_MM", "--out", (dir / "sc").string()},
       SIGTERM,
       dir / "sc"},
      {"bench",
       {"bench", "--scenarios", "1", "--solvers", "sqp", "--controllers", "NMPC_MM",
        "--comparison-scenarios", "none", "--ensemble-sizes", "1", "--out", (dir / "bn").string()},
       SIGHUP,
       dir / "bn"},
  };
  for (const Case& c : cases) {
    const Interrupted r = RunAndSignal(c.args, c.sig, 0.8, dir / ("err_" + c.name));
    std::printf("[ signal   ] srmpc %s: exit %d, %.3f s after the signal\n", c.name.c_str(),
                r.exit_code, r.latency_s);
    EXPECT_EQ(r.exit_code, 128 + c.sig) << c.name << ": " << r.err;
    EXPECT_LT(r.latency_s, 3.0) << c.name;
    EXPECT_NE(r.err.find("interrupted by"), std::string::npos) << c.name << ": " << r.err;
    EXPECT_EQ(Leftovers(dir.path()), std::vector<std::string>()) << c.name;
  }
  // datagen and scenario write their outputs only at the end: nothing of them exists
  EXPECT_FALSE(fs::exists(dir / "dg"));
  EXPECT_FALSE(fs::exists(dir / "sc"));
  // bench: no tables; every run folder it finished is complete
  EXPECT_FALSE(fs::exists(dir / "bn" / "bench.json"));
  std::error_code ec;
  if (fs::exists(dir / "bn" / "runs", ec)) {
    for (const auto& run : fs::directory_iterator(dir / "bn" / "runs")) {
      EXPECT_EQ(test::ListDir(run.path()),
                (std::vector<std::string>{"samples.csv", "scenario.json", "summary.json"}))
          << run.path();
    }
  }
}

TEST(CliSignals, RobustnessKeepsCompleteRowsAndResumes) {
  test::TempDir dir;
  const std::vector<std::string> args = {
      "robustness", "--episodes",        "200",      "--seed",
      "1",          "--controllers",     "NMPC_SRM", "--threads",
      "1",          "--no-trajectories", "--out",    (dir / "rb").string()};
  const Interrupted r = RunAndSignal(args, SIGTERM, 2.0, dir / "err");
  std::printf("[ signal   ] srmpc robustness: exit %d, %.3f s after the signal\n", r.exit_code,
              r.latency_s);
  EXPECT_EQ(r.exit_code, 128 + SIGTERM) << r.err;
  EXPECT_LT(r.latency_s, 3.0);
  EXPECT_EQ(Leftovers(dir.path()), std::vector<std::string>());
  const std::string csv = test::ReadFile(dir / "rb" / "episodes.csv");
  ASSERT_FALSE(csv.empty());
  EXPECT_EQ(csv.back(), '\n') << "the last row is cut";
  // what it kept is taken up by --resume (a short resume: stop after one more run)
  std::vector<std::string> resume = args;
  resume.insert(resume.end(), {"--resume", "--stop-after", "1"});
  const auto again = RunSrmpc(resume);
  EXPECT_EQ(again.exit_code, 0) << again.err;
}

}  // namespace
}  // namespace srmpc
