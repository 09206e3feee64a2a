#include "srmpc/narx/campaign.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "srmpc/common/error.h"
#include "srmpc/common/random.h"
#include "srmpc/esp_model/steady_state.h"
#include "srmpc/esp_model/zones.h"

namespace srmpc::narx {
namespace {

CampaignOptions Small(const std::string& name, int samples = 600, std::uint64_t seed = 1) {
  CampaignOptions o = DefaultCampaignOptions(name);
  o.excitation.num_samples = samples;
  o.seed = seed;
  return o;
}

TEST(NarxCampaign, DefaultBoxesFollowThePaper) {
  const auto single = DefaultCampaignOptions("single").excitation.box;
  EXPECT_EQ(single.f_min_Hz, 30.0);
  EXPECT_EQ(single.f_max_Hz, 60.0);
  EXPECT_EQ(single.zc_min, 0.10);
  EXPECT_EQ(single.zc_max, 0.60);
  // Table tab:zones.
  const double table[4][4] = {
      {45, 60, 0.10, 0.30}, {45, 60, 0.30, 0.58}, {30, 45, 0.30, 0.58}, {30, 45, 0.10, 0.30}};
  for (int z = 1; z <= 4; ++z) {
    const auto o = DefaultCampaignOptions("zone" + std::to_string(z));
    EXPECT_EQ(o.excitation.box.f_min_Hz, table[z - 1][0]);
    EXPECT_EQ(o.excitation.box.f_max_Hz, table[z - 1][1]);
    EXPECT_EQ(o.excitation.box.zc_min, table[z - 1][2]);
    EXPECT_EQ(o.excitation.box.zc_max, table[z - 1][3]);
    EXPECT_EQ(o.excitation.num_samples, 40000);
    EXPECT_EQ(o.excitation.hold_min_samples, 1);
    EXPECT_EQ(o.excitation.hold_max_samples, 150);
  }
  EXPECT_THROW(DefaultCampaignOptions("zone5"), Error);
  EXPECT_EQ(DefaultCampaignNames().size(), 5u);
}

TEST(NarxCampaign, RecordsTimeInputsAndStartsAtTheSteadyStateOfTheBoxCentre) {
  const esp::Model model;
  const CampaignOptions o = Small("zone3");
  const Campaign c = RunCampaign(model, o);
  ASSERT_TRUE(c.summary.IsSolutionUsable()) << c.summary.message;
  ASSERT_EQ(c.samples.size(), 600u);
  EXPECT_EQ(c.summary.samples, 600);
  EXPECT_GT(c.summary.integrator_steps, 0);
  for (size_t k = 0; k < c.samples.size(); ++k) {
    EXPECT_DOUBLE_EQ(c.samples[k].t_s, 30.0 * k);
    EXPECT_EQ(c.samples[k].u.f_Hz, c.excitation.inputs[k].f_Hz);
    EXPECT_TRUE(o.excitation.box.Contains(c.samples[k].u));
    EXPECT_EQ(c.samples[k].d.pm_Pa, esp::kNominalPm);
    EXPECT_EQ(c.samples[k].y.H_m, c.samples[k].y_true.H_m);  // no noise by default
  }
  const auto ss = esp::SolveSteadyState(model, {37.5, 0.44});
  ASSERT_TRUE(ss.IsSolutionUsable());
  EXPECT_NEAR(c.samples[0].y.H_m, ss.y.H_m, 1e-9);
  EXPECT_NEAR(c.samples[0].y.qc_m3h, ss.y.qc_m3h, 1e-9);
}

TEST(NarxCampaign, OutputsAfterALongHoldAreTheSteadyStateOfThatHoldsInput) {
  // Physical check of the record convention: row k's outputs are produced by row k-1's input.
  // After a hold of >= 120 samples (1 h, many level time constants) the output at the first row
  // of the next segment must equal the steady state of the held level, not of the new one.
  const esp::Model model;
  const Campaign c = RunCampaign(model, Small("single", 3000, 4));
  ASSERT_TRUE(c.summary.IsSolutionUsable()) << c.summary.message;
  int checked = 0;
  const auto& segs = c.excitation.segments;
  for (size_t i = 0; i + 1 < segs.size(); ++i) {
    if (segs[i].length < 120) continue;
    const int k = segs[i + 1].start;
    const auto ss = esp::SolveSteadyState(model, segs[i].u);
    ASSERT_TRUE(ss.IsSolutionUsable());
    EXPECT_NEAR(c.samples[k].y.H_m, ss.y.H_m, 1e-3 * ss.y.H_m) << "segment " << i;
    EXPECT_NEAR(c.samples[k].y.qc_m3h, ss.y.qc_m3h, 1e-3 * ss.y.qc_m3h) << "segment " << i;
    EXPECT_EQ(c.samples[k].u.f_Hz, segs[i + 1].u.f_Hz);
    ++checked;
  }
  EXPECT_GE(checked, 3);
}

TEST(NarxCampaign, SameSeedSameDataOtherSeedOtherData) {
  const esp::Model model;
  const std::string a = CampaignCsv(RunCampaign(model, Small("zone1", 400, 7)));
  const std::string b = CampaignCsv(RunCampaign(model, Small("zone1", 400, 7)));
  const std::string c = CampaignCsv(RunCampaign(model, Small("zone1", 400, 8)));
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  // The campaign name is part of the stream: zone1 and zone2 share the f range 45-60 Hz, so
  // the same stream would give them the same f levels.
  const auto z1 = RunCampaign(model, Small("zone1", 50)).excitation.segments;
  const auto z2 = RunCampaign(model, Small("zone2", 50)).excitation.segments;
  EXPECT_NE(z1[0].u.f_Hz, z2[0].u.f_Hz);
}

TEST(NarxCampaign, ParallelRunsMatchSerialRunsForAnyThreadCount) {
  const esp::Model model;
  std::vector<CampaignOptions> all;
  for (const auto& name : DefaultCampaignNames()) all.push_back(Small(name, 300, 5));
  const auto one = RunCampaigns(model, all, 1);
  const auto two = RunCampaigns(model, all, 2);
  ASSERT_EQ(one.size(), 5u);
  for (size_t i = 0; i < all.size(); ++i) {
    ASSERT_TRUE(one[i].summary.IsSolutionUsable());
    EXPECT_EQ(CampaignCsv(one[i]), CampaignCsv(two[i]));
    EXPECT_EQ(CampaignJson(one[i]), CampaignJson(two[i]));
  }
  // A campaign alone equals the same campaign run alongside the others.
  EXPECT_EQ(CampaignCsv(RunCampaign(model, all[3])), CampaignCsv(one[3]));
}

TEST(NarxCampaign, NoiseHasTheRequestedSpreadAndKeepsTheTrueOutputs) {
  const esp::Model model;
  CampaignOptions o = Small("zone4", 4000);
  o.noise.enabled = true;
  o.noise.sigma_H_m = 0.2;
  o.noise.sigma_qc_m3h = 0.05;
  const Campaign noisy = RunCampaign(model, o);
  o.noise.enabled = false;
  const Campaign clean = RunCampaign(model, o);
  ASSERT_TRUE(noisy.summary.IsSolutionUsable());
  double s2H = 0, s2q = 0;
  for (size_t k = 0; k < noisy.samples.size(); ++k) {
    const auto& r = noisy.samples[k];
    EXPECT_EQ(r.y_true.H_m, clean.samples[k].y.H_m);  // noise does not feed back into the plant
    EXPECT_EQ(r.y.p_c_Pa, r.y_true.p_c_Pa);           // only H and q_c are noisy
    s2H += std::pow(r.y.H_m - r.y_true.H_m, 2);
    s2q += std::pow(r.y.qc_m3h - r.y_true.qc_m3h, 2);
  }
  const double n = static_cast<double>(noisy.samples.size());
  // 4000 draws: the sample standard deviation is within about 3 % (2 sigma) of the true one.
  EXPECT_NEAR(std::sqrt(s2H / n), 0.2, 0.2 * 0.05);
  EXPECT_NEAR(std::sqrt(s2q / n), 0.05, 0.05 * 0.05);
  const std::string csv = CampaignCsv(noisy);
  EXPECT_NE(csv.substr(0, csv.find('\n')).find("H_true_m,qc_true_m3h"), std::string::npos);
}

TEST(NarxCampaign, SlowDisturbancesStayInRangeAndMoveSlowly) {
  const esp::Model model;
  CampaignOptions o = Small("single", 1500);
  o.disturbances.mode = DisturbanceMode::kSlowRandom;
  o.disturbances.period_samples = 100;
  const Campaign c = RunCampaign(model, o);
  ASSERT_TRUE(c.summary.IsSolutionUsable()) << c.summary.message;
  const auto& dc = o.disturbances;
  double lo = 1e300, hi = -1e300;
  for (size_t k = 0; k < c.samples.size(); ++k) {
    const auto& d = c.samples[k].d;
    EXPECT_GE(d.pm_Pa, dc.pm_min_Pa - 1e-9);
    EXPECT_LE(d.pm_Pa, dc.pm_max_Pa + 1e-9);
    EXPECT_GE(d.pr_Pa, dc.pr_min_Pa - 1e-9);
    EXPECT_LE(d.pr_Pa, dc.pr_max_Pa + 1e-9);
    if (k > 0) {
      // Linear between knots 100 samples apart: a step is at most range / period.
      EXPECT_LE(std::abs(d.pm_Pa - c.samples[k - 1].d.pm_Pa),
                (dc.pm_max_Pa - dc.pm_min_Pa) / 100 + 1e-6);
    }
    lo = std::min(lo, d.pr_Pa);
    hi = std::max(hi, d.pr_Pa);
  }
  EXPECT_GT(hi - lo, 0.1 * (dc.pr_max_Pa - dc.pr_min_Pa));
}

TEST(NarxCampaign, InvalidOptionsGiveAStatusNotAThrow) {
  const esp::Model model;
  CampaignOptions o = Small("zone1");
  o.excitation.hold_max_samples = 0;
  const Campaign c = RunCampaign(model, o);
  EXPECT_EQ(c.summary.status, CampaignStatus::kInvalidOptions);
  EXPECT_NE(c.summary.message.find("hold"), std::string::npos);
  o = Small("zone1");
  o.name = "bad name!";
  EXPECT_FALSE(o.IsValid(nullptr));
  EXPECT_EQ(RunCampaign(model, o).summary.status, CampaignStatus::kInvalidOptions);
  EXPECT_EQ(CampaignSummary().status, CampaignStatus::kNotRun);
}

TEST(NarxCampaign, MetadataDescribesTheRun) {
  const esp::Model model;
  CampaignOptions o = Small("zone2", 100, 17);
  const auto j = CampaignJson(RunCampaign(model, o));
  EXPECT_EQ(j["schema"], kCampaignSchema);
  EXPECT_EQ(j["schema_version"], kCampaignSchemaVersion);
  EXPECT_EQ(j["rng"], kRngName);
  EXPECT_EQ(j["campaign"], "zone2");
  EXPECT_EQ(j["seed"], 17);
  EXPECT_EQ(j["num_samples"], 100);
  EXPECT_EQ(j["box"]["zc_min"], 0.30);
  EXPECT_EQ(j["input_timing"], "from_sample");
  EXPECT_EQ(j["generator"]["hold_max_samples"], 150);
  EXPECT_EQ(j["columns"].size(), 12u);
}

TEST(NarxCampaign, CsvWriterRefusesNonFiniteValues) {
  const esp::Model model;
  Campaign c = RunCampaign(model, Small("zone1", 50, 7));
  ASSERT_EQ(c.samples.size(), 50u);
  c.samples[4].y.H_m = std::numeric_limits<double>::infinity();
  try {
    CampaignCsv(c);
    FAIL() << "an inf was written";
  } catch (const srmpc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("data row 5, column 'H_m'"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace srmpc::narx
