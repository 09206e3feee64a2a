// The plant subcommands through the real binary: JSON keys and values against the library, and
// bad input giving a named error, a non-zero exit and no output file.
#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "srmpc/common/atomic_file.h"
#include "srmpc/common/csv.h"
#include "srmpc/esp_model/envelope.h"
#include "srmpc/esp_model/series.h"
#include "srmpc/esp_model/steady_state.h"

namespace srmpc {
namespace {

using test::RunSrmpc;

TEST(CliPlant, EverySubcommandHasHelp) {
  for (const char* cmd : {"steady", "inverse", "simulate", "envelope", "step-response"}) {
    const auto r = RunSrmpc({cmd, "--help"});
    EXPECT_EQ(r.exit_code, 0) << cmd;
    EXPECT_NE(r.out.find("usage: srmpc"), std::string::npos) << cmd;
  }
  const auto top = RunSrmpc({"--help"});
  EXPECT_EQ(top.exit_code, 0);
  EXPECT_NE(top.out.find("steady"), std::string::npos);
  // Grouped by pipeline stage, in order, every command under a stage (none left to "other").
  std::size_t at = 0;
  for (const char* stage : {"\nplant:\n", "\ndata:\n", "\nsymbolic regression:\n",
                            "\nmodels and selection:\n", "\ncontrol:\n", "\nresults:\n"}) {
    const std::size_t found = top.out.find(stage, at);
    ASSERT_NE(found, std::string::npos) << stage;
    at = found;
  }
  EXPECT_EQ(top.out.find("\nother:\n"), std::string::npos) << top.out;
  EXPECT_LT(top.out.find("  calibrate"), top.out.find("\ncontrol:\n"));
  EXPECT_GT(top.out.find("  codegen"), top.out.find("\ncontrol:\n"));
  EXPECT_EQ(RunSrmpc({"no-such-command"}).exit_code, 2);
  EXPECT_EQ(RunSrmpc({"steady", "--f", "50"}).exit_code, 2);  // --zc is required
}

TEST(CliPlant, SteadyJsonMatchesTheLibrary) {
  const auto r = RunSrmpc({"steady", "--f", "47.5", "--zc", "0.41", "--pm", "2e4", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const esp::Model model;
  const auto ss = esp::SolveSteadyState(model, {47.5, 0.41}, {2e4, esp::kNominalPr});
  for (const char* key : {"H_m", "qc_m3h", "p_in_Pa", "p_c_Pa", "h_m", "q_m_m3s", "zone"}) {
    ASSERT_TRUE(j.contains(key)) << key;
  }
  EXPECT_DOUBLE_EQ(j["H_m"].get<double>(), ss.y.H_m);
  EXPECT_DOUBLE_EQ(j["qc_m3h"].get<double>(), ss.y.qc_m3h);
  EXPECT_DOUBLE_EQ(j["p_c_Pa"].get<double>(), ss.y.p_c_Pa);
  EXPECT_DOUBLE_EQ(j["q_m_m3s"].get<double>(), ss.y.q_m_m3s);
  EXPECT_EQ(j["zone"].get<int>(), 2);
}

TEST(CliPlant, InverseJsonKeys) {
  const auto r = RunSrmpc({"inverse", "--H", "121.7", "--qc", "1.4", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["f_Hz"].get<double>(), 51.580, 1e-3);
  EXPECT_NEAR(j["zc"].get<double>(), 0.1303, 1e-4);
  EXPECT_EQ(j["zone"].get<int>(), 1);
  EXPECT_EQ(j["reachable"].get<bool>(), true);
  const auto low =
      nlohmann::json::parse(RunSrmpc({"inverse", "--H", "36.6", "--qc", "1.2", "--json"}).out);
  EXPECT_EQ(low["reachable"].get<bool>(), false);
  const auto bad = RunSrmpc({"inverse", "--H", "-1", "--qc", "1.2"});
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("set-point"), std::string::npos);
}

TEST(CliPlant, EnvelopeJson) {
  const auto r = RunSrmpc({"envelope", "--tight", "--f", "45", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["k_dt"].get<double>(), 73.88552, 1e-5);
  EXPECT_NEAR(j["k_ut"].get<double>(), 7.209065, 1e-6);
  EXPECT_EQ(j["H_max_m"].get<double>(), 115.0);
  EXPECT_EQ(j["iso_frequency"].size(), 3u);
  const auto& iso = j["iso_frequency"][2];
  EXPECT_EQ(iso["f_Hz"].get<double>(), 45.0);
  EXPECT_NEAR(iso["q_min_m3h"].get<double>(), 1.5 * 45 / 60, 1e-12);
  const esp::Model model;
  const esp::Envelope env(model, esp::EnvelopeSpec::Tight());
  for (const auto& p : iso["points"]) {
    EXPECT_NEAR(p["H_m"].get<double>(), env.IsoFrequencyHead(45, p["qc_m3h"].get<double>()), 1e-9);
  }
  const auto std_env = nlohmann::json::parse(RunSrmpc({"envelope", "--json"}).out);
  EXPECT_TRUE(std_env["H_max_m"].is_null());
  EXPECT_EQ(std_env["corners"].size(), 4u);
}

TEST(CliPlant, SimulateMatchesTheLibrary) {
  test::TempDir dir;
  WriteFileAtomically(dir / "in.csv",
                      "t_s,f_Hz,zc,pm_Pa\n0,40,0.3,13394\n30,41,0.3,13394\n60,41,0.33,20000\n"
                      "90,42,0.33,20000\n");
  const auto r = RunSrmpc(
      {"simulate", "--inputs", (dir / "in.csv").string(), "--out", (dir / "out.csv").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const CsvTable t = ReadCsv(dir / "out.csv");
  EXPECT_EQ(t.columns, (std::vector<std::string>{"t_s", "f_Hz", "zc", "pm_Pa", "pr_Pa", "H_m",
                                                 "qc_m3h", "p_in_Pa", "p_c_Pa", "h_m", "q_m_m3s"}));
  const esp::Model model;
  const auto lib = esp::SimulateSeries(model, esp::SimulatorOptions(),
                                       {{0, {40, 0.3}, {13394, esp::kNominalPr}},
                                        {30, {41, 0.3}, {13394, esp::kNominalPr}},
                                        {60, {41, 0.33}, {20000, esp::kNominalPr}},
                                        {90, {42, 0.33}, {20000, esp::kNominalPr}}});
  ASSERT_EQ(t.rows.size(), lib.rows.size());
  for (size_t k = 0; k < t.rows.size(); ++k) {
    EXPECT_EQ(t.rows[k][5], lib.rows[k].y.H_m);  // shortest round-trip text: exact
    EXPECT_EQ(t.rows[k][6], lib.rows[k].y.qc_m3h);
    EXPECT_EQ(t.rows[k][4], esp::kNominalPr);
  }
  // --x0 starts elsewhere
  const auto r2 = RunSrmpc({"simulate", "--inputs", (dir / "in.csv").string(), "--out",
                            (dir / "out2.csv").string(), "--x0", "14,2.7e5,4e-4"});
  ASSERT_EQ(r2.exit_code, 0) << r2.err;
  EXPECT_EQ(ReadCsv(dir / "out2.csv").rows[0][9], 14.0);
}

struct BadInput {
  std::string name;
  std::string csv;       // empty: the input file does not exist
  std::string expected;  // part of the error message
};

void PrintTo(const BadInput& c, std::ostream* os) { *os << c.name; }

class CliSimulateBadInput : public ::testing::TestWithParam<BadInput> {};

TEST_P(CliSimulateBadInput, NamedErrorNonZeroExitNoOutput) {
  const BadInput& c = GetParam();
  test::TempDir dir;
  if (!c.csv.empty()) WriteFileAtomically(dir / "in.csv", c.csv);
  const auto r = RunSrmpc(
      {"simulate", "--inputs", (dir / "in.csv").string(), "--out", (dir / "out.csv").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(c.expected), std::string::npos) << r.err;
  const auto files = test::ListDir(dir.path());
  EXPECT_EQ(files, c.csv.empty() ? std::vector<std::string>{} : std::vector<std::string>{"in.csv"});
}

INSTANTIATE_TEST_SUITE_P(
    Cases, CliSimulateBadInput,
    ::testing::Values(
        BadInput{"missing_column", "t_s,f_Hz\n0,40\n", "missing column 'zc'"},
        BadInput{"nan", "t_s,f_Hz,zc\n0,40,0.3\n30,nan,0.3\n", "in.csv:3: column 'f_Hz'"},
        BadInput{"zero_f", "t_s,f_Hz,zc\n0,40,0.3\n30,0,0.3\n", "in.csv:3: frequency f = 0"},
        BadInput{"zc_above_one", "t_s,f_Hz,zc\n0,40,1.5\n", "in.csv:2: choke opening Zc = 1.5"},
        BadInput{"time_backwards", "t_s,f_Hz,zc\n0,40,0.3\n0,40,0.3\n", "in.csv:3: t_s"},
        BadInput{"ragged", "t_s,f_Hz,zc\n0,40\n", "in.csv:2: expected 3 fields"},
        BadInput{"unreadable", "", "cannot read"}),
    [](const auto& info) { return info.param.name; });

TEST(CliPlant, UnwritableOutputIsReported) {
  test::TempDir dir;
  WriteFileAtomically(dir / "in.csv", "t_s,f_Hz,zc\n0,40,0.3\n30,40,0.3\n");
  const auto r = RunSrmpc({"simulate", "--inputs", (dir / "in.csv").string(), "--out",
                           (dir / "missing" / "out.csv").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("does not exist"), std::string::npos) << r.err;
}

TEST(CliPlant, StepResponseWritesItsCsv) {
  test::TempDir dir;
  const auto r = RunSrmpc({"step-response", "--samples", "12", "--out", (dir / "s.csv").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const CsvTable t = ReadCsv(dir / "s.csv");
  EXPECT_EQ(t.rows.size(), 36u);  // three experiments of 12 samples
  EXPECT_NE(r.out.find("frequency step"), std::string::npos);
}

}  // namespace
}  // namespace srmpc
