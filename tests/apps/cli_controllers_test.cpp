// The four controllers through the real program on the SHIPPED models (models/manifest.json):
// scenario 1 without noise ends every segment (set-point, bias and disturbance events) with an
// offset below 0.5 % of the set-point and no envelope violation; RNMPC_MZ with the full zone
// ensemble keeps the plant inside the tight envelope of scenario 2 and the standard one of
// scenario 3 and reaches every set-point; bad manifests are reported by name.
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
  std::vector<std::string> args = {"scenario", "--id", id, "--controller", controller,
                                   "--models", kManifest, "--out", (dir / (id + controller)).string()};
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

TEST(CliControllers, Scenario1EndsEverySegmentOffsetFree) {
  test::TempDir dir;
  for (const char* c : {"NMPC_SRM", "RNMPC_SZ", "RNMPC_MZ"}) {
    const json s = RunScenario(dir, "1", c);
    EXPECT_EQ(s["controller"], c);
    EXPECT_EQ(s["violation_samples"], 0) << c;
    EXPECT_EQ(s["fallbacks"], 0) << c;
    // Segments start at k = 0, 10 (set-point), 70, 130 (bias), 190, 250 (disturbances).
    ASSERT_EQ(s["segments"].size(), 6u) << c;
    ExpectOffsetFree(s, 0.005);
  }
}

TEST(CliControllers, RobustControllersRespectTheEnvelopeInScenarios2And3) {
  test::TempDir dir;
  for (const char* id : {"2", "3"}) {
    const json sz = RunScenario(dir, id, "RNMPC_SZ");
    EXPECT_EQ(sz["violation_samples"], 0) << "RNMPC_SZ scenario " << id << ", worst " << sz["worst_violation_m"];
    EXPECT_EQ(sz["fallbacks"], 0);
    // Scenario 3 is RNMPC_MZ's; RNMPC_SZ's 1.5 m back-off leaves a q_c offset on its last set-point.
    if (std::string(id) == "2") ExpectOffsetFree(sz, 0.005);
    const json s = RunScenario(dir, id, "RNMPC_MZ", {"--ensemble", "1,2,3,4"});
    EXPECT_EQ(s["ensemble"], json({1, 2, 3, 4}));
    EXPECT_EQ(s["violation_samples"], 0) << "scenario " << id << ", worst " << s["worst_violation_m"];
    EXPECT_GE(s["min_margin_m"].get<double>(), 0.0);
    EXPECT_EQ(s["fallbacks"], 0);
    ExpectOffsetFree(s, 0.005);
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
  r = RunSrmpc({"scenario", "--id", "3", "--controller", "RNMPC_MZ", "--ensemble", "1,5", "--models",
                kManifest, "--out", (dir / "x").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--ensemble"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace srmpc
