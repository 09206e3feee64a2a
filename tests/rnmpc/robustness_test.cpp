// Robustness campaigns (docs/robustness.md): the Wilson interval and the exact McNemar p-value
// against hand-computed cases, episode draws that depend only on (seed, i) and follow the
// design, the episodes.csv round trip, and aggregates that do not depend on the row order.
#include "srmpc/rnmpc/robustness.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "common/test_util.h"

#include "srmpc/common/error.h"
#include "srmpc/esp_model/envelope.h"
#include "srmpc/esp_model/steady_state.h"
#include "srmpc/rnmpc/closed_loop.h"

namespace srmpc::rnmpc {
namespace {

TEST(RobustnessStats, WilsonIntervalMatchesHandComputedCases) {
  // k = 0, n = 10: [0, z^2 / (n + z^2)] = [0, 3.841459 / 13.841459] = [0, 0.277533].
  auto [lo, hi] = WilsonInterval(0, 10);
  EXPECT_EQ(lo, 0.0);
  EXPECT_NEAR(hi, 0.2775327998628899, 1e-12);
  // k = 5, n = 10: centre 0.5, half-width z sqrt(0.025 + z^2/400) / (1 + z^2/10) = 0.265942.
  std::tie(lo, hi) = WilsonInterval(5, 10);
  EXPECT_NEAR(lo, 0.23659309051256, 1e-10);
  EXPECT_NEAR(hi, 0.76340690948744, 1e-10);
  // k = 10, n = 10 mirrors k = 0.
  std::tie(lo, hi) = WilsonInterval(10, 10);
  EXPECT_NEAR(lo, 1 - 0.2775327998628899, 1e-12);
  EXPECT_EQ(hi, 1.0);
  // k = 3, n = 3 (the CLI campaign's size): [n / (n + z^2), 1] = [0.438503, 1]; k = 0 gives
  // exactly 0 as its lower bound.
  EXPECT_EQ(WilsonInterval(0, 3).first, 0.0);
  std::tie(lo, hi) = WilsonInterval(3, 3);
  EXPECT_NEAR(lo, 3.0 / (3.0 + 1.959963984540054 * 1.959963984540054), 1e-12);
  // k = 12, n = 100: centre (0.12 + 0.0192073) / 1.0384146 = 0.1340571, half-width
  // 1.959964 sqrt(0.001056 + 0.0000960365) / 1.0384146 = 0.0640636.
  std::tie(lo, hi) = WilsonInterval(12, 100);
  EXPECT_NEAR(lo, 0.0699935, 2e-6);
  EXPECT_NEAR(hi, 0.1981207, 2e-6);
  // n = 0: no information.
  std::tie(lo, hi) = WilsonInterval(0, 0);
  EXPECT_EQ(lo, 0.0);
  EXPECT_EQ(hi, 1.0);
}

TEST(RobustnessStats, McNemarExactPMatchesHandComputedCases) {
  EXPECT_EQ(McNemarExactP(0, 0), 1.0);
  // b + c = 1: 2 * 1/2 = 1.
  EXPECT_DOUBLE_EQ(McNemarExactP(1, 0), 1.0);
  // (0, 5): 2 / 32 = 0.0625; (0, 6): 2 / 64.
  EXPECT_NEAR(McNemarExactP(0, 5), 0.0625, 1e-14);
  EXPECT_NEAR(McNemarExactP(6, 0), 0.03125, 1e-14);
  // (1, 9): 2 (1 + 10) / 1024 = 0.021484375.
  EXPECT_NEAR(McNemarExactP(1, 9), 22.0 / 1024, 1e-14);
  // (2, 8): 2 (1 + 10 + 45) / 1024 = 0.109375.
  EXPECT_NEAR(McNemarExactP(8, 2), 112.0 / 1024, 1e-14);
  // (5, 5): capped at 1.
  EXPECT_EQ(McNemarExactP(5, 5), 1.0);
  // (3, 12): 2 (1 + 15 + 105 + 455) / 32768 = 0.03515625.
  EXPECT_NEAR(McNemarExactP(3, 12), 1152.0 / 32768, 1e-13);
  // large n stays finite and symmetric
  EXPECT_NEAR(McNemarExactP(480, 520), McNemarExactP(520, 480), 1e-12);
  EXPECT_GT(McNemarExactP(480, 520), 0.2);
  EXPECT_LT(McNemarExactP(400, 600), 1e-9);
}

TEST(RobustnessDraw, DependsOnlyOnSeedAndEpisode) {
  const CampaignConfig cfg;
  const esp::Model nominal;
  const EpisodeDraw a = DrawEpisode(cfg, nominal, 7, 3);
  const EpisodeDraw b = DrawEpisode(cfg, nominal, 7, 3);
  EXPECT_EQ(ScenarioToJson(a.spec).dump(), ScenarioToJson(b.spec).dump());
  EXPECT_EQ(a.perturbation.wear, b.perturbation.wear);
  EXPECT_EQ(a.plant_disturbances.pr_Pa, b.plant_disturbances.pr_Pa);
  // other episodes and other seeds differ
  EXPECT_NE(DrawEpisode(cfg, nominal, 7, 4).perturbation.wear, a.perturbation.wear);
  EXPECT_NE(DrawEpisode(cfg, nominal, 8, 3).perturbation.wear, a.perturbation.wear);
  EXPECT_NE(EpisodeSeed(7, 3), EpisodeSeed(7, 4));
  EXPECT_NE(EpisodeSeed(7, 3), EpisodeSeed(8, 3));
}

// The set-points, the envelope and the events come from their own streams: a campaign without
// mismatch meets the same scenarios as the default one, episode by episode, so the effect of the
// mismatch alone is a paired comparison.
TEST(RobustnessDraw, PlantRangesDoNotMoveTheScenario) {
  const CampaignConfig with;
  CampaignConfig without;
  without.wear_min = without.wear_max = 1;
  without.mu_scale_min = without.mu_scale_max = 1;
  without.rho_scale_min = without.rho_scale_max = 1;
  without.IP_scale_min = without.IP_scale_max = 1;
  without.kc_scale_min = without.kc_scale_max = 1;
  without.pr_offset_bar = without.pm_offset_bar = 0;
  const esp::Model nominal;
  int compared = 0;
  for (int i = 0; i < 30; ++i) {
    const EpisodeDraw a = DrawEpisode(with, nominal, 5, i);
    const EpisodeDraw b = DrawEpisode(without, nominal, 5, i);
    EXPECT_EQ(b.perturbation.wear, 1.0);
    EXPECT_EQ(b.plant_disturbances.pm_Pa, esp::kNominalPm);
    if (a.redraws > with.max_redraws) continue;  // a's set-points were drawn again
    ++compared;
    EXPECT_EQ(ScenarioToJson(a.spec).dump(), ScenarioToJson(b.spec).dump()) << i;
  }
  EXPECT_GT(compared, 25);
}

TEST(RobustnessDraw, EpisodesFollowTheDesign) {
  const CampaignConfig cfg;
  const esp::Model nominal;
  int tight = 0, biased = 0, noisy = 0;
  const int n = 60;
  for (int i = 0; i < n; ++i) {
    const EpisodeDraw d = DrawEpisode(cfg, nominal, 2026, i);
    const ScenarioSpec& s = d.spec;
    std::string error;
    ASSERT_TRUE(s.IsValid(&error)) << error;
    EXPECT_TRUE(d.perturbation.IsValid(esp::Parameters(), esp::Disturbances(), &error)) << error;
    const auto& p = d.perturbation;
    EXPECT_GE(p.wear, 0.85);
    EXPECT_LE(p.wear, 1.0);
    EXPECT_GE(p.mu_scale, 0.5);
    EXPECT_LE(p.mu_scale, 3.0);
    EXPECT_GE(p.rho_scale, 0.97);
    EXPECT_LE(p.rho_scale, 1.03);
    EXPECT_GE(p.IP_scale, 0.7);
    EXPECT_LE(p.IP_scale, 1.3);
    EXPECT_GE(p.kc_scale, 0.9);
    EXPECT_LE(p.kc_scale, 1.1);
    EXPECT_LE(std::abs(p.dpr_Pa), 0.3e5);
    EXPECT_LE(std::abs(p.dpm_Pa), 0.5e5);
    EXPECT_LE(std::abs(d.pr_step.dpr_Pa), 0.2e5);
    EXPECT_LE(std::abs(d.pm_step.dpm_Pa), 0.5e5);
    EXPECT_EQ(d.plant_params.wear, p.wear);
    // 3-5 set-points held 40-80 samples
    ASSERT_GE(s.setpoints.size(), 3u);
    ASSERT_LE(s.setpoints.size(), 5u);
    for (size_t j = 0; j < s.setpoints.size(); ++j) {
      const int end = j + 1 < s.setpoints.size() ? s.setpoints[j + 1].k : s.samples;
      EXPECT_GE(end - s.setpoints[j].k, 40);
      EXPECT_LE(end - s.setpoints[j].k, 80);
    }
    // every set-point is reachable on the nominal plant inside the envelope in force
    const esp::Envelope env(nominal, s.envelope);
    int near = 0;
    for (const auto& sp : s.setpoints) {
      const esp::InverseSolution inv = esp::SolveInverse(nominal, sp.H_m, sp.qc_m3h);
      ASSERT_TRUE(inv.IsSolutionUsable());
      EXPECT_TRUE(inv.reachable);
      const double m = env.BandMargin(sp.qc_m3h, sp.H_m);
      EXPECT_GE(m, 2.0 - 1e-9);
      near += m <= 15.0;
    }
    EXPECT_GE(near, d.near_limit_setpoints);
    EXPECT_GE(d.near_limit_setpoints, static_cast<int>(s.setpoints.size()) / 2);
    EXPECT_LE(d.near_limit_setpoints, (static_cast<int>(s.setpoints.size()) + 1) / 2);
    // the start: the first set-point's nominal inputs, which the perturbed plant holds within
    // 30-60 Hz
    ASSERT_TRUE(s.initial_inputs.has_value());
    const auto ss = esp::SolveSteadyState(nominal, *s.initial_inputs);
    EXPECT_NEAR(ss.y.H_m, s.setpoints[0].H_m, 1e-9 * ss.y.H_m);
    const esp::Model plant(d.plant_params);
    const auto inv =
        esp::SolveInverse(plant, s.setpoints[0].H_m, s.setpoints[0].qc_m3h, d.plant_disturbances);
    ASSERT_TRUE(inv.IsSolutionUsable());
    EXPECT_GE(inv.u.f_Hz, 30.0);
    EXPECT_LE(inv.u.f_Hz, 60.0);
    // and starts inside the band in force
    const auto start = esp::SolveSteadyState(plant, *s.initial_inputs, d.plant_disturbances);
    ASSERT_TRUE(start.IsSolutionUsable());
    EXPECT_GE(env.BandMargin(start.y.qc_m3h, start.y.H_m), 0.0);
    tight += d.tight;
    biased += d.bias_input != "none";
    noisy += d.noise;
    EXPECT_EQ(s.envelope.name, d.tight ? "tight" : "standard");
    EXPECT_EQ(s.bias_steps.size(), d.bias_input == "none" ? 0u : 1u);
    EXPECT_EQ(s.disturbance_steps.size(), 2u);
  }
  // each coin is fair: 60 draws put each count well inside [15, 45]
  EXPECT_GT(tight, 15);
  EXPECT_LT(tight, 45);
  EXPECT_GT(biased, 15);
  EXPECT_LT(biased, 45);
  EXPECT_GT(noisy, 15);
  EXPECT_LT(noisy, 45);
}

// NMPC_MM keeps the NOMINAL mechanistic model while the plant is the perturbed one: its
// one-step prediction of y_1 (from the start, no noise, no step yet) matches the nominal
// plant's output and misses the perturbed plant's.
TEST(RobustnessEpisode, NmpcMmPredictsWithTheNominalModel) {
  CampaignConfig cfg;
  cfg.noise_probability = 0;
  cfg.bias_probability = 0;
  const esp::Model nominal;
  EpisodeDraw d = DrawEpisode(cfg, nominal, 99, 0);
  d.spec.samples = 3;
  d.spec.disturbance_steps.clear();
  d.spec.setpoints.resize(1);
  ControllerConfig cc;
  cc.kind = ControllerKind::kNmpcMm;
  const auto run = [&](const esp::Model& plant, const esp::Disturbances& dist) {
    Controller c = MakeController(nominal, d.spec, cc, nullptr);
    PlantSetup setup;
    setup.envelope_model = &nominal;
    setup.disturbances = dist;
    return RunClosedLoop(plant, d.spec, c.nmpc.get(), {}, setup);
  };
  const esp::Model perturbed(d.plant_params);
  const ClosedLoopResult on_nominal = run(nominal, esp::Disturbances());
  const ClosedLoopResult on_perturbed = run(perturbed, d.plant_disturbances);
  const auto& a = on_nominal.records[1];
  const auto& b = on_perturbed.records[1];
  EXPECT_NEAR(a.y_nominal[0], a.y_plant[0], 1e-4 * a.y_plant[0]);
  EXPECT_GT(std::abs(b.y_nominal[0] - b.y_plant[0]) + 100 * std::abs(b.y_nominal[1] - b.y_plant[1]),
            0.05);
  // the start differs too: the perturbed plant at the nominal inputs of the first set-point
  EXPECT_NE(on_perturbed.records[0].y_plant[0], on_nominal.records[0].y_plant[0]);
  // and the margins are measured on the nominal band of the envelope in force
  const esp::Envelope band(nominal, d.spec.envelope);
  EXPECT_DOUBLE_EQ(b.margin_m, band.BandMargin(b.y_plant[1], b.y_plant[0]));
}

TEST(RobustnessCsv, RowsRoundTripExactly) {
  EpisodeRow r;
  r.episode = 12;
  r.controller = "RNMPC_MZ_12";
  r.finished = true;
  r.samples = 240;
  r.violation_samples = 3;
  r.worst_violation_m = 0.1 + 0.2;
  r.min_margin_m = -1.0 / 3;
  r.iae_H = 1234.5678901234567;
  r.iae_qc = 1e-17;
  r.final_offset_H = {0.1, -2.0 / 7};
  r.final_offset_qc = {3e-5, 0};
  r.settling_H = {12, -1};
  r.settling_qc = {3, 4};
  r.setpoints = {{0, 38.000000000000007, 1.2}, {60, 97.6, 3.3}};
  r.bias_input = "zc";
  r.bias_value = -0.0123;
  r.error = "";
  const std::string line = FormatEpisodeRow(r);
  const EpisodeRow p = ParseEpisodeRow(line, "test");
  EXPECT_EQ(FormatEpisodeRow(p), line);
  EXPECT_EQ(p.min_margin_m, r.min_margin_m);
  EXPECT_EQ(p.final_offset_H, r.final_offset_H);
  EXPECT_EQ(p.settling_H, r.settling_H);
  EXPECT_EQ(p.setpoints[0].H_m, r.setpoints[0].H_m);
  EXPECT_EQ(p.setpoints[1].k, 60);
  EXPECT_THROW(ParseEpisodeRow("1,2,3", "test"), Error);
  std::string bad = line;
  bad.replace(0, 2, "x2");
  EXPECT_THROW(ParseEpisodeRow(bad, "test"), Error);
}

TEST(RobustnessAggregate, IndependentOfRowOrderAndCountsPairs) {
  CampaignInfo info;
  info.seed = 1;
  info.episodes = 4;
  info.controllers = {"A", "B"};
  std::vector<EpisodeRow> rows;
  // A violates in episodes 0, 1, 2; B only in 2.
  for (int e = 0; e < 4; ++e) {
    for (const char* c : {"A", "B"}) {
      EpisodeRow r;
      r.episode = e;
      r.controller = c;
      r.finished = true;
      r.samples = 100;
      const bool v = std::string(c) == "A" ? e < 3 : e == 2;
      r.violation_samples = v ? e + 1 : 0;
      r.worst_violation_m = v ? 0.5 * (e + 1) : 0;
      r.min_margin_m = v ? -0.5 * (e + 1) : 1.0 + e;
      r.solve_mean_ms = 1;
      rows.push_back(r);
    }
  }
  const auto report = AggregateCampaign(info, rows);
  std::mt19937_64 rng(3);
  std::shuffle(rows.begin(), rows.end(), rng);
  rows.push_back(rows.front());  // a duplicate is ignored
  EXPECT_EQ(AggregateCampaign(info, rows).dump(), report.dump());
  const auto& a = report["per_controller"]["A"];
  EXPECT_EQ(a["violation_episodes"], 3);
  EXPECT_DOUBLE_EQ(a["violation_episode_rate"].get<double>(), 0.75);
  EXPECT_DOUBLE_EQ(a["violation_samples_per_1000"].get<double>(), 1000.0 * 6 / 400);
  EXPECT_DOUBLE_EQ(a["worst_violation_m"].get<double>(), 1.5);
  EXPECT_DOUBLE_EQ(a["min_margin_m_quantiles"]["p50"].get<double>(), -1.0);
  ASSERT_EQ(report["paired"].size(), 1u);
  const auto& p = report["paired"][0];
  EXPECT_EQ(p["a"], "A");
  EXPECT_EQ(p["only_a_violates"], 2);
  EXPECT_EQ(p["only_b_violates"], 0);
  EXPECT_EQ(p["both_violate"], 1);
  EXPECT_DOUBLE_EQ(p["mcnemar_p"].get<double>(), 0.5);
  // a missing row is reported as missing, not as a clean episode
  rows.erase(
      std::remove_if(rows.begin(), rows.end(),
                     [](const EpisodeRow& r) { return r.episode == 3 && r.controller == "B"; }),
      rows.end());
  const auto partial = AggregateCampaign(info, rows);
  EXPECT_EQ(partial["per_controller"]["B"]["missing"], 1);
  EXPECT_EQ(partial["paired"][0]["episodes"], 3);
}

// Ensemble selection: the smallest ensemble not significantly worse than the best one.
TEST(RobustnessEnsemble, SelectsTheSmallestEnsembleNotSignificantlyWorse) {
  CampaignInfo info;
  info.seed = 1;
  info.episodes = 40;
  info.controllers = {"NMPC_SRM", "RNMPC_MZ_1", "RNMPC_MZ_12", "RNMPC_MZ_1234"};
  // violations: MZ_1 in episodes 0..11, MZ_12 in 0..3, MZ_1234 in 0..2; NMPC_SRM everywhere
  std::vector<EpisodeRow> rows;
  for (int e = 0; e < 40; ++e) {
    for (const auto& key : info.controllers) {
      EpisodeRow r;
      r.episode = e;
      r.controller = key;
      r.finished = true;
      r.samples = 10;
      const int limit = key == "NMPC_SRM"      ? 40
                        : key == "RNMPC_MZ_1"  ? 12
                        : key == "RNMPC_MZ_12" ? 4
                                               : 3;
      r.violation_samples = e < limit ? 1 : 0;
      r.solve_mean_ms = 0.1 * static_cast<double>(key.size());
      rows.push_back(r);
    }
  }
  const auto report = AggregateCampaign(info, rows);
  // MZ_1 vs MZ_1234: 9 / 0 discordant, p = 2 / 512 < 0.05: not acceptable. MZ_12 vs MZ_1234:
  // 1 / 0, p = 1: acceptable and smaller.
  EnsembleChoice c = SelectEnsemble(report, 0.05);
  EXPECT_EQ(c.best, "RNMPC_MZ_1234");
  EXPECT_EQ(c.chosen, "RNMPC_MZ_12");
  ASSERT_EQ(c.candidates.size(), 3u);  // NMPC_SRM is no ensemble
  EXPECT_FALSE(c.candidates[0].acceptable);
  EXPECT_NEAR(c.candidates[0].p_vs_best, 2.0 / 512, 1e-15);
  EXPECT_TRUE(c.candidates[1].acceptable);
  EXPECT_EQ(c.candidates[2].p_vs_best, 1.0);
  // a tiny alpha accepts even MZ_1
  c = SelectEnsemble(report, 0.001);
  EXPECT_EQ(c.chosen, "RNMPC_MZ_1");
  // a report file with one ill-typed field: the error names the file and the field's path
  nlohmann::json bad = report;
  bad["per_controller"]["RNMPC_MZ_12"]["solve_time_ms"]["mean"] = "fast";
  const std::string m =
      srmpc::test::ErrorMessage([&] { SelectEnsemble(bad, 0.05, "camp/robustness.json"); });
  EXPECT_EQ(
      m.rfind("camp/robustness.json: per_controller.RNMPC_MZ_12.solve_time_ms.mean: must be", 0),
      0u)
      << m;
  // no ensemble in the report
  info.controllers = {"NMPC_SRM"};
  EXPECT_THROW(SelectEnsemble(AggregateCampaign(info, rows)), Error);
}

TEST(RobustnessControllers, ParsesControllersAndEnsembles) {
  const auto c = ParseCampaignControllers("NMPC_SRM,RNMPC_MZ,RNMPC_SZ", "1;1,2;1,2,3,4");
  ASSERT_EQ(c.size(), 5u);
  EXPECT_EQ(c[0].key, "NMPC_SRM");
  EXPECT_EQ(c[1].key, "RNMPC_MZ_1");
  EXPECT_EQ(c[2].key, "RNMPC_MZ_12");
  EXPECT_EQ(c[2].config.ensemble, (std::vector<int>{1, 2}));
  EXPECT_EQ(c[3].key, "RNMPC_MZ_1234");
  EXPECT_EQ(c[4].key, "RNMPC_SZ");
  EXPECT_THROW(ParseCampaignControllers("NMPC_XX", "1"), Error);
  EXPECT_THROW(ParseCampaignControllers("RNMPC_MZ", "1;5"), Error);
  EXPECT_THROW(ParseCampaignControllers("RNMPC_MZ", "1,1"), Error);
  EXPECT_THROW(ParseCampaignControllers("", "1"), Error);
}

TEST(RobustnessConfig, RejectsBadValues) {
  CampaignConfig c;
  std::string e;
  EXPECT_TRUE(c.IsValid(&e)) << e;
  c.wear_min = 1.2;
  EXPECT_FALSE(c.IsValid(&e));
  EXPECT_NE(e.find("wear"), std::string::npos);
  c = {};
  c.bias_probability = 2;
  EXPECT_FALSE(c.IsValid(&e));
  EXPECT_NE(e.find("bias_probability"), std::string::npos);
  c = {};
  c.hold_min = 90;
  EXPECT_FALSE(c.IsValid(&e));
  // the JSON form round-trips through the key table
  const auto j = CampaignConfigToJson(CampaignConfig());
  EXPECT_EQ(j["wear_min"], 0.85);
  EXPECT_EQ(j["setpoints_max"], 5);
  EXPECT_EQ(j["constraint_correction"], "none");
}

// Where the violations come from: the cause split counts each level's episodes and violating
// episodes (hand-made rows: noise on in the even episodes, which are the violating ones except
// episode 0; a large p_m step in episodes 0..2 of 8, a mismatch from the wear alone).
TEST(RobustnessAggregate, SplitsTheViolationsByCause) {
  CampaignInfo info;
  info.seed = 1;
  info.episodes = 8;
  info.controllers = {"A"};
  const esp::Parameters nominal;
  std::vector<EpisodeRow> rows;
  for (int e = 0; e < 8; ++e) {
    EpisodeRow r;
    r.episode = e;
    r.controller = "A";
    r.finished = true;
    r.samples = 10;
    r.noise = e % 2 == 0;
    r.violation_samples = (r.noise && e != 0) ? 2 : 0;
    r.envelope = e < 4 ? "tight" : "standard";
    r.pm_step_Pa =
        e < 3 ? 0.9 * info.config.pm_step_bar * 1e5 : 0.1 * info.config.pm_step_bar * 1e5;
    r.pr_step_Pa = 0.5 * info.config.pr_step_bar * 1e5;
    r.wear = e < 2 ? 0.86 : 1.0;  // (1 - 0.86) / 0.15 = 0.93: large
    r.mu_Pa_s = nominal.mu;
    r.rho_kg_m3 = nominal.rho;
    r.IP = nominal.IP;
    r.k_c = nominal.k_c;
    rows.push_back(r);
  }
  const auto c = AggregateCampaign(info, rows)["per_controller"]["A"]["by_cause"];
  EXPECT_EQ(c["noise"]["on"]["episodes"], 4);
  EXPECT_EQ(c["noise"]["on"]["violation_episodes"], 3);
  EXPECT_EQ(c["noise"]["off"]["violation_episodes"], 0);
  EXPECT_DOUBLE_EQ(c["noise"]["on"]["violation_episode_rate"].get<double>(), 0.75);
  EXPECT_EQ(c["pm_step"]["large"]["episodes"], 3);
  EXPECT_EQ(c["pm_step"]["large"]["violation_episodes"], 1);  // episode 2
  EXPECT_EQ(c["pm_step"]["small"]["episodes"], 5);
  EXPECT_EQ(c["pr_step"]["medium"]["episodes"], 8);
  EXPECT_EQ(c["mismatch"]["large"]["episodes"], 2);
  EXPECT_EQ(c["mismatch"]["small"]["episodes"], 6);
  EXPECT_EQ(c["envelope"]["tight"]["violation_episodes"], 1);  // episode 2
  EXPECT_EQ(c["input_bias"]["none"]["episodes"], 8);
  const auto ci = c["noise"]["on"]["violation_episode_rate_ci95"];
  const auto w = WilsonInterval(3, 4);
  EXPECT_DOUBLE_EQ(ci[0].get<double>(), w.first);
  EXPECT_NE(CampaignMarkdown(AggregateCampaign(info, rows)).find("| noise |"), std::string::npos);
}

// NMPC_MM:oracle is the mechanistic controller on the plant's own parameters, under its own key;
// other NMPC_MM entries stay errors.
TEST(RobustnessControllers, OracleIsTheMechanisticControllerOnTheTruePlant) {
  const auto c = ParseCampaignControllers("NMPC_MM,NMPC_MM:oracle", "1,2,3,4");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[1].key, "NMPC_MM_oracle");
  EXPECT_TRUE(c[1].config.oracle);
  EXPECT_FALSE(c[0].config.oracle);
  EXPECT_THROW(ParseCampaignControllers("NMPC_MM:other", "1"), Error);
  // Without the plant's model the oracle cannot be built.
  const esp::Model nominal;
  ScenarioSpec spec = ScenarioSpec::Builtin("1");
  EXPECT_THROW(MakeController(nominal, spec, c[1].config, nullptr), Error);
  // With it, its model at rest predicts the perturbed plant's outputs, NMPC_MM the nominal's.
  esp::Perturbation pert;
  pert.wear = 0.9;
  const esp::Model plant(pert.Apply(esp::Parameters()));
  ControllerConfig oracle = c[1].config;
  oracle.oracle_model = &plant;
  Controller mm = MakeController(nominal, spec, c[0].config, nullptr);
  Controller om = MakeController(nominal, spec, oracle, nullptr);
  EXPECT_EQ(om.model_names, std::vector<std::string>{"mechanistic_oracle"});
  const esp::Inputs u{45, 0.4};
  const auto y_plant = esp::SolveSteadyState(plant, u, esp::Disturbances());
  const auto y_nom = esp::SolveSteadyState(nominal, u, esp::Disturbances());
  ASSERT_TRUE(y_plant.IsSolutionUsable() && y_nom.IsSolutionUsable());
  for (Controller* ctl : {&mm, &om}) {
    ctl->nmpc->Reset(u, Eigen::Vector2d::Zero());
    SqpSummary s;
    ctl->nmpc->Step(u, Eigen::Vector2d(40, 1.2), Eigen::Vector2d(40, 1.2), &s);
  }
  EXPECT_NEAR(om.nmpc->nominal_one_step()[0], y_plant.y.H_m, 1e-6);
  EXPECT_NEAR(mm.nmpc->nominal_one_step()[0], y_nom.y.H_m, 1e-6);
  EXPECT_GT(std::abs(y_plant.y.H_m - y_nom.y.H_m), 1.0);
}
}  // namespace
}  // namespace srmpc::rnmpc
