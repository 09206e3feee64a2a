// The manifest rules (selection/manifest_build.h): the skeleton, the nominal and alternate rules on
// fronts built so that the documented choice is known, and `srmpc manifest build` on ten tiny
// fronts and data sets whose exact law is known.
#include <cmath>

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "front_fixtures.h"
#include "srmpc/common/error.h"
#include "srmpc/narx/manifest.h"
#include "srmpc/selection/manifest_build.h"

namespace srmpc::selection {
using namespace srmpc::rnmpc;  // NOLINT: the tests build controllers and scenarios
namespace {

using namespace srmpc::narx::test;
using srmpc::rnmpc::test::Front;
using srmpc::rnmpc::test::WriteDataset;
namespace fs = std::filesystem;

TEST(ManifestBuild, SkeletonReplacesNumbers) {
  // The regular expression \(?-?[0-9][0-9.e+-]*\)? (also the digits of the lag suffixes).
  EXPECT_EQ(Skeleton("H_t1 + 0.5 * f_t0"), "H_tc + c * f_tc");
  EXPECT_EQ(Skeleton("(-2.5e-3) * zc_t0"), "c * zc_tc");
  EXPECT_EQ(Skeleton("H_t1 + 0.25 * f_t0"), Skeleton("H_t1 + 7 * f_t0"));
  // A "(" or "-" not followed by a digit stays; a number's closing ")" goes with it.
  EXPECT_EQ(Skeleton("(f_t0 - 3) * -x"), "(f_tc - c * -x");
  EXPECT_EQ(Skeleton("exp(-(1.5e+2))"), "exp(-c)");
}

TEST(ManifestBuild, NominalIsTheBestFreeRunNearTheLowestLoss) {
  // Losses: c3 0.010, c4 0.0095, c5 0.009 are within 1.5 x 0.009; c7 has the best free run but
  // a loss of 0.5. Among c3..c5 the free runs 0.1, 0.1, 2.0: c3 and c4 tie, the lower complexity
  // c3 wins.
  const sr::ParetoFront f =
      Front("H", {V(0), V(0), V(0), V(0), V(0)}, {1, 3, 4, 5, 7}, {1.0, 0.010, 0.0095, 0.009, 0.5});
  const std::vector<double> nrmse = {50, 0.1, 0.1, 2.0, 0.0};
  EXPECT_EQ(NominalMember(f, [&](int i) { return nrmse[i]; }, {}), 1);
  ManifestBuildOptions wide;
  wide.nominal_loss_ratio = 100;  // now c7 qualifies and its free run is the best
  EXPECT_EQ(NominalMember(
                f, [&](int i) { return nrmse[i]; }, wide),
            4);
}

TEST(ManifestBuild, AlternatesDifferInStructureAndStayWithinTheLimits) {
  // idx 0: the nominal 0.5 H + f (c3, loss 0.01). Alternates need complexity >= 7, loss <=
  // 0.05, free run <= 5 %, another skeleton and complexity: idx 2 (c8) yes; idx 3 (c9) has the
  // nominal's skeleton; idx 4 (c10) a 9 % free run; idx 5 (c11) yes; idx 6 (c12) loss 0.06.
  // In memory only, with free labels (the rule reads them): padding the members to their labels
  // would change their skeletons, which is what this test is about.
  const std::vector<sr::Expression> members = {Add(Mul(C(0.5), V(0)), V(1)),
                                               V(0),
                                               Mul(Add(V(0), Mul(C(2.0), V(1))), C(0.5)),
                                               Add(Mul(C(0.49), V(0)), V(1)),
                                               Sub(V(0), Mul(C(0.1), V(1))),
                                               Add(V(1), Div(V(0), C(2.0))),
                                               Sin(V(0))};
  sr::ParetoFront f =
      Front("H", members, {3, 5, 8, 9, 10, 11, 12}, {0.01, 0.005, 0.02, 0.03, 0.04, 0.045, 0.06});
  for (std::size_t i = 0; i < members.size(); ++i) f.members[i].expr = members[i];
  const std::vector<double> nrmse = {0.1, 1, 1, 1, 9, 2, 0};
  const auto fn = [&](int i) { return nrmse[i]; };
  std::vector<std::string> warnings;
  EXPECT_EQ(AlternateMembers(f, 0, fn, {}, "f.json", &warnings), (std::vector<int>{2, 5}));
  EXPECT_TRUE(warnings.empty());
  // Three wanted: the first pass finds two, the second (no limits) adds idx 4 with a warning.
  ManifestBuildOptions three;
  three.alternates = 3;
  EXPECT_EQ(AlternateMembers(f, 0, fn, three, "f.json", &warnings), (std::vector<int>{2, 5, 4}));
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("f.json"), std::string::npos);
  ManifestBuildOptions five;
  five.alternates = 5;
  EXPECT_THROW(AlternateMembers(f, 0, fn, five, "f.json", nullptr), Error);
}

// Ten fronts and data sets over y(t) = 0.5 y(t-1) + f(t), each member with as many nodes as its
// label says (they are written and read back): c1 y_t1 (loss 1), c5 the law (0.010), c7 the
// law + 3 (0.009, the lowest loss but a free-run offset of 6 on outputs of 0..10), c9
// (y_t1 + 2 f) / 2 padded with "+ 0" and c11 f + y_t1 / 2 padded (the law in other structures,
// losses 0.02 and 0.045).
void WriteTinyModels(const fs::path& dir) {
  for (const char* c : {"single", "zone1", "zone2", "zone3", "zone4"}) {
    for (const std::string out : {"H", "qc"}) {
      const fs::path front = dir / "fronts" / (std::string(c) + "_" + out + ".json");
      fs::create_directories(front.parent_path());
      sr::WriteFront(
          front,
          Front(out,
                {V(0), Add(Mul(C(0.5), V(0)), V(1)), Add(Add(Mul(C(0.5), V(0)), V(1)), C(3.0)),
                 Mul(Add(V(0), Mul(C(2.0), V(1))), C(0.5)), Add(V(1), Div(V(0), C(2.0)))},
                {1, 5, 7, 9, 11}, {1.0, 0.010, 0.009, 0.02, 0.045}));
      std::vector<std::vector<double>> rows;
      double y = 1.0;
      for (int t = 0; t < 40; ++t) {
        const double f = std::sin(0.7 * t) + (t % 5);
        const double next = 0.5 * y + f;
        rows.push_back({next, y, f});
        y = next;
      }
      WriteDataset(dir / "ds" / c / out, out, {out + "_t0", out + "_t1", "f_t0"}, rows, 20, 10);
    }
  }
}

TEST(ManifestBuild, BuildsTheManifestByTheRules) {
  srmpc::test::TempDir t;
  WriteTinyModels(t.path());
  const fs::path out = t / "manifest.json";
  const ManifestBuildResult r = BuildManifest(t / "fronts", t / "ds", out);
  EXPECT_TRUE(r.warnings.empty());
  const narx::ModelsManifest& m = r.manifest;
  const auto cx = [&](const std::string& pair, const std::string& o) {
    return m.pairs.at(pair).models.at(o).select.value;
  };
  for (const std::string o : {"H", "qc"}) {
    EXPECT_EQ(cx("single_nominal", o), 5);
    EXPECT_EQ(cx("single_alt1", o), 9);
    EXPECT_EQ(cx("single_alt2", o), 11);
    for (int z = 1; z <= 4; ++z) EXPECT_EQ(cx("zone" + std::to_string(z), o), 5);
  }
  EXPECT_EQ(m.pairs.at("zone3").zone, 3);
  EXPECT_EQ(m.pairs.at("single_alt1").models.at("qc").front, "fronts/single_qc.json");
  EXPECT_EQ(m.controllers.at("RNMPC_SZ").constraints,
            (std::vector<std::string>{"single_nominal", "single_alt1", "single_alt2"}));
  EXPECT_EQ(m.controllers.at("RNMPC_MZ").zones.at(4), "zone4");
  // The file the CLI writes loads and holds the same choice.
  const auto run =
      srmpc::test::RunSrmpc({"manifest", "build", "--fronts", (t / "fronts").string(), "--datasets",
                             (t / "ds").string(), "--out", out.string(), "--json"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const narx::ModelsManifest back = narx::ReadManifest(out);
  EXPECT_EQ(narx::ManifestToJson(back), narx::ManifestToJson(m));
  EXPECT_EQ(nlohmann::json::parse(run.out)["single_alt2"]["H"], 11);
}

// The zone rule. Law y(t) = 0.5 y(t-1) + f(t); each zone front has two near-laws: B (c13) adds
// 0.002 f^3, D (c11) adds 0.002 f^2. On the zone's data (f in [0, 1]) B is the closer one (f^3 <=
// f^2), so the nominal rule (best free run) takes B; on the single-zone data (f in [0, 5], the
// whole envelope) B errs by up to 0.25 per step and D by 0.05, and D's in-zone loss is within
// 3x B's (the ratio of the means of f^4 and f^6 over the validation rows is about 1.23; 7/5 for
// f uniform on [0, 1]), so the extrapolation rule takes D.
void WriteZoneRuleModels(const fs::path& dir) {
  WriteTinyModels(dir);
  const sr::Expression law = Add(Mul(C(0.5), V(0)), V(1));
  const sr::Expression b = Add(law, Mul(C(0.002), Mul(V(1), Mul(V(1), V(1)))));
  const sr::Expression d = Add(law, Mul(C(0.002), Mul(V(1), V(1))));
  for (const char* c : {"single", "zone1", "zone2", "zone3", "zone4"}) {
    const bool zone = std::string(c) != "single";
    const double amplitude = zone ? 0.5 : 2.5;  // f in [0, 1] in a zone, [0, 5] in single
    for (const std::string out : {"H", "qc"}) {
      if (zone) {
        sr::WriteFront(dir / "fronts" / (std::string(c) + "_" + out + ".json"),
                       Front(out, {V(0), d, b}, {1, 11, 13}, {1.0, 0.0012, 0.001}));
      }
      std::vector<std::vector<double>> rows;
      double y = 1.0;
      for (int t = 0; t < 60; ++t) {
        const double f = amplitude * (1.0 + std::sin(0.7 * t));
        const double next = 0.5 * y + f;
        rows.push_back({next, y, f});
        y = next;
      }
      WriteDataset(dir / "ds" / c / out, out, {out + "_t0", out + "_t1", "f_t0"}, rows, 30, 20);
    }
  }
}

TEST(ManifestBuild, ZoneMembersByTheExtrapolationRule) {
  srmpc::test::TempDir t;
  WriteZoneRuleModels(t.path());
  const auto zone_complexity = [&](const ManifestBuildOptions& o) {
    const ManifestBuildResult r = BuildManifest(t / "fronts", t / "ds", t / "m.json", o);
    std::vector<int> c;
    for (int z = 1; z <= 4; ++z) {
      for (const std::string out : {"H", "qc"})
        c.push_back(r.manifest.pairs.at("zone" + std::to_string(z)).models.at(out).select.value);
    }
    return c;
  };
  ManifestBuildOptions free_run;
  free_run.zone_rule = "free-run";
  EXPECT_EQ(zone_complexity(free_run), std::vector<int>(8, 13));
  EXPECT_EQ(zone_complexity({}), std::vector<int>(8, 11));  // the default rule
  // A loss window below D's in-zone loss ratio leaves only B (and y_t1, whose free run fails).
  ManifestBuildOptions narrow;
  narrow.extrapolation.loss_window = 1.1;
  EXPECT_EQ(zone_complexity(narrow), std::vector<int>(8, 13));
  // The CLI's flag: an unknown rule is a usage error; free-run gives the nominal rule's pick.
  const auto run = [&](const std::string& rule) {
    return srmpc::test::RunSrmpc({"manifest", "build", "--fronts", (t / "fronts").string(),
                                  "--datasets", (t / "ds").string(), "--out",
                                  (t / "cli.json").string(), "--json", "--zone-rule", rule});
  };
  EXPECT_EQ(run("closest").exit_code, 2);
  const auto r = run("free-run");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["zone2"]["qc"], 13);
}

TEST(ManifestBuild, CliErrors) {
  srmpc::test::TempDir t;
  WriteTinyModels(t.path());
  fs::remove(t / "fronts/zone2_qc.json");
  const fs::path out = t / "manifest.json";
  const auto r = srmpc::test::RunSrmpc({"manifest", "build", "--fronts", (t / "fronts").string(),
                                        "--datasets", (t / "ds").string(), "--out", out.string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("zone2_qc.json"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(
      srmpc::test::RunSrmpc({"manifest", "build", "--fronts", (t / "fronts").string()}).exit_code,
      2);
  EXPECT_EQ(srmpc::test::RunSrmpc({"manifest", "frobnicate"}).exit_code, 2);
  EXPECT_EQ(srmpc::test::RunSrmpc({"manifest", "build", "--fronts", "a", "--datasets", "b", "--out",
                                   "c", "--nominal-loss-ratio", "0.5"})
                .exit_code,
            2);
}

}  // namespace
}  // namespace srmpc::selection
