// The built-in scenarios against docs/scenarios.md and the plant (set-points reachable, in the
// zones the document names), and the JSON override format.
#include "srmpc/rnmpc/scenario.h"

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "srmpc/common/atomic_file.h"
#include "srmpc/common/error.h"
#include "srmpc/esp_model/steady_state.h"
#include "srmpc/esp_model/zones.h"
#include "srmpc/rnmpc/nmpc.h"

namespace srmpc::rnmpc {
namespace {

TEST(RnmpcScenario, BuiltinsAreValidAndReachable) {
  const esp::Model model;
  EXPECT_EQ(BuiltinScenarioIds(), (std::vector<std::string>{"1", "1n", "2", "3", "3t"}));
  for (const std::string& id : BuiltinScenarioIds()) {
    const ScenarioSpec s = ScenarioSpec::Builtin(id);
    std::string error;
    EXPECT_TRUE(s.IsValid(&error)) << id << ": " << error;
    for (const auto& sp : s.setpoints) {
      const auto inv = esp::SolveInverse(model, sp.H_m, sp.qc_m3h);
      EXPECT_TRUE(inv.IsSolutionUsable() && inv.reachable) << id << " set-point " << sp.H_m;
      // every set-point lies inside the envelope in force
      const esp::Envelope env(model, s.envelope);
      EXPECT_GT(env.BandMargin(sp.qc_m3h, sp.H_m), 0) << id << " " << sp.H_m;
    }
  }
  // SP1 is held at f = 30.18 Hz, Zc = 0.2189 (docs/scenarios.md).
  const auto sp1 = esp::SolveInverse(model, kSetpoint1.H_m, kSetpoint1.qc_m3h);
  EXPECT_NEAR(sp1.u.f_Hz, 30.18, 0.005);
  EXPECT_NEAR(sp1.u.zc, 0.2189, 0.00005);
  // Scenario 3 visits zones 4, 3, 2, 1 in that order.
  const ScenarioSpec s3 = ScenarioSpec::Builtin("3");
  const int zones[] = {4, 3, 2, 1};
  for (size_t i = 0; i < s3.setpoints.size(); ++i) {
    EXPECT_EQ(esp::SolveInverse(model, s3.setpoints[i].H_m, s3.setpoints[i].qc_m3h).zone, zones[i]);
  }
  // Scenario 3t: scenario 3's schedule on the tight envelope, last set-point (108 m, 2.0 m3/h)
  // in zone 1 at f = 50.78 Hz, Zc = 0.1994, 7 m under the tight H_max.
  const ScenarioSpec s3t = ScenarioSpec::Builtin("3t");
  EXPECT_EQ(s3t.samples, 260);
  EXPECT_EQ(s3t.envelope.name, esp::EnvelopeSpec::Tight().name);
  EXPECT_EQ(s3t.envelope.H_max_m, 115.0);
  ASSERT_EQ(s3t.setpoints.size(), 4u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(s3t.setpoints[i].k, s3.setpoints[i].k);
    EXPECT_EQ(s3t.setpoints[i].H_m, s3.setpoints[i].H_m);
    EXPECT_EQ(s3t.setpoints[i].qc_m3h, s3.setpoints[i].qc_m3h);
  }
  for (size_t i = 0; i < s3t.setpoints.size(); ++i) {
    EXPECT_EQ(esp::SolveInverse(model, s3t.setpoints[i].H_m, s3t.setpoints[i].qc_m3h).zone,
              zones[i]);
  }
  EXPECT_EQ(s3t.setpoints[3].k, 160);
  const auto last = esp::SolveInverse(model, 108.0, 2.0);
  EXPECT_NEAR(last.u.f_Hz, 50.78, 0.005);
  EXPECT_NEAR(last.u.zc, 0.1994, 0.00005);
  // 48.3 m at 2.3 m3/h is about 10 m above the tight upthrust limit k_ut q^2.
  EXPECT_NEAR(48.3 - 7.209065 * 2.3 * 2.3, 10.16, 0.01);
  EXPECT_EQ(ScenarioSpec::Builtin("1").samples, 320);
  EXPECT_EQ(ScenarioSpec::Builtin("2").samples, 240);
  EXPECT_EQ(ScenarioSpec::Builtin("3").samples, 260);
  EXPECT_EQ(ScenarioSpec::Builtin("2").envelope.H_max_m, 115.0);
  EXPECT_EQ(ScenarioSpec::Builtin("1n").noise_sigma_H_m, 0.3);
  EXPECT_EQ(ScenarioSpec::Builtin("1").noise_sigma_H_m, 0.0);
  EXPECT_NE(srmpc::test::ErrorMessage([] { ScenarioSpec::Builtin("9"); }).find("unknown scenario"),
            std::string::npos);
}

// One cost scaling for every controller: the standard deviations of the single-zone data set's
// training rows. Checked against the scaler stored with the shipped single-zone fronts (the
// data set `srmpc narx` wrote), an independent record of the same numbers.
TEST(RnmpcScenario, CostScalingIsTheSingleZoneDataSetsScaler) {
  const ControllerTuning t;
  const std::filesystem::path fronts =
      std::filesystem::path(SRMPC_SOURCE_DIR) / "models" / "fronts";
  const auto scaler_of = [&](const std::string& front) {
    return nlohmann::json::parse(
        test::ReadFile(fronts / front))["dataset"]["dataset_json"]["scaler"]["variables"];
  };
  const auto h = scaler_of("single_H.json"), q = scaler_of("single_qc.json");
  EXPECT_NEAR(t.y_scale[0], h["H"]["std"].get<double>(), 5e-5 * t.y_scale[0]);
  EXPECT_NEAR(t.y_scale[1], q["qc"]["std"].get<double>(), 5e-5 * t.y_scale[1]);
  EXPECT_NEAR(t.u_scale[0], h["f"]["std"].get<double>(), 5e-5 * t.u_scale[0]);
  EXPECT_NEAR(t.u_scale[1], h["zc"]["std"].get<double>(), 5e-5 * t.u_scale[1]);
  EXPECT_EQ(NmpcOptions().y_scale[0], t.y_scale[0]);
  EXPECT_EQ(NmpcOptions().u_scale[1], t.u_scale[1]);
}

TEST(RnmpcScenario, ConstraintFormAndBackoffAreRunSettings) {
  for (ConstraintCorrection c :
       {ConstraintCorrection::kNone, ConstraintCorrection::kOwn, ConstraintCorrection::kNominal}) {
    ConstraintCorrection back = ConstraintCorrection::kOwn;
    if (c == back) back = ConstraintCorrection::kNone;
    ASSERT_TRUE(Parse(ToString(c), &back));
    EXPECT_EQ(back, c);
  }
  ConstraintCorrection untouched = ConstraintCorrection::kNominal;
  EXPECT_FALSE(Parse("corrected", &untouched));
  EXPECT_EQ(untouched, ConstraintCorrection::kNominal);
  test::TempDir dir;
  WriteFileAtomically(dir / "s.json",
                      R"({"constraint_correction": "own", "envelope_backoff_m": 0.25,
      "tuning": {"y_scale": [10, 1], "u_scale": [5, 0.1]}})");
  const ScenarioSpec s = LoadScenario("3t", dir / "s.json");
  EXPECT_EQ(s.constraint_correction, ConstraintCorrection::kOwn);
  EXPECT_EQ(s.envelope_backoff_m, 0.25);
  EXPECT_EQ(s.tuning.y_scale[0], 10.0);
  EXPECT_EQ(s.tuning.u_scale[1], 0.1);
  const nlohmann::json j = ScenarioToJson(s);
  EXPECT_EQ(j["constraint_correction"], "own");
  EXPECT_EQ(j["envelope_backoff_m"], 0.25);
  const auto error_of = [&](const std::string& text) {
    WriteFileAtomically(dir / "b.json", text);
    return srmpc::test::ErrorMessage([&] { LoadScenario("2", dir / "b.json"); });
  };
  EXPECT_NE(error_of(R"({"constraint_correction": "both"})").find("constraint_correction"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"envelope_backoff_m": -1})").find("envelope_backoff_m"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"tuning": {"y_scale": [0, 1]}})").find("y_scale"), std::string::npos);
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
      "noise": {"sigma_H_m": 0.1, "seed": 7}, "envelope": "standard"})");
  // 3t on the standard envelope (scenario 3 on the tight one would be refused: its last
  // set-point, 121.7 m, is above the tight H_max of 115 m).
  const ScenarioSpec s = LoadScenario("3t", dir / "s.json");
  EXPECT_EQ(s.samples, 200);
  EXPECT_EQ(s.tuning.Np, 10);
  EXPECT_EQ(s.tuning.Nc, 6);  // untouched
  EXPECT_EQ(s.tuning.Q[1], 2.0);
  EXPECT_EQ(s.noise_seed, 7u);
  EXPECT_EQ(s.envelope.name, "standard");
  EXPECT_EQ(s.setpoints.size(), 4u);
  ScenarioSpec three = ScenarioSpec::Builtin("3");
  EXPECT_THROW(
      ApplyScenarioJson(nlohmann::json::parse(R"({"envelope": "tight"})"), "x.json", &three),
      Error);
  // The full JSON reproduces the spec.
  ScenarioSpec back = ScenarioSpec::Builtin("1");
  ApplyScenarioJson(ScenarioToJson(s), "round-trip", &back);
  EXPECT_EQ(ScenarioToJson(back), ScenarioToJson(s));
}

