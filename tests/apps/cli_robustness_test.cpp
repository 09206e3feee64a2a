// srmpc robustness through the real program on the SHIPPED models: a 3-episode campaign writes
// its files; the same seed gives the same campaign with 1 and 2 threads; a campaign killed part
// way (episodes.csv cut to its first rows, with half a line; or stopped by the test-only
// --stop-after) and continued with --resume reports the same robustness.json. The only fields
// allowed to differ are the measured times: wall_time_s and the solve times.
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include "common/test_util.h"

namespace srmpc {
namespace {

using nlohmann::json;
using test::RunSrmpc;
namespace fs = std::filesystem;

const std::string kManifest = std::string(SRMPC_SOURCE_DIR) + "/models/manifest.json";

test::CommandResult Campaign(const fs::path& out, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = {
      "robustness",        "--episodes",  "3",         "--seed",   "11",      "--controllers",
      "NMPC_SRM,RNMPC_MZ", "--ensembles", "1;1,2,3,4", "--models", kManifest, "--out",
      out.string()};
  args.insert(args.end(), extra.begin(), extra.end());
  return RunSrmpc(args);
}

// robustness.json without the measured times.
json Untimed(const fs::path& dir) {
  json j = json::parse(test::ReadFile(dir / "robustness.json"));
  j.erase("wall_time_s");
  for (auto& [key, c] : j["per_controller"].items()) c.erase("solve_time_ms");
  return j;
}

// episodes.csv without the solve-time columns.
std::string UntimedCsv(const fs::path& dir) {
  std::istringstream in(test::ReadFile(dir / "episodes.csv"));
  std::string line, out;
  std::vector<int> drop;
  bool header = true;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ls(line);
    std::string item;
    while (std::getline(ls, item, ',')) f.push_back(item);
    if (header) {
      for (size_t i = 0; i < f.size(); ++i) {
        if (f[i].rfind("solve_", 0) == 0) drop.push_back(static_cast<int>(i));
      }
      header = false;
    }
    for (int i : drop) {
      if (i < static_cast<int>(f.size())) f[i] = "";
    }
    for (const auto& x : f) out += x + ",";
    out += "\n";
  }
  return out;
}

std::vector<std::string> Lines(const fs::path& p) {
  std::istringstream in(test::ReadFile(p));
  std::vector<std::string> v;
  std::string l;
  while (std::getline(in, l)) v.push_back(l);
  return v;
}

TEST(CliRobustness, ThreeEpisodeCampaignWritesItsFiles) {
  test::TempDir dir;
  const auto r = Campaign(dir / "c", {"--threads", "1"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f :
       {"episodes.csv", "robustness.json", "robustness.md", "campaign.json", "trajectories.csv"}) {
    EXPECT_TRUE(fs::exists(dir / "c" / f)) << f;
  }
  const auto rows = Lines(dir / "c" / "episodes.csv");
  ASSERT_EQ(rows.size(), 1u + 3 * 3);  // header + 3 episodes x (NMPC_SRM, MZ_1, MZ_1234)
  EXPECT_EQ(rows[1].rfind("0,NMPC_SRM,1,", 0), 0u) << rows[1];
  EXPECT_EQ(rows[2].rfind("0,RNMPC_MZ_1,1,", 0), 0u) << rows[2];
  EXPECT_EQ(rows[9].rfind("2,RNMPC_MZ_1234,1,", 0), 0u) << rows[9];
  const json j = json::parse(test::ReadFile(dir / "c" / "robustness.json"));
  EXPECT_EQ(j["episodes"], 3);
  EXPECT_EQ(j["controllers"], json({"NMPC_SRM", "RNMPC_MZ_1", "RNMPC_MZ_1234"}));
  for (const char* key : {"NMPC_SRM", "RNMPC_MZ_1", "RNMPC_MZ_1234"}) {
    const json& c = j["per_controller"][key];
    EXPECT_EQ(c["episodes"], 3) << key;
    EXPECT_EQ(c["unfinished"], 0) << key;
    for (const char* k : {"violation_episode_rate", "violation_episode_rate_ci95",
                          "violation_samples_per_1000", "worst_violation_m",
                          "min_margin_m_quantiles", "iae_mean", "solve_time_ms", "fallbacks"}) {
      EXPECT_TRUE(c.contains(k)) << key << " " << k;
    }
    const double rate = c["violation_episode_rate"];
    EXPECT_LE(c["violation_episode_rate_ci95"][0].get<double>(), rate);
    EXPECT_GE(c["violation_episode_rate_ci95"][1].get<double>(), rate);
    EXPECT_GT(c["solve_time_ms"]["mean"].get<double>(), 0.0);
  }
  ASSERT_EQ(j["paired"].size(), 3u);
  for (const auto& p : j["paired"]) {
    for (const char* k : {"a", "b", "only_a_violates", "only_b_violates", "mcnemar_p"}) {
      EXPECT_TRUE(p.contains(k)) << k;
    }
  }
  EXPECT_TRUE(j.contains("wall_time_s"));
  EXPECT_NE(test::ReadFile(dir / "c" / "robustness.md").find("| RNMPC_MZ_1234 |"),
            std::string::npos);
  // a second run into the same folder without --resume is refused
  const auto again = Campaign(dir / "c", {"--threads", "1"});
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_NE(again.err.find("--resume"), std::string::npos) << again.err;
  // --resume with another seed is refused
  auto args = std::vector<std::string>{"robustness",
                                       "--episodes",
                                       "3",
                                       "--seed",
                                       "12",
                                       "--controllers",
                                       "NMPC_SRM,RNMPC_MZ",
                                       "--ensembles",
                                       "1;1,2,3,4",
                                       "--models",
                                       kManifest,
                                       "--resume",
                                       "--out",
                                       (dir / "c").string()};
  const auto other = RunSrmpc(args);
  EXPECT_EQ(other.exit_code, 1);
  EXPECT_NE(other.err.find("seed"), std::string::npos) << other.err;
  // --resume of a finished campaign runs nothing and reports the same
  const json before = Untimed(dir / "c");
  const auto done = Campaign(dir / "c", {"--threads", "1", "--resume"});
  ASSERT_EQ(done.exit_code, 0) << done.err;
  EXPECT_NE(done.err.find("9 done, 0 to go"), std::string::npos) << done.err;
  EXPECT_EQ(Untimed(dir / "c"), before);
  // srmpc ensemble select on the campaign: one of its two ensembles, as JSON
  const auto sel = RunSrmpc({"ensemble", "select", "--campaign", (dir / "c").string(), "--json"});
  ASSERT_EQ(sel.exit_code, 0) << sel.err;
  const json choice = json::parse(sel.out);
  EXPECT_TRUE(choice["chosen"] == "RNMPC_MZ_1" || choice["chosen"] == "RNMPC_MZ_1234") << sel.out;
  EXPECT_EQ(choice["candidates"].size(), 2u);
  EXPECT_EQ(RunSrmpc({"ensemble", "pick", "--campaign", (dir / "c").string()}).exit_code, 2);
  EXPECT_EQ(RunSrmpc({"ensemble", "select", "--campaign", (dir / "nothing").string()}).exit_code,
            1);
  // bad flags (usage errors: exit 2)
  const auto bad =
      RunSrmpc({"robustness", "--episodes", "3", "--seed", "1", "--controllers", "RNMPC_MZ",
                "--ensembles", "1;5", "--models", kManifest, "--out", (dir / "bad").string()});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("'5' is not a zone"), std::string::npos) << bad.err;
  EXPECT_EQ(RunSrmpc({"robustness", "--seed", "1", "--out", (dir / "bad1").string()}).exit_code, 2);
  // --threads out of its range is a flag error (the limits every command shares).
  const auto threads = Campaign(dir / "bad2", {"--threads", "-1"});
  EXPECT_EQ(threads.exit_code, 2);
  EXPECT_NE(threads.err.find("--threads"), std::string::npos) << threads.err;
}

TEST(CliRobustness, SameSeedGivesTheSameCampaignForAnyThreadCount) {
  test::TempDir dir;
  const auto a = Campaign(dir / "t1", {"--threads", "1"});
  const auto b = Campaign(dir / "t2", {"--threads", "2"});
  ASSERT_EQ(a.exit_code, 0) << a.err;
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_EQ(Untimed(dir / "t1").dump(), Untimed(dir / "t2").dump());
  EXPECT_EQ(UntimedCsv(dir / "t1"), UntimedCsv(dir / "t2"));
  EXPECT_EQ(test::ReadFile(dir / "t1" / "trajectories.csv"),
            test::ReadFile(dir / "t2" / "trajectories.csv"));
}

TEST(CliRobustness, ResumeAfterAKillGivesTheSameReport) {
  test::TempDir dir;
  const auto full = Campaign(dir / "full", {"--threads", "1"});
  ASSERT_EQ(full.exit_code, 0) << full.err;
  const json expected = Untimed(dir / "full");

  // A kill simulated by cutting episodes.csv to its header, 4 rows and half of the 5th row.
  fs::create_directories(dir / "cut");
  fs::copy_file(dir / "full" / "campaign.json", dir / "cut" / "campaign.json");
  const auto rows = Lines(dir / "full" / "episodes.csv");
  {
    std::ofstream out(dir / "cut" / "episodes.csv", std::ios::binary);
    for (int i = 0; i < 5; ++i) out << rows[i] << "\n";
    out << rows[5].substr(0, rows[5].size() / 2);
  }
  const auto resumed = Campaign(dir / "cut", {"--threads", "2", "--resume"});
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_NE(resumed.err.find("4 done, 5 to go"), std::string::npos) << resumed.err;
  EXPECT_EQ(Untimed(dir / "cut").dump(), expected.dump());
  EXPECT_EQ(UntimedCsv(dir / "cut"), UntimedCsv(dir / "full"));
  // the trajectories of the resumed runs are there too (those of the kept rows were not kept:
  // the cut folder had none, so only the re-run ones appear)
  EXPECT_GT(Lines(dir / "cut" / "trajectories.csv").size(), 1u);

  // A run stopped by the test-only --stop-after (2 threads: rows in completion order), then
  // resumed.
  const auto stopped = Campaign(dir / "stop", {"--threads", "2", "--stop-after", "4"});
  ASSERT_EQ(stopped.exit_code, 0) << stopped.err;
  EXPECT_FALSE(fs::exists(dir / "stop" / "robustness.json"));
  EXPECT_GE(Lines(dir / "stop" / "episodes.csv").size(), 5u);
  const auto cont = Campaign(dir / "stop", {"--threads", "2", "--resume"});
  ASSERT_EQ(cont.exit_code, 0) << cont.err;
  EXPECT_EQ(Untimed(dir / "stop").dump(), expected.dump());
  EXPECT_EQ(UntimedCsv(dir / "stop"), UntimedCsv(dir / "full"));
  EXPECT_EQ(test::ReadFile(dir / "stop" / "trajectories.csv"),
            test::ReadFile(dir / "full" / "trajectories.csv"));
}

TEST(CliRobustness, ResumeRefusesAFolderOfTheOlderGenerator) {
  // campaign.json v1 (before srmpc::Rng) has no "rng": its episodes were drawn from other
  // streams, so continuing it with this version would mix two campaigns.
  test::TempDir dir;
  const auto full = Campaign(dir / "c", {"--threads", "1"});
  ASSERT_EQ(full.exit_code, 0) << full.err;
  json meta = json::parse(test::ReadFile(dir / "c" / "campaign.json"));
  ASSERT_TRUE(meta.contains("rng"));
  meta.erase("rng");
  meta["schema_version"] = 1;
  std::ofstream(dir / "c" / "campaign.json") << meta.dump(2);
  const std::string rows_before = test::ReadFile(dir / "c" / "episodes.csv");
  const auto resumed = Campaign(dir / "c", {"--threads", "1", "--resume"});
  EXPECT_EQ(resumed.exit_code, 1);
  EXPECT_NE(resumed.err.find("rng: nothing in the stored run"), std::string::npos) << resumed.err;
  EXPECT_EQ(test::ReadFile(dir / "c" / "episodes.csv"), rows_before);  // nothing lost
}

// A copy of the shipped models (the manifest and every front, same relative layout) in `dst`.
fs::path CopyModels(const fs::path& dst) {
  const fs::path src = fs::path(SRMPC_SOURCE_DIR) / "models";
  fs::create_directories(dst);
  fs::copy(src / "manifest.json", dst / "manifest.json");
  fs::copy(src / "manifest_selected.json", dst / "manifest_selected.json");
  fs::copy(src / "fronts", dst / "fronts", fs::copy_options::recursive);
  if (fs::exists(src / "candidates")) {
    fs::copy(src / "candidates", dst / "candidates", fs::copy_options::recursive);
  }
  return dst;
}

test::CommandResult ShortCampaign(const fs::path& out, const fs::path& manifest,
                                  const std::vector<std::string>& extra) {
  std::vector<std::string> args = {
      "robustness",      "--episodes", "3",         "--seed", "5",
      "--controllers",   "NMPC_SRM",   "--threads", "1",      "--models",
      manifest.string(), "--out",      out.string()};
  args.insert(args.end(), extra.begin(), extra.end());
  return RunSrmpc(args);
}

// The study's identity holds the models by content: the same manifest and fronts under another
// path continue the study; another manifest, or the same manifest with one front edited, is
// refused, naming what differs, and the folder is left as it was.
TEST(CliRobustness, ResumeRefusesOtherModelsNamingTheDifference) {
  test::TempDir dir;
  const fs::path models = CopyModels(dir / "models");
  const auto first = ShortCampaign(dir / "c", models / "manifest.json", {"--stop-after", "1"});
  ASSERT_EQ(first.exit_code, 0) << first.err;
  const json meta = json::parse(test::ReadFile(dir / "c" / "campaign.json"));
  ASSERT_TRUE(meta["models"].is_object()) << meta.dump();
  EXPECT_EQ(meta["models"]["manifest"].get<std::string>().rfind("fnv1a64:", 0), 0u);
  ASSERT_FALSE(meta["models"]["fronts"].empty());
  const std::string rows = test::ReadFile(dir / "c" / "episodes.csv");

  // Another manifest naming other fronts: refused, naming a front only one of them has.
  const auto other = ShortCampaign(dir / "c", models / "manifest_selected.json", {"--resume"});
  EXPECT_EQ(other.exit_code, 1) << other.err;
  EXPECT_NE(other.err.find("models.fronts.candidates/"), std::string::npos) << other.err;
  EXPECT_NE(other.err.find("nothing in the stored run"), std::string::npos) << other.err;
  EXPECT_EQ(test::ReadFile(dir / "c" / "episodes.csv"), rows);
  // Another manifest file with the same fronts (a copy with one more byte): refused, naming it.
  fs::copy(models / "manifest.json", models / "manifest_copy.json");
  std::ofstream(models / "manifest_copy.json", std::ios::app) << "\n";
  const auto copy = ShortCampaign(dir / "c", models / "manifest_copy.json", {"--resume"});
  EXPECT_EQ(copy.exit_code, 1) << copy.err;
  EXPECT_NE(copy.err.find("models.manifest: \"fnv1a64:"), std::string::npos) << copy.err;
  EXPECT_EQ(test::ReadFile(dir / "c" / "episodes.csv"), rows);

  // The same manifest with one of its fronts edited (one more byte): refused, naming the front.
  const std::string front = meta["models"]["fronts"].begin().key();
  const fs::path front_path = models / front;
  const std::string original = test::ReadFile(front_path);
  std::ofstream(front_path, std::ios::app) << "\n";
  const auto edited = ShortCampaign(dir / "c", models / "manifest.json", {"--resume"});
  EXPECT_EQ(edited.exit_code, 1) << edited.err;
  EXPECT_NE(edited.err.find("models.fronts." + front), std::string::npos) << edited.err;
  EXPECT_EQ(test::ReadFile(dir / "c" / "episodes.csv"), rows);

  // The same content under another path: the study continues.
  std::ofstream(front_path, std::ios::trunc) << original;
  const fs::path moved = dir / "moved";
  fs::rename(models, moved);
  const auto same =
      ShortCampaign(dir / "c", moved / "manifest.json", {"--resume", "--stop-after", "1"});
  EXPECT_EQ(same.exit_code, 0) << same.err;
  EXPECT_NE(same.err.find("1 done"), std::string::npos) << same.err;
}

// srmpc datagen --perturb: the data come from the perturbed plant; the identity perturbation
// reproduces the nominal campaign byte for byte; bad perturbations are refused by name.
TEST(CliRobustness, DatagenRecordsOnAPerturbedPlant) {
  test::TempDir dir;
  const auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  };
  const auto gen = [&](const std::string& out, const std::vector<std::string>& extra) {
    std::vector<std::string> args = {"datagen", "--campaign",        "zone1", "--samples",
                                     "200",     "--threads",         "1",     "--quiet",
                                     "--out",   (dir / out).string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return RunSrmpc(args);
  };
  ASSERT_EQ(gen("nominal", {}).exit_code, 0);
  const auto id = gen("identity", {"--perturb", write("id.json", "{}")});
  ASSERT_EQ(id.exit_code, 0) << id.err;
  EXPECT_EQ(test::ReadFile(dir / "identity" / "zone1" / "campaign.csv"),
            test::ReadFile(dir / "nominal" / "zone1" / "campaign.csv"));
  const auto worn = gen(
      "worn", {"--perturb", write("worn.json", R"({"wear": 0.9, "mu_scale": 2, "dpm_Pa": 2e4})")});
  ASSERT_EQ(worn.exit_code, 0) << worn.err;
  EXPECT_NE(test::ReadFile(dir / "worn" / "zone1" / "campaign.csv"),
            test::ReadFile(dir / "nominal" / "zone1" / "campaign.csv"));
  const json p = json::parse(test::ReadFile(dir / "worn" / "perturbation.json"));
  EXPECT_EQ(p["parameters"]["wear"], 0.9);
  EXPECT_DOUBLE_EQ(p["parameters"]["mu"].get<double>(), 0.024);
  EXPECT_DOUBLE_EQ(p["nominal_pm_Pa"].get<double>(), 1.3394e4 + 2e4);
  const json c = json::parse(test::ReadFile(dir / "worn" / "zone1" / "campaign.json"));
  EXPECT_NE(c.dump().find("33394"), std::string::npos);  // the shifted manifold pressure
  const auto bad = gen("bad", {"--perturb", write("bad.json", R"({"wear": 1.5})")});
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("perturbation.wear"), std::string::npos) << bad.err;
  const auto unknown = gen("bad2", {"--perturb", write("bad2.json", R"({"wearr": 0.9})")});
  EXPECT_EQ(unknown.exit_code, 1);
  EXPECT_NE(unknown.err.find("unknown key 'wearr'"), std::string::npos) << unknown.err;
  const auto text = gen("bad3", {"--perturb", write("bad3.json", R"({"wear": "0.9"})")});
  EXPECT_EQ(text.exit_code, 1);
  EXPECT_NE(text.err.find("bad3.json: wear: must be a number"), std::string::npos) << text.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "bad3")) << "nothing is written for a bad file";
}

}  // namespace
}  // namespace srmpc
