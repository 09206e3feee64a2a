// The built-in scenarios against SCENARIOS.md and the plant (set-points reachable, in the zones
// the document names), and the JSON override format.
#include "srmpc/rnmpc/scenario.h"

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "srmpc/common/atomic_file.h"
#include "srmpc/common/error.h"
#include "srmpc/esp_model/steady_state.h"
#include "srmpc/esp_model/zones.h"

namespace srmpc::rnmpc {
namespace {

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(RnmpcScenario, BuiltinsAreValidAndReachable) {
  const esp::Model model;
  for (const char* id : {"1", "1n", "2", "3"}) {
    const ScenarioSpec s = ScenarioSpec::Builtin(id);
    std::string error;
    EXPECT_TRUE(s.IsValid(&error)) << id << ": " << error;
    for (const auto& sp : s.setpoints) {
      const auto inv = esp::SolveInverse(model, sp.H_m, sp.qc_m3h);
      EXPECT_TRUE(inv.ok() && inv.reachable) << id << " set-point " << sp.H_m;
      // every set-point lies inside the envelope in force
      const esp::Envelope env(model, s.envelope);
      EXPECT_GT(env.BandMargin(sp.qc_m3h, sp.H_m), 0) << id << " " << sp.H_m;
    }
  }
  // SP1 is held at f = 30.18 Hz, Zc = 0.2189 (SCENARIOS.md).
  const auto sp1 = esp::SolveInverse(model, kSetpoint1.H_m, kSetpoint1.qc_m3h);
  EXPECT_NEAR(sp1.u.f_Hz, 30.18, 0.005);
  EXPECT_NEAR(sp1.u.zc, 0.2189, 0.00005);
  // Scenario 3 visits zones 4, 3, 2, 1 in that order.
  const ScenarioSpec s3 = ScenarioSpec::Builtin("3");
  const int zones[] = {4, 3, 2, 1};
  for (size_t i = 0; i < s3.setpoints.size(); ++i) {
    EXPECT_EQ(esp::SolveInverse(model, s3.setpoints[i].H_m, s3.setpoints[i].qc_m3h).zone,
              zones[i]);
  }
  EXPECT_EQ(ScenarioSpec::Builtin("1").samples, 320);
  EXPECT_EQ(ScenarioSpec::Builtin("2").samples, 240);
  EXPECT_EQ(ScenarioSpec::Builtin("3").samples, 260);
  EXPECT_EQ(ScenarioSpec::Builtin("2").envelope.H_max_m, 115.0);
  EXPECT_EQ(ScenarioSpec::Builtin("1n").noise_sigma_H_m, 0.3);
  EXPECT_EQ(ScenarioSpec::Builtin("1").noise_sigma_H_m, 0.0);
  EXPECT_NE(ErrorOf([] { ScenarioSpec::Builtin("9"); }).find("unknown scenario"),
            std::string::npos);
}

TEST(RnmpcScenario, SetpointAtFollowsTheSchedule) {
  const ScenarioSpec s = ScenarioSpec::Builtin("2");
  EXPECT_EQ(s.SetpointAt(0).H_m, 38.0);
  EXPECT_EQ(s.SetpointAt(9).H_m, 38.0);
  EXPECT_EQ(s.SetpointAt(10).H_m, 49.4);
  EXPECT_EQ(s.SetpointAt(239).H_m, 108.0);
}

TEST(RnmpcScenario, JsonOverridesAndRoundTrips) {
  test::TempDir dir;
  WriteFileAtomically(dir / "s.json", R"({"samples": 200, "tuning": {"Np": 10, "Q": [1, 2]},
      "noise": {"sigma_H_m": 0.1, "seed": 7}, "envelope": "tight"})");
  const ScenarioSpec s = LoadScenario("3", dir / "s.json");
  EXPECT_EQ(s.samples, 200);
  EXPECT_EQ(s.tuning.Np, 10);
  EXPECT_EQ(s.tuning.Nc, 6);  // untouched
  EXPECT_EQ(s.tuning.Q[1], 2.0);
  EXPECT_EQ(s.noise_seed, 7u);
  EXPECT_EQ(s.envelope.name, "tight");
  EXPECT_EQ(s.setpoints.size(), 4u);
  // The full JSON reproduces the spec.
  ScenarioSpec back = ScenarioSpec::Builtin("1");
  ApplyScenarioJson(ScenarioToJson(s), "round-trip", &back);
  EXPECT_EQ(ScenarioToJson(back), ScenarioToJson(s));
}

TEST(RnmpcScenario, BadFilesNameTheKey) {
  test::TempDir dir;
  const auto load = [&](const std::string& text) {
    WriteFileAtomically(dir / "s.json", text);
    return ErrorOf([&] { LoadScenario("2", dir / "s.json"); });
  };
  EXPECT_NE(load(R"({"sampels": 3})").find("unknown key 'sampels'"), std::string::npos);
  EXPECT_NE(load(R"({"tuning": {"Np": 0}})").find("tuning.Np"), std::string::npos);
  EXPECT_NE(load(R"({"tuning": {"Q": [1]}})").find("tuning.Q"), std::string::npos);
  EXPECT_NE(load(R"({"setpoints": [{"k": 3, "H_m": 40, "qc_m3h": 2}]})").find("k = 0"),
            std::string::npos);
  EXPECT_NE(load(R"({"setpoints": [{"k": 0, "H_m": "high", "qc_m3h": 2}]})")
                .find("setpoints[0].H_m"),
            std::string::npos);
  EXPECT_NE(load(R"({"samples": 10)").find("s.json:1:"), std::string::npos);
  EXPECT_NE(load(R"({"schema": "srmpc.pareto_front", "schema_version": 1})").find("schema"),
            std::string::npos);
  EXPECT_NE(load(R"({"tuning": {"K": 3}})").find("K = 3"), std::string::npos);
}

}  // namespace
}  // namespace srmpc::rnmpc