TEST(RnmpcScenario, BadFilesNameTheKey) {
  test::TempDir dir;
  const auto load = [&](const std::string& text) {
    WriteFileAtomically(dir / "s.json", text);
    return srmpc::test::ErrorMessage([&] { LoadScenario("2", dir / "s.json"); });
  };
  EXPECT_NE(load(R"({"sampels": 3})").find("unknown key 'sampels'"), std::string::npos);
  EXPECT_NE(load(R"({"tuning": {"Np": 0}})").find("tuning.Np"), std::string::npos);
  EXPECT_NE(load(R"({"tuning": {"Q": [1]}})").find("tuning.Q"), std::string::npos);
  EXPECT_NE(load(R"({"setpoints": [{"k": 3, "H_m": 40, "qc_m3h": 2}]})").find("k = 0"),
            std::string::npos);
  EXPECT_NE(
      load(R"({"setpoints": [{"k": 0, "H_m": "high", "qc_m3h": 2}]})").find("setpoints[0].H_m"),
      std::string::npos);
  EXPECT_NE(load(R"({"samples": 10)").find("s.json:1:"), std::string::npos);
  EXPECT_NE(load(R"({"schema": "srmpc.pareto_front", "schema_version": 1})").find("schema"),
            std::string::npos);
  EXPECT_NE(load(R"({"tuning": {"K": 3}})")
                .find("filter.K: must be in (0, 2 (1 + omega) / (1 - omega)) (got 3)"),
            std::string::npos);
}

}  // namespace
}  // namespace srmpc::rnmpc
