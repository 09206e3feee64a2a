// Calibration on the shipped models: the same result for 1 and 2 threads; the back-off table is
// the conformal quantile times the scale profile; a calibrated manifest round-trips (front
// paths rebased, the calibration block read back strictly); and on fresh episodes the
// calibrated controller violates in fewer episodes than the paper form on the same episodes.
#include "srmpc/selection/calibration.h"

#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "srmpc/common/error.h"
#include "srmpc/rnmpc/controllers.h"
#include "srmpc/selection/conformal.h"
#include "srmpc/selection/risk_curve.h"

namespace srmpc::selection {
namespace {

namespace fs = std::filesystem;

narx::ModelsManifest Shipped() {
  return narx::ReadManifest(fs::path(SRMPC_SOURCE_DIR) / "models" / "manifest.json");
}

CalibrationOptions Small(int episodes, int threads) {
  CalibrationOptions o;
  o.episodes = episodes;
  o.seed = 424242;
  o.threads = threads;
  o.risk = 0.1;
  return o;
}

TEST(SelectionCalibration, SameResultForOneAndTwoThreads) {
  const esp::Model nominal;
  const auto manifest = Shipped();
  const Calibration a = Calibrate(nominal, manifest, Small(8, 1));
  const Calibration b = Calibrate(nominal, manifest, Small(8, 2));
  ASSERT_EQ(a.scores.size(), 4u);
  ASSERT_EQ(a.scores.size(), b.scores.size());
  for (std::size_t i = 0; i < a.scores.size(); ++i) EXPECT_EQ(a.scores[i], b.scores[i]);
  for (int c = 0; c < rnmpc::kNumEnvelopeLimits; ++c) EXPECT_EQ(a.scale[c], b.scale[c]);
  EXPECT_EQ(a.kalman.sigma_w, b.kalman.sigma_w);
  EXPECT_EQ(a.kalman.sigma_v, b.kalman.sigma_v);
  // Prediction errors of a real controller on perturbed plants: some are positive.
  double largest = -1;
  for (const auto& ep : a.episodes) {
    ASSERT_TRUE(ep.finished) << ep.error;
    largest = std::max(largest, ep.worst[0][0]);
    largest = std::max(largest, ep.worst[1][0]);
  }
  EXPECT_GT(largest, 0.0);
  // The table: q sigma[c][0] at every step (the first step alone is scored by default), q the
  // conformal quantile; 4 scores cannot certify risk 0.1 (rank ceil(5 * 0.9) = 5 > 4).
  EXPECT_THROW(BackoffAtRisk(a, 0.1), Error);
  const double q = ConformalQuantile(a.scores, 0.25);  // rank ceil(5 * 0.75) = 4
  const rnmpc::BackoffTable t = BackoffAtRisk(a, 0.25);
  for (int c = 0; c < rnmpc::kNumEnvelopeLimits; ++c) {
    ASSERT_EQ(t.meters[c].size(), a.scale[c].size());
    for (std::size_t j = 0; j < t.meters[c].size(); ++j) {
      EXPECT_DOUBLE_EQ(t.meters[c][j], std::max(0.0, q) * a.scale[c][0]);
    }
  }
}

TEST(SelectionCalibration, ManifestRoundTripAndStrictReading) {
  const esp::Model nominal;
  const auto manifest = Shipped();
  const Calibration cal = Calibrate(nominal, manifest, Small(8, 2));
  const test::TempDir dir;
  const fs::path out = dir / "sub" / "calibrated.json";
  fs::create_directories(out.parent_path());
  const nlohmann::json options = CalibratedControllerOptions(cal, 0.25);
  narx::WriteManifest(out, RebasedManifest(manifest, out, options));
  const narx::ModelsManifest back = narx::ReadManifest(out);  // fronts resolve from the new folder
  EXPECT_EQ(back.controller_options, options);
  const Calibration again = CalibrationFromManifest(back);
  EXPECT_EQ(again.scores, cal.scores);
  EXPECT_EQ(again.scale, cal.scale);
  EXPECT_EQ(again.options.seed, cal.options.seed);
  // Every controller built from it carries the table and the estimator.
  rnmpc::NmpcOptions o;
  rnmpc::ApplyManifestControllerOptions(back, &o);
  EXPECT_EQ(o.tuning.offset_filter, rnmpc::OffsetFilterKind::kKalman);
  EXPECT_EQ(o.backoff_table.meters[0], BackoffAtRisk(cal, 0.25).meters[0]);
  narx::ModelsManifest bad = back;
  bad.controller_options["backoff_m"]["upthrust"][2] = -1.0;
  EXPECT_NE(test::ErrorMessage([&] {
              rnmpc::ApplyManifestControllerOptions(bad, &o);
            }).find("backoff_m.upthrust[2]"),
            std::string::npos);
  bad = back;
  bad.controller_options["offset_filer"] = "kalman";
  EXPECT_NE(test::ErrorMessage([&] {
              rnmpc::ApplyManifestControllerOptions(bad, &o);
            }).find("unknown key 'offset_filer'"),
            std::string::npos);
}

// Calibrated on 40 episodes (risk 0.1: 20 scores, rank 19), evaluated on 40 fresh ones: the
// calibrated controller violates in fewer episodes than the paper form on the same episodes.
TEST(SelectionCalibration, CalibratedControllerViolatesLessOnFreshEpisodes) {
  const esp::Model nominal;
  const auto manifest = Shipped();
  CalibrationOptions o = Small(40, 2);
  const Calibration cal = Calibrate(nominal, manifest, o);
  narx::ModelsManifest calibrated = manifest;
  calibrated.controller_options = CalibratedControllerOptions(cal, 0.1);
  RiskCurveOptions r;
  r.risks = {0.1};
  r.episodes = 40;
  r.seed = 5150;
  r.threads = 2;
  const RiskCurveResult curve = RunRiskCurve(nominal, calibrated, r);
  const auto& per = curve.report["aggregate"]["per_controller"];
  const int paper = per["paper"]["violation_episodes"].get<int>();
  const int cal_v = per["eps_0.1"]["violation_episodes"].get<int>();
  EXPECT_LT(cal_v, paper) << curve.report["curve"].dump();
  EXPECT_EQ(per["paper"]["episodes"].get<int>(), 40);
  // The evaluation refuses the calibration's own seed.
  r.seed = o.seed;
  EXPECT_THROW(RunRiskCurve(nominal, calibrated, r), Error);
}

// The commands: usage errors exit 2, a risk the scores cannot certify and the calibration's own
// seed exit 1, and the outputs are the documented set.
TEST(SelectionCli, CalibrateAndRiskCurveExitCodesAndOutputs) {
  const test::TempDir dir;
  const std::string out = (dir / "calibrated.json").string();
  EXPECT_EQ(test::RunSrmpc({"calibrate", "--seed", "3", "--out", out}).exit_code, 2);  // no --risk
  EXPECT_EQ(test::RunSrmpc({"calibrate", "--risk", "1.5", "--seed", "3", "--out", out}).exit_code,
            2);
  EXPECT_EQ(test::RunSrmpc({"calibrate", "--risk", "0.2", "--seed", "3", "--episodes", "8",
                            "--offset-filter", "median", "--out", out})
                .exit_code,
            2);
  // 4 scores cannot certify 0.1 (rank 5 > 4): a failed run, nothing written.
  const auto refused = test::RunSrmpc(
      {"calibrate", "--risk", "0.1", "--seed", "3", "--episodes", "8", "--out", out});
  EXPECT_EQ(refused.exit_code, 1) << refused.err;
  EXPECT_FALSE(fs::exists(out));
  const auto ok = test::RunSrmpc({"calibrate", "--risk", "0.25", "--seed", "3", "--episodes", "8",
                                  "--threads", "2", "--out", out});
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  const narx::ModelsManifest m = narx::ReadManifest(out);
  EXPECT_EQ(CalibrationFromManifest(m).scores.size(), 4u);
  const std::string curve = (dir / "curve").string();
  EXPECT_EQ(test::RunSrmpc({"risk-curve", "--models", out, "--seed", "3", "--episodes", "2",
                            "--risks", "0.25", "--out", curve})
                .exit_code,
            1);  // the calibration's own seed
  const auto run = test::RunSrmpc({"risk-curve", "--models", out, "--seed", "4", "--episodes", "2",
                                   "--risks", "0.25,0.1", "--out", curve});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  for (const char* f : {"risk_curve.json", "risk_curve.md", "episodes.csv"}) {
    EXPECT_TRUE(fs::is_regular_file(fs::path(curve) / f)) << f;
  }
  const auto report = nlohmann::json::parse(test::ReadFile(fs::path(curve) / "risk_curve.json"));
  EXPECT_EQ(report["schema"], kRiskCurveSchema);
  ASSERT_EQ(report["not_certified"].size(), 1u);  // 0.1 needs more scores
  EXPECT_DOUBLE_EQ(report["not_certified"][0]["risk"].get<double>(), 0.1);
  EXPECT_EQ(report["curve"].size(), 2u);  // estimator, eps_0.25
}

}  // namespace
}  // namespace srmpc::selection
