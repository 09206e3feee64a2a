// End-to-end tests of `srmpc datagen` and `srmpc narx` through the built program.
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/test_util.h"

namespace {

using srmpc::test::ListDir;
using srmpc::test::ReadFile;
using srmpc::test::RunSrmpc;
using srmpc::test::TempDir;

int CountLines(const std::string& s) {
  return static_cast<int>(std::count(s.begin(), s.end(), '\n'));
}

TEST(NarxCli, DatagenAllIsByteIdenticalForOneAndTwoThreads) {
  TempDir dir;
  const auto a = dir / "a", b = dir / "b";
  const auto r1 = RunSrmpc({"datagen", "--campaign", "all", "--samples", "300", "--seed", "4",
                            "--out", a.string(), "--threads", "1", "--quiet"});
  ASSERT_EQ(r1.exit_code, 0) << r1.err;
  const auto r2 = RunSrmpc({"datagen", "--campaign", "all", "--samples", "300", "--seed", "4",
                            "--out", b.string(), "--threads", "2", "--quiet"});
  ASSERT_EQ(r2.exit_code, 0) << r2.err;
  EXPECT_EQ(ListDir(a), (std::vector<std::string>{"single", "zone1", "zone2", "zone3", "zone4"}));
  for (const auto& c : ListDir(a)) {
    EXPECT_EQ(ListDir(a / c), (std::vector<std::string>{"campaign.csv", "campaign.json"}));
    EXPECT_EQ(CountLines(ReadFile(a / c / "campaign.csv")), 301);
    EXPECT_EQ(ReadFile(a / c / "campaign.csv"), ReadFile(b / c / "campaign.csv")) << c;
    EXPECT_EQ(ReadFile(a / c / "campaign.json"), ReadFile(b / c / "campaign.json")) << c;
  }
  // A different seed gives different data.
  const auto r3 = RunSrmpc({"datagen", "--campaign", "zone1", "--samples", "300", "--seed", "5",
                            "--out", (dir / "c").string(), "--quiet"});
  ASSERT_EQ(r3.exit_code, 0) << r3.err;
  EXPECT_NE(ReadFile(dir / "c/zone1/campaign.csv"), ReadFile(a / "zone1/campaign.csv"));

  // narx over all five: one folder per campaign and output, identical for any thread count.
  const auto n1 = RunSrmpc(
      {"narx", "--campaign-dir", a.string(), "--out", (dir / "n1").string(), "--threads", "1"});
  ASSERT_EQ(n1.exit_code, 0) << n1.err;
  const auto n2 = RunSrmpc(
      {"narx", "--campaign-dir", a.string(), "--out", (dir / "n2").string(), "--threads", "2"});
  ASSERT_EQ(n2.exit_code, 0) << n2.err;
  for (const auto& c : ListDir(a)) {
    EXPECT_EQ(ListDir(dir / "n1" / c), (std::vector<std::string>{"H", "qc"}));
    for (const char* f : {"H/train.csv", "H/dataset.json", "qc/validation.csv", "qc/test.csv"}) {
      EXPECT_EQ(ReadFile(dir / "n1" / c / f), ReadFile(dir / "n2" / c / f)) << c << "/" << f;
    }
  }
  const auto meta = nlohmann::json::parse(ReadFile(dir / "n1/zone3/qc/dataset.json"));
  EXPECT_EQ(meta["target"], "qc_t0");
  EXPECT_EQ(meta["source"]["seed"], 4);
  EXPECT_EQ(meta["split"]["sizes"]["train"], 149);  // floor(298 / 2)
}

TEST(NarxCli, NarxOptionsReachTheDataset) {
  TempDir dir;
  ASSERT_EQ(RunSrmpc({"datagen", "--campaign", "zone2", "--samples", "200", "--out",
                      (dir / "dg").string(), "--noise", "--disturbances", "slow", "--quiet"})
                .exit_code,
            0);
  const auto r =
      RunSrmpc({"narx", "--campaign-dir", (dir / "dg").string(), "--ny", "2", "--nu", "2",
                "--scaling", "minmax", "--split", "stratified", "--out", (dir / "ds").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string train = ReadFile(dir / "ds/zone2/H/train.csv");
  EXPECT_EQ(train.substr(0, train.find('\n')), "H_t0,H_t1,H_t2,f_t0,f_t1,f_t2,zc_t0,zc_t1,zc_t2");
  const auto meta = nlohmann::json::parse(ReadFile(dir / "ds/zone2/H/dataset.json"));
  EXPECT_EQ(meta["scaler"]["method"], "minmax");
  EXPECT_EQ(meta["split"]["method"], "stratified");
  EXPECT_EQ(meta["lags"]["ny"], 2);
  EXPECT_EQ(meta["source"]["generator"]["noise"]["enabled"], true);
  EXPECT_EQ(meta["source"]["generator"]["disturbances"]["mode"], "slow");
}

TEST(NarxCli, FromCsvBuildsOneDatasetPerOutput) {
  TempDir dir;
  std::string csv = "time,u1,u2,y1_m,y2\n";
  for (int i = 0; i < 60; ++i) {
    csv += std::to_string(10 * i) + "," + std::to_string(i % 7) + "," + std::to_string(i % 5) +
           "," + std::to_string(0.5 * i) + "," + std::to_string(i * i) + "\n";
  }
  std::ofstream(dir / "plant.csv") << csv;
  const auto r =
      RunSrmpc({"narx", "--from-csv", (dir / "plant.csv").string(), "--inputs", "u1,u2",
                "--outputs", "y1_m,y2", "--time-column", "time", "--out", (dir / "ds").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ListDir(dir / "ds"), (std::vector<std::string>{"y1", "y2"}));
  const auto meta = nlohmann::json::parse(ReadFile(dir / "ds/y1/dataset.json"));
  EXPECT_EQ(meta["sample_time_s"], 10.0);
  EXPECT_EQ(meta["target"], "y1_t0");
  EXPECT_EQ(meta["source"]["kind"], "csv");
  EXPECT_EQ(meta["columns"][0]["unit"], "m");
}

TEST(NarxCli, LongRunsPrintProgressAndASummary) {
  TempDir dir;
  const auto r = RunSrmpc(
      {"datagen", "--campaign", "zone4", "--samples", "20000", "--out", (dir / "dg").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("srmpc datagen: 2000/20000 samples simulated"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("20000/20000 samples simulated"), std::string::npos) << r.err;
  const auto summary = nlohmann::json::parse(r.out);
  EXPECT_EQ(summary["campaigns"]["zone4"]["samples"], 20000);
  EXPECT_EQ(CountLines(ReadFile(dir / "dg/zone4/campaign.csv")), 20001);
}

struct BadCase {
  std::vector<std::string> args;
  std::string message;  // expected in stderr
};

TEST(NarxCli, BadInputIsAClearErrorWithNothingWritten) {
  TempDir dir;
  std::string good = "t_s,f_Hz,zc,H_m,qc_m3h\n";
  for (int i = 0; i < 20; ++i)
    good += std::to_string(30 * i) + ",40,0.3," + std::to_string(50 + i) + ",1.5\n";
  std::ofstream(dir / "good.csv") << good;
  std::string nan = good;
  nan.replace(nan.find("\n90,40,0.3,53"), 13, "\n90,40,0.3,nan");  // line 5
  std::ofstream(dir / "nan.csv") << nan;
  std::string gap = good;
  gap.replace(gap.find("\n90,"), 4, "\n95,");
  std::ofstream(dir / "gap.csv") << gap;
  std::ofstream(dir / "file") << "x";
  const std::string out = (dir / "out").string();
  const std::string csv = (dir / "good.csv").string();
  const std::vector<BadCase> cases = {
      {{"narx", "--from-csv", (dir / "nan.csv").string(), "--time-column", "t_s", "--out", out},
       "line 5"},
      {{"narx", "--from-csv", (dir / "gap.csv").string(), "--time-column", "t_s", "--out", out},
       "gaps (step too long) before line 5"},
      {{"narx", "--from-csv", csv, "--outputs", "H_m,p_c_Pa", "--out", out},
       "missing column 'p_c_Pa'"},
      {{"narx", "--from-csv", csv, "--ny", "30", "--out", out}, "longer than the series"},
      {{"narx", "--from-csv", csv, "--out", (dir / "file" / "out").string()},
       "cannot create output directory"},
      {{"narx", "--from-csv", csv, "--scaling", "robust", "--out", out}, "unknown scaling"},
      {{"narx", "--campaign-dir", (dir / "nothing").string(), "--out", out}, "does not exist"},
      {{"datagen", "--campaign", "zone1", "--hold-max", "0", "--out", out}, "hold"},
      {{"datagen", "--campaign", "zone1", "--box", "30,20,0.1,0.3", "--out", out},
       "f_min_Hz < f_max_Hz"},
      {{"datagen", "--campaign", "zone1", "--samples", "10", "--out",
        (dir / "file" / "x").string()},
       "cannot create output directory"},
  };
  for (const auto& c : cases) {
    const auto r = RunSrmpc(c.args);
    EXPECT_EQ(r.exit_code, 1) << c.args[0] << " " << c.args[1] << ": " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos)
        << "expected '" << c.message << "' in: " << r.err;
    EXPECT_NE(r.err.find("error"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(out)) << "output written for " << c.message;
  }
  EXPECT_EQ(ListDir(dir.path()),
            (std::vector<std::string>{"file", "gap.csv", "good.csv", "nan.csv"}));
  // Usage errors exit 2: a missing --out, exclusive flags, an unknown campaign.
  EXPECT_EQ(RunSrmpc({"narx", "--from-csv", csv}).exit_code, 2);
  EXPECT_EQ(RunSrmpc({"datagen", "--campaign", "zone1"}).exit_code, 2);
  const auto both =
      RunSrmpc({"narx", "--from-csv", csv, "--campaign-dir", dir.path().string(), "--out", out});
  EXPECT_EQ(both.exit_code, 2) << both.err;
  EXPECT_NE(both.err.find("exactly one"), std::string::npos) << both.err;
  const auto zone9 = RunSrmpc({"datagen", "--campaign", "zone9", "--out", out});
  EXPECT_EQ(zone9.exit_code, 2) << zone9.err;
  EXPECT_NE(zone9.err.find("--campaign: unknown value 'zone9'"), std::string::npos) << zone9.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
