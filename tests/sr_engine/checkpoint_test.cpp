#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "srmpc/common/error.h"
#include "srmpc/sr_engine/pareto.h"
#include "srmpc/sr_engine/search.h"

namespace srmpc::sr {
namespace {

Dataset Data() {
  std::vector<double> x0, x1, y;
  for (int i = 0; i < 200; ++i) {
    x0.push_back(std::sin(0.37 * i) * 2);
    x1.push_back(std::cos(0.11 * i));
    y.push_back(x0.back() * x0.back() - 0.7 * x1.back());
  }
  return MakeDataset({x0, x1}, y);
}

SearchOptions Opts(int niterations) {
  SearchOptions o;
  o.populations = 4;
  o.population_size = 20;
  o.ncycles_per_iteration = 20;
  o.niterations = niterations;
  o.seed = 9;
  return o;
}

std::string Dump(const SearchResult& r, const SearchOptions& o, const Dataset& d) {
  DatasetBundle b;
  b.train = d;
  nlohmann::json j = FrontToJson(MakeFront(r, o, b));
  j.erase("options");            // niterations differs between the runs compared below
  j["search"].erase("resumed");  // says which run continued (checked on its own)
  return j.dump();
}

TEST(SrCheckpoint, ResumeContinuesExactlyLikeAnUninterruptedRun) {
  const Dataset d = Data();
  test::TempDir dir;
  const std::string ck = (dir / "run.checkpoint.json").string();
  RunControl first;
  first.threads = 2;
  first.checkpoint_path = ck;
  first.checkpoint_interval_seconds = 0;  // at every synchronisation point
  const SearchResult part = RunSearch(d, Opts(3), first);
  EXPECT_EQ(part.summary.iterations, 3);
  EXPECT_EQ(test::ListDir(dir.path()),
            std::vector<std::string>{"run.checkpoint.json"});  // no temp left

  SearchOptions stored;
  const SearchState state = ReadCheckpoint(ck, &stored);
  EXPECT_EQ(state.iteration, 3);
  EXPECT_EQ(ToJson(stored), ToJson(Opts(3)));
  RunControl resume;
  resume.threads = 2;
  resume.resume = &state;
  const SearchResult resumed = RunSearch(d, Opts(6), resume);
  EXPECT_TRUE(resumed.summary.resumed);
  EXPECT_EQ(resumed.summary.iterations, 6);
  EXPECT_EQ(resumed.summary.status, SearchStatus::kCompleted);

  RunControl plain;
  plain.threads = 1;
  const SearchResult whole = RunSearch(d, Opts(6), plain);
  EXPECT_EQ(Dump(resumed, Opts(6), d), Dump(whole, Opts(6), d));
  EXPECT_EQ(resumed.summary.evaluations, whole.summary.evaluations);
}

// Runs one iteration on `d` writing its checkpoint to dir/c.json; returns that path.
std::string WriteOneIterationCheckpoint(const Dataset& d, const test::TempDir& dir) {
  const std::string ck = (dir / "c.json").string();
  RunControl c;
  c.checkpoint_path = ck;
  RunSearch(d, Opts(1), c);
  return ck;
}

TEST(SrCheckpoint, MismatchedResumeAndBadFilesAreErrors) {
  const Dataset d = Data();
  test::TempDir dir;
  const std::string ck = WriteOneIterationCheckpoint(d, dir);
  const SearchState state = ReadCheckpoint(ck, nullptr);
  SearchOptions more_pops = Opts(2);
  more_pops.populations = 5;
  RunControl r;
  r.resume = &state;
  EXPECT_THROW(RunSearch(d, more_pops, r), srmpc::Error);
  std::ofstream(dir / "junk.json") << R"({"schema": "srmpc.sr_checkpoint", "schema_version": 7})";
  try {
    ReadCheckpoint((dir / "junk.json").string(), nullptr);
    FAIL();
  } catch (const srmpc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("junk.json"), std::string::npos) << e.what();
  }
}

// Every field of a checkpoint is read through JsonReader: one ill-typed field fails naming the
// file and the field's path.
TEST(SrCheckpoint, IllTypedFieldsNameTheirPath) {
  const Dataset d = Data();
  test::TempDir dir;
  const std::string ck = WriteOneIterationCheckpoint(d, dir);
  const nlohmann::json good = nlohmann::json::parse(test::ReadFile(ck));
  const auto expect = [&](const std::function<void(nlohmann::json*)>& spoil,
                          const std::string& path) {
    nlohmann::json bad = good;
    spoil(&bad);
    const std::string file = (dir / "bad.json").string();
    std::ofstream(file) << bad.dump();
    const std::string m = test::ErrorMessage([&] { ReadCheckpoint(file, nullptr); });
    EXPECT_EQ(m.rfind(file + ": " + path + ": must", 0), 0u) << m;
  };
  expect([](nlohmann::json* j) { (*j)["state"]["islands"][1]["rng"][2] = -3; },
         "state.islands[1].rng[2]");
  expect([](nlohmann::json* j) { (*j)["state"]["islands"][0]["rng"].erase(0); },
         "state.islands[0].rng");
  expect([](nlohmann::json* j) { (*j)["state"]["islands"][0]["next_birth"] = "soon"; },
         "state.islands[0].next_birth");
  expect([](nlohmann::json* j) { (*j)["state"]["islands"][2]["members"][0]["birth"] = 1.5; },
         "state.islands[2].members[0].birth");
  expect([](nlohmann::json* j) { (*j)["state"]["hall_of_fame"] = "none"; }, "state.hall_of_fame");
  // Numbers without a meaning: the time already spent counts against the time-out on resume.
  expect([](nlohmann::json* j) { (*j)["state"]["elapsed_seconds"] = -5; }, "state.elapsed_seconds");
  expect([](nlohmann::json* j) { (*j)["state"]["elapsed_seconds"] = 1e30; },
         "state.elapsed_seconds");
  expect([](nlohmann::json* j) { (*j)["state"]["evaluations"] = -1; }, "state.evaluations");
  expect([](nlohmann::json* j) { (*j)["state"]["islands"][0]["next_birth"] = -7; },
         "state.islands[0].next_birth");
  // The largest valid elapsed time still loads.
  nlohmann::json edge = good;
  edge["state"]["elapsed_seconds"] = 1e9;
  std::ofstream(dir / "edge.json") << edge.dump();
  EXPECT_EQ(ReadCheckpoint((dir / "edge.json").string(), nullptr).elapsed_seconds, 1e9);
}

// A run stopped by RunControl::stop saves its state in the final checkpoint only when it holds
// at most kMaxCheckpointNodesOnStop nodes (writing more would take longer than a stop may);
// a larger one keeps the last periodic checkpoint and says so. The stop is requested from the
// progress report of the first synchronisation point, so the run is initialized and stopped at
// a known place.
TEST(SrCheckpoint, AStoppedRunSavesOnlyASmallState) {
  const Dataset d = Data();
  const auto stopped_run = [&](int populations, const std::string& ck) {
    SearchOptions o = Opts(1000);
    o.populations = populations;
    o.population_size = 100;
    o.ncycles_per_iteration = 1;
    std::atomic<bool> stop{false};
    RunControl c;
    c.threads = 2;
    c.checkpoint_path = ck;
    c.checkpoint_interval_seconds = 1e6;  // no periodic checkpoint
    c.progress_interval_seconds = 0;
    c.progress = [&](const ProgressInfo&) { stop = true; };
    c.stop = &stop;
    return RunSearch(d, o, c);
  };
  const auto nodes = [](const SearchState& st) {
    std::size_t n = 0;
    for (const Island& isl : st.islands) {
      for (const Member& m : isl.members) n += m.expr.nodes.size();
    }
    return n;
  };
  test::TempDir dir;
  // 3 x 100 members of at most maxsize nodes each: below the limit.
  const SearchResult a = stopped_run(3, (dir / "small.json").string());
  ASSERT_LE(nodes(a.state), kMaxCheckpointNodesOnStop);
  EXPECT_EQ(a.summary.status, SearchStatus::kInterrupted);
  EXPECT_TRUE(std::filesystem::exists(dir / "small.json"));
  EXPECT_EQ(a.summary.message, "interrupted");
  // One node per member at least: above the limit.
  const int many = static_cast<int>(kMaxCheckpointNodesOnStop / 100) + 1;
  const SearchResult b = stopped_run(many, (dir / "large.json").string());
  const std::size_t n = nodes(b.state);
  ASSERT_GT(n, kMaxCheckpointNodesOnStop);
  EXPECT_EQ(b.summary.status, SearchStatus::kInterrupted);
  EXPECT_FALSE(std::filesystem::exists(dir / "large.json"));
  EXPECT_NE(
      b.summary.message.find("the checkpoint was not rewritten (" + std::to_string(n) + " nodes"),
      std::string::npos)
      << b.summary.message;
  EXPECT_FALSE(b.front.empty());
}

}  // namespace
}  // namespace srmpc::sr
