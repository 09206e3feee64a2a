// srmpc scenario through the real binary: the run files and their keys, and bad input.
#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include "common/test_util.h"
#include "srmpc/common/atomic_file.h"

namespace srmpc {
namespace {

using test::RunSrmpc;

TEST(CliScenario, ShortMechanisticRunWritesItsFiles) {
  test::TempDir dir;
  WriteFileAtomically(dir / "short.json",
                      R"({"samples": 14, "setpoints": [{"k": 0, "H_m": 38.0, "qc_m3h": 1.2},
                                                       {"k": 2, "H_m": 40.0, "qc_m3h": 1.35}]})");
  const auto r = RunSrmpc({"scenario", "--id", "1", "--controller", "NMPC_MM", "--config",
                           (dir / "short.json").string(), "--out", (dir / "run").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto summary = nlohmann::json::parse(test::ReadFile(dir / "run" / "summary.json"));
  EXPECT_EQ(summary["scenario"], "1");
  EXPECT_EQ(summary["controller"], "NMPC_MM");
  EXPECT_EQ(summary["solver"], "sqp");
  EXPECT_EQ(summary["samples"], 14);
  EXPECT_EQ(summary["segments"].size(), 2u);
  EXPECT_EQ(summary["violation_samples"], 0);
  // samples.csv: a header and one row per sample (the status column is text)
  const std::string csv = test::ReadFile(dir / "run" / "samples.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 15);
  const std::string header = csv.substr(0, csv.find('\n'));
  for (const char* col : {"k", "H_sp_m", "f_cmd_Hz", "f_applied_Hz", "H_m", "qc_m3h", "H_nominal_m",
                          "H_lower_m", "H_upper_m", "margin_m", "solve_time_ms", "sqp_iterations",
                          "qp_iterations", "status", "fallback"}) {
    EXPECT_NE(("," + header + ",").find(std::string(",") + col + ","), std::string::npos) << col;
  }
  // the scenario as run is recorded and loads back as a config
  const auto again =
      RunSrmpc({"scenario", "--id", "2", "--controller", "NMPC_MM", "--config",
                (dir / "run" / "scenario.json").string(), "--out", (dir / "run2").string()});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(nlohmann::json::parse(test::ReadFile(dir / "run2" / "summary.json"))["samples"], 14);
}

TEST(CliScenario, BadInputIsNamed) {
  test::TempDir dir;
  auto r =
      RunSrmpc({"scenario", "--id", "7", "--controller", "NMPC_MM", "--out", (dir / "x").string()});
  EXPECT_EQ(r.exit_code, 2);  // an unknown choice of a flag: a usage error
  EXPECT_NE(r.err.find("--id: unknown value '7'"), std::string::npos) << r.err;
  r = RunSrmpc({"scenario", "--id", "2", "--controller", "PID", "--out", (dir / "x").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--controller"), std::string::npos) << r.err;
  WriteFileAtomically(dir / "bad.json", R"({"tuning": {"Nc": 9}})");
  r = RunSrmpc({"scenario", "--id", "2", "--controller", "NMPC_MM", "--config",
                (dir / "bad.json").string(), "--out", (dir / "x").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("tuning.Nc"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "x"));
}

}  // namespace
}  // namespace srmpc
