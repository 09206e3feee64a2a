// The four controllers through the real program on the SHIPPED models (models/manifest.json):
// scenario 1 without noise ends every segment (set-point, bias and disturbance events) with an
// offset below 0.5 % of the set-point and no envelope violation; RNMPC_SZ and RNMPC_MZ (full zone
// ensemble) keep the plant inside the envelope in scenarios 1, 1n, 2, 3 and 3t in the paper's
// constraint form with no back-off; scenario 3t runs for every controller; bad manifests are
// reported by name.
#include <cmath>

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "srmpc/common/atomic_file.h"

namespace srmpc {
namespace {

using nlohmann::json;
using test::RunSrmpc;

const std::string kManifest = std::string(SRMPC_SOURCE_DIR) + "/models/manifest.json";

json RunScenario(const test::TempDir& dir, const std::string& id, const std::string& controller,
                 const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = {"scenario",     "--id",     id,
                                   "--controller", controller, "--models",
                                   kManifest,      "--out",    (dir / (id + controller)).string()};
  args.insert(args.end(), extra.begin(), extra.end());
  const auto r = RunSrmpc(args);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return json::parse(test::ReadFile(dir / (id + controller) / "summary.json"));
}

void ExpectOffsetFree(const json& s, double tolerance) {
  for (const auto& seg : s["segments"]) {
    for (int i = 0; i < 2; ++i) {
      const double r = seg["setpoint"][i], e = seg["final_offset"][i];
      EXPECT_LT(std::abs(e), tolerance * std::abs(r))
          << s["controller"] << " output " << i << " segment from k = " << seg["start_k"];
    }
  }
}

// The segments of each built-in scenario as docs/scenarios.md defines them: one per event
// (set-point, bias and disturbance steps), with the sample it starts at and the set-point
// (H [m], q_c [m3/h]) in force over it. SP1 = (38.0, 1.2), SP2 = (67.19, 2.27).
struct ExpectedSegment {
  int start_k;
  double H_m, qc_m3h;
};

std::vector<ExpectedSegment> SegmentsOf(const std::string& id) {
  if (id == "1" || id == "1n")
    return {{0, 38.0, 1.2},     {10, 67.19, 2.27},  {70, 67.19, 2.27},
            {130, 67.19, 2.27}, {190, 67.19, 2.27}, {250, 67.19, 2.27}};
  if (id == "2") return {{0, 38.0, 1.2}, {10, 49.4, 2.3}, {120, 108.0, 3.5}};
  if (id == "3") return {{0, 38.0, 1.2}, {10, 48.3, 2.3}, {80, 97.6, 3.3}, {160, 121.7, 1.4}};
  return {{0, 38.0, 1.2}, {10, 48.3, 2.3}, {80, 97.6, 3.3}, {160, 108.0, 2.0}};  // 3t
}

void ExpectSegmentsOf(const json& s, const std::string& id) {
  const std::vector<ExpectedSegment> expected = SegmentsOf(id);
  ASSERT_EQ(s["segments"].size(), expected.size()) << s["controller"] << " scenario " << id;
  for (size_t i = 0; i < expected.size(); ++i) {
    const json& seg = s["segments"][i];
    EXPECT_EQ(seg["start_k"], expected[i].start_k) << "scenario " << id << " segment " << i;
    EXPECT_NEAR(seg["setpoint"][0].get<double>(), expected[i].H_m, 1e-9) << id << " " << i;
    EXPECT_NEAR(seg["setpoint"][1].get<double>(), expected[i].qc_m3h, 1e-9) << id << " " << i;
  }
}

TEST(CliControllers, Scenario1EndsEverySegmentOffsetFree) {
  test::TempDir dir;
  for (const char* c : {"NMPC_SRM", "RNMPC_SZ", "RNMPC_MZ"}) {
    const json s = RunScenario(dir, "1", c);
    EXPECT_EQ(s["controller"], c);
    EXPECT_EQ(s["violation_samples"], 0) << c;
    EXPECT_EQ(s["fallbacks"], 0) << c;
    // Segments start at k = 0, 10 (set-point), 70, 130 (bias), 190, 250 (disturbances).
    ExpectSegmentsOf(s, "1");
    ExpectOffsetFree(s, 0.005);
  }
}

// The robust controllers in the paper's constraint form (each model's own prediction) with no
// envelope back-off: the defaults, recorded in summary.json. Zero plant violations is the bar.
TEST(CliControllers, RobustControllersRespectTheEnvelopeInEveryScenarioWithThePapersForm) {
  test::TempDir dir;
  for (const char* id : {"1", "1n", "2", "3", "3t"}) {
    for (const char* c : {"RNMPC_SZ", "RNMPC_MZ"}) {
      const json s = RunScenario(dir, id, c);
      EXPECT_EQ(s["constraint_correction"], "none") << c << " " << id;
      EXPECT_EQ(s["envelope_backoff_m"], 0.0) << c << " " << id;
      EXPECT_EQ(s["violation_samples"], 0)
          << c << " scenario " << id << ", worst " << s["worst_violation_m"];
      EXPECT_GE(s["min_margin_m"].get<double>(), 0.0) << c << " " << id;
      EXPECT_EQ(s["fallbacks"], 0) << c << " " << id;
      ExpectSegmentsOf(s, id);
      if (std::string(c) == "RNMPC_MZ") {
        EXPECT_EQ(s["ensemble"], json({1, 2, 3, 4}));
        // Its zone models reach every set-point without offset (noise-free scenarios).
        if (std::string(id) != "1n") ExpectOffsetFree(s, 0.005);
      }
    }
  }
}

// Scenario 3t runs for every controller and every RNMPC_MZ ensemble, and the recorded form and
// back-off are what the flags said. Scenario 2's margins rank as in the paper: RNMPC_MZ keeps at
// least the margin of the single-model controllers.
TEST(CliControllers, Scenario3tRunsForEveryControllerAndTheFormIsRecorded) {
  test::TempDir dir;
  for (const char* c : {"NMPC_MM", "NMPC_SRM", "RNMPC_SZ"}) {
    const json s = RunScenario(dir, "3t", c);
    EXPECT_EQ(s["scenario"], "3t");
    EXPECT_EQ(s["samples"], 260);
    ExpectSegmentsOf(s, "3t");
  }
  for (const char* e : {"1", "1,2", "1,2,3"}) {
    const json s = RunScenario(dir, "3t", "RNMPC_MZ", {"--ensemble", e});
    EXPECT_EQ(s["ensemble"].size(), std::string(e).size() / 2 + 1) << e;
    ExpectSegmentsOf(s, "3t");
  }
  const json own = RunScenario(dir, "2", "RNMPC_MZ",
                               {"--constraint-correction", "own", "--envelope-backoff", "0.2"});
  EXPECT_EQ(own["constraint_correction"], "own");
  EXPECT_EQ(own["envelope_backoff_m"], 0.2);
  const json scenario = json::parse(test::ReadFile(dir / "2RNMPC_MZ" / "scenario.json"));
  EXPECT_EQ(scenario["constraint_correction"], "own");
  EXPECT_EQ(scenario["envelope_backoff_m"], 0.2);
  // The default (paper's) form: RNMPC_MZ's margin is at least NMPC_MM's and NMPC_SRM's.
  test::TempDir dir2;
  const double mz = RunScenario(dir2, "2", "RNMPC_MZ")["min_margin_m"];
  const double mm = RunScenario(dir2, "2", "NMPC_MM")["min_margin_m"];
  const double srm = RunScenario(dir2, "2", "NMPC_SRM")["min_margin_m"];
  EXPECT_GE(mz, mm);
  EXPECT_GE(mz, srm);
  // A bad form or back-off is a flag error naming the flag.
  for (const auto& bad : std::vector<std::vector<std::string>>{{"--constraint-correction", "both"},
                                                               {"--envelope-backoff=-1"}}) {
    std::vector<std::string> args = {
        "scenario", "--id", "2", "--controller", "NMPC_MM", "--out", (dir / "bad").string()};
    args.insert(args.end(), bad.begin(), bad.end());
    const auto r = RunSrmpc(args);
    EXPECT_EQ(r.exit_code, 2) << bad[0];
    EXPECT_NE(r.err.find(bad[0].substr(0, bad[0].find('='))), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "bad" / "summary.json"));
  }
}

TEST(CliControllers, BadModelsAreNamed) {
  test::TempDir dir;
  auto r = RunSrmpc({"scenario", "--id", "1", "--controller", "NMPC_SRM", "--models",
                     (dir / "none.json").string(), "--out", (dir / "x").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("none.json"), std::string::npos) << r.err;
  WriteFileAtomically(dir / "m.json", R"({"schema": "srmpc.models_manifest", "schema_version": 1,
      "inputs": ["f", "zc"], "outputs": ["H", "qc"],
      "pairs": {"p": {"H": {"front": "gone_H.json"}, "qc": {"front": "gone_qc.json"}}},
      "controllers": {"NMPC_SRM": {"nominal": "p", "constraints": ["p"]}}})");
  r = RunSrmpc({"scenario", "--id", "1", "--controller", "NMPC_SRM", "--models",
                (dir / "m.json").string(), "--out", (dir / "x").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("gone_H.json"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "x" / "summary.json"));
  // A zone outside 1..4 is a flag error (2) naming the flag and the element.
  r = RunSrmpc({"scenario", "--id", "3", "--controller", "RNMPC_MZ", "--ensemble", "1,5",
                "--models", kManifest, "--out", (dir / "x").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--ensemble: element 2 ('5') is outside 1..4"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace srmpc
