// Choosing constraint members from the fronts by band coverage (selection/ensemble_cover.h): the
// coverage count on hand-built cases, the k-step free run's feedback, the greedy rule's picks on
// a synthetic case built so the documented choice is known, the written manifest loading in the
// controllers, and the CLI on tiny files.
#include <cmath>
#include <fstream>
#include <functional>
#include <utility>

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "front_fixtures.h"
#include "srmpc/common/error.h"
#include "srmpc/narx/manifest.h"
#include "srmpc/rnmpc/controllers.h"
#include "srmpc/rnmpc/robustness.h"
#include "srmpc/rnmpc/scenario.h"
#include "srmpc/selection/ensemble_cover.h"

namespace srmpc::selection {
using namespace srmpc::rnmpc;  // NOLINT: the tests build controllers and scenarios
namespace {

using namespace srmpc::narx::test;
using srmpc::rnmpc::test::Front;
using srmpc::rnmpc::test::WriteDataset;
namespace fs = std::filesystem;

Bits NearBits(const std::vector<int>& flags) {
  Bits b((flags.size() + 63) / 64, 0);
  for (std::size_t i = 0; i < flags.size(); ++i) {
    if (flags[i]) b[i / 64] |= std::uint64_t{1} << (i % 64);
  }
  return b;
}

// A series output "H" with columns H_t1, f_t0 whose measured H is `y` (H_t1 = the previous y).
CoverSeries::Output SeriesH(const std::vector<double>& y) {
  CoverSeries::Output o;
  o.name = "H";
  o.columns = {"H_t1", "f_t0"};
  for (std::size_t r = 0; r < y.size(); ++r) {
    o.rows.push_back({r == 0 ? y[0] : y[r - 1], 45.0});
    o.measured.push_back(y[r]);
  }
  return o;
}

narx::NarxModel Model(const sr::Expression& e) {
  const sr::ParetoFront f = Front("H", {e}, {1}, {1.0});
  return narx::NarxModel::FromFront(f, 0, "test");
}

TEST(EnsembleCover, TwoConstantModelsCoverWhatLiesBetweenThem) {
  // Two constant models, 1 and 3, and outputs 0..4: the band [1, 3] holds 1, 2, 3 (bounds
  // included): 3 of 5; near-limit samples 2 and 3 are both inside; alone each holds only the
  // sample equal to it. The predictions go through the model runtime's k-step free run.
  const std::vector<double> y = {0, 1, 2, 3, 4};
  const CoverSeries::Output s = SeriesH(y);
  const std::vector<double> p1 = KStepFreeRun(Model(C(1.0)), s, 1);
  const std::vector<double> p3 = KStepFreeRun(Model(C(3.0)), s, 1);
  ASSERT_EQ(p1.size(), 5u);
  const std::vector<MemberSides> sides = {Sides(p1, y), Sides(p3, y)};
  const Bits near = NearBits({0, 0, 1, 1, 0});
  const Coverage both = BandCoverage(sides, {0, 1}, near, 5);
  EXPECT_EQ(both.covered, 3);
  EXPECT_DOUBLE_EQ(both.all(), 0.6);
  EXPECT_EQ(both.near_samples, 2);
  EXPECT_EQ(both.near_covered, 2);
  EXPECT_DOUBLE_EQ(both.near(), 1.0);
  EXPECT_EQ(BandCoverage(sides, {0}, near, 5).covered, 1);
  EXPECT_EQ(BandCoverage(sides, {1}, near, 5).covered, 1);
  // No sample near a limit: the near-limit coverage is the overall one.
  EXPECT_DOUBLE_EQ(BandCoverage(sides, {0, 1}, NearBits({0, 0, 0, 0, 0}), 5).near(), 0.6);
}

TEST(EnsembleCover, NonFiniteAndLargeSampleCounts) {
  // A NaN prediction is on neither side: never covered. 130 samples span three words.
  std::vector<double> y(130), lo(130), hi(130);
  for (int i = 0; i < 130; ++i) {
    y[i] = i;
    lo[i] = i - 1;
    hi[i] = i % 2 ? NAN : i + 1;
  }
  const std::vector<MemberSides> sides = {Sides(lo, y), Sides(hi, y)};
  EXPECT_EQ(BandCoverage(sides, {0, 1}, Bits(3, 0), 130).covered, 65);
}

TEST(EnsembleCover, FreeRunFeedsBackItsOwnPredictions) {
  // H(t) = H(t-1) + 1 from the measured start: over a window from row r the prediction at step
  // j is y[r - 1] + 1 + j, whatever the later measurements are.
  const std::vector<double> y = {10, 20, 15, 30, 12, 40};
  const CoverSeries::Output s = SeriesH(y);
  const int k = 3;
  const std::vector<double> p = KStepFreeRun(Model(Add(V(0), C(1.0))), s, k);
  ASSERT_EQ(p.size(), static_cast<std::size_t>((6 - k + 1) * k));
  for (int r = 0; r + k <= 6; ++r) {
    const double start = r == 0 ? y[0] : y[r - 1];
    for (int j = 0; j < k; ++j)
      EXPECT_DOUBLE_EQ(p[r * k + j], start + 1 + j) << "r " << r << " j " << j;
  }
}

TEST(EnsembleCover, GreedyPicksTheDocumentedSet) {
  // Ten samples y = 0..9. The nominal (0) is always below; candidates: 1 above on 0..5
  // (complexity 5), 2 above on 0..7 (complexity 9), 3 the same as 2 with complexity 4, 4 above on
  // 8..9 (complexity 7), 5 above everywhere but not eligible. The rule: first the largest gain,
  // 0..7, where 3 beats 2 on complexity; then 4 completes the band (target met, stop).
  std::vector<double> y(10);
  for (int i = 0; i < 10; ++i) y[i] = i;
  const auto above_on = [&](int from, int to) {
    std::vector<double> p(10);
    for (int i = 0; i < 10; ++i) p[i] = i >= from && i <= to ? y[i] + 1 : y[i] - 1;
    return p;
  };
  std::vector<double> nominal(10);
  for (int i = 0; i < 10; ++i) nominal[i] = y[i] - 0.5;
  const std::vector<MemberSides> sides = {Sides(nominal, y),        Sides(above_on(0, 5), y),
                                          Sides(above_on(0, 7), y), Sides(above_on(0, 7), y),
                                          Sides(above_on(8, 9), y), Sides(above_on(0, 9), y)};
  const std::vector<int> complexity = {20, 5, 9, 4, 7, 3};
  const std::vector<char> eligible = {1, 1, 1, 1, 1, 0};
  FrontCoverOptions o;
  o.max_models = 4;
  o.target = 0.95;
  const Bits near(1, 0);
  const std::vector<CoverPick> picks = GreedyCover(sides, complexity, eligible, 0, near, 10, o);
  ASSERT_EQ(picks.size(), 3u);
  EXPECT_EQ(picks[0].candidate, 0);
  EXPECT_EQ(picks[0].coverage.covered, 0);
  EXPECT_EQ(picks[1].candidate, 3);
  EXPECT_EQ(picks[1].coverage.covered, 8);
  EXPECT_EQ(picks[2].candidate, 4);
  EXPECT_EQ(picks[2].coverage.covered, 10);
  // At most two members: the nominal and the largest gain.
  o.max_models = 2;
  const auto two = GreedyCover(sides, complexity, eligible, 0, near, 10, o);
  ASSERT_EQ(two.size(), 2u);
  EXPECT_EQ(two[1].candidate, 3);
  // Nothing eligible but the nominal: the nominal alone.
  EXPECT_EQ(GreedyCover(sides, complexity, std::vector<char>(6, 0), 0, near, 10, o).size(), 1u);
}

TEST(EnsembleCover, OptionsAreChecked) {
  FrontCoverOptions o;
  std::string error;
  EXPECT_TRUE(o.IsValid(&error));
  o.target = 1.5;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("target"), std::string::npos);
  o = FrontCoverOptions();
  o.horizon = 0;
  EXPECT_FALSE(o.IsValid(&error));
}

// Tiny inputs on disk: fronts/single_{H,qc}.json, a base manifest, and one validation series
// whose H alternates 50, 51 and whose q_c is constant 2.
struct TinyCase {
  srmpc::test::TempDir dir;
  TinyCase() {
    fs::create_directories(dir / "models/fronts");
    // H members: 50.5 (the nominal, complexity 1), 49 (2), 52 (3), 40 (4).
    sr::WriteFront(
        dir / "models/fronts/single_H.json",
        Front("H", {C(50.5), C(49.0), C(52.0), C(40.0)}, {1, 2, 3, 4}, {0.1, 0.2, 0.3, 0.4}));
    sr::WriteFront(dir / "models/fronts/single_qc.json", Front("qc", {C(2.0)}, {1}, {0.1}));
    std::ofstream(dir / "models/manifest.json") << R"({
      "schema": "srmpc.models_manifest", "schema_version": 1, "inputs": ["f", "zc"], "outputs": ["H", "qc"],
      "pairs": {"single_nominal": {"H": {"front": "fronts/single_H.json", "select": {"complexity": 1}},
                                   "qc": {"front": "fronts/single_qc.json", "select": {"complexity": 1}}}},
      "controllers": {"NMPC_SRM": {"nominal": "single_nominal", "constraints": ["single_nominal"]},
                      "RNMPC_SZ": {"nominal": "single_nominal", "constraints": ["single_nominal"]},
                      "RNMPC_MZ": {"zones": {"1": "single_nominal"}}}})";
    std::vector<std::vector<double>> h, q;
    for (int r = 0; r < 20; ++r) {
      h.push_back({50.0 + r % 2, 50.0 + (r + 1) % 2, 45.0});
      q.push_back({2.0, 2.0, 45.0});
    }
    WriteDataset(dir / "val/plant0/H", "H", {"H_t0", "H_t1", "f_t0"}, h, 10, 5);
    WriteDataset(dir / "val/plant0/qc", "qc", {"qc_t0", "qc_t1", "f_t0"}, q, 10, 5);
  }
};

// The validation series' dataset.json is read through JsonReader: one bad field fails naming
// the file and the field's path.
TEST(EnsembleCover, BadDatasetJsonFieldIsNamedWithItsPath) {
  TinyCase t;
  const fs::path meta_path = t.dir / "val/plant0/H/dataset.json";
  const std::string text = srmpc::test::ReadFile(meta_path);
  const std::vector<std::pair<std::function<void(nlohmann::json*)>, std::string>> cases = {
      {[](nlohmann::json* m) { (*m)["target_output"] = "qc"; }, "target_output: must be \"H\""},
      {[](nlohmann::json* m) { (*m)["columns"][0]["role"] = 1; }, "columns[0].role: must be"},
      {[](nlohmann::json* m) { (*m)["lags"]["first_target_sample"] = -1; },
       "lags.first_target_sample: must be"},
      {[](nlohmann::json* m) { (*m)["split"]["method"] = "stratified"; },
       "split.method: must be \"chrono\""},
  };
  for (const auto& [spoil, expected] : cases) {
    nlohmann::json meta = nlohmann::json::parse(text);
    spoil(&meta);
    std::ofstream(meta_path) << meta.dump();
    const std::string m = srmpc::test::ErrorMessage([&] {
      ReadCoverSeries(t.dir / "val/plant0", {"H", "qc"}, FrontCoverOptions{});
    });
    EXPECT_EQ(m.rfind(meta_path.string() + ": " + expected, 0), 0u) << m;
  }
}

TEST(EnsembleCover, SelectionFromFrontsAndTheManifestItWrites) {
  TinyCase t;
  const narx::ModelsManifest base = narx::ReadManifest(t.dir / "models/manifest.json");
  FrontCoverOptions o;
  o.horizon = 2;
  o.max_models = 3;
  o.min_complexity = 1;
  o.max_member_nrmse = 500;  // 40 is about 10.5 m off a 1 m range: not eligible
  const std::vector<CoverSeries> series = {ReadCoverSeries(t.dir / "val/plant0", base.outputs, o)};
  // The fixture's members are constants: by default none is eligible (its rows would constrain
  // no move) and the selection keeps the nominal alone.
  const FrontCoverResult refused =
      SelectFromFronts(base, {t.dir / "models/fronts/single_H.json"}, series, o);
  ASSERT_EQ(refused.outputs[0].picks.size(), 1u);
  for (const auto& c : refused.outputs[0].candidates) EXPECT_FALSE(c.depends_on_inputs);
  for (const auto& c : refused.outputs[0].candidates) EXPECT_FALSE(c.eligible);
  o.require_inputs = false;
  const FrontCoverResult r =
      SelectFromFronts(base, {t.dir / "models/fronts/single_H.json"}, series, o);
  ASSERT_EQ(r.outputs.size(), 2u);
  // 19 windows of 2 steps; half the samples are 50, half 51.
  EXPECT_EQ(r.samples, 38);
  const OutputCover& h = r.outputs[0];
  ASSERT_EQ(h.picks.size(), 3u);
  EXPECT_EQ(h.candidates[h.picks[0].candidate].complexity, 1);
  EXPECT_TRUE(h.candidates[h.picks[0].candidate].nominal);
  EXPECT_EQ(h.candidates[h.picks[1].candidate].complexity, 2);  // ties with 3: lower complexity
  EXPECT_DOUBLE_EQ(h.picks[1].coverage.all(), 0.5);
  EXPECT_EQ(h.candidates[h.picks[2].candidate].complexity, 3);
  EXPECT_DOUBLE_EQ(h.picks[2].coverage.all(), 1.0);
  EXPECT_TRUE(h.target_met);
  EXPECT_NEAR(h.candidates[3].nrmse, 100.0 * std::sqrt(110.5), 1e-9);  // mean of 10^2 and 11^2
  EXPECT_FALSE(h.candidates[3].eligible);
  // q_c: the constant nominal equals the measurement, so it covers alone.
  ASSERT_EQ(r.outputs[1].picks.size(), 1u);
  EXPECT_DOUBLE_EQ(r.outputs[1].picks[0].coverage.all(), 1.0);

  // The manifest, written elsewhere, loads and names the picks; RNMPC_SZ:RNMPC_SEL builds the
  // controller from it.
  fs::create_directories(t.dir / "out");
  const fs::path out = t.dir / "out/selected.json";
  narx::WriteManifest(out, WithSelectedEnsemble(base, r, out));
  const narx::ModelsManifest m = narx::ReadManifest(out);
  ASSERT_TRUE(m.controllers.count(kSelectedEntry));
  EXPECT_EQ(m.controllers.at(kSelectedEntry).constraints,
            (std::vector<std::string>{"single_nominal", "selected_1", "selected_2"}));
  EXPECT_EQ(m.pairs.at("selected_1").models.at("H").front, "../models/fronts/single_H.json");
  EXPECT_EQ(m.pairs.at("selected_1").models.at("H").select.value, 2);
  EXPECT_EQ(m.pairs.at("selected_2").models.at("H").select.value, 3);
  EXPECT_EQ(m.pairs.at("selected_2").models.at("qc").select.value, 1);  // q_c keeps its nominal
  EXPECT_EQ(m.controllers.at("RNMPC_SZ").constraints, base.controllers.at("RNMPC_SZ").constraints);
  EXPECT_EQ(narx::LoadPair(m, "selected_2").num_outputs(), 2);
  const esp::Model plant;
  const ScenarioSpec spec = LoadScenario("1", "");
  const Controller c = MakeController(plant, spec, ParseControllerSpec("RNMPC_SZ:RNMPC_SEL"), &m);
  EXPECT_EQ(c.model_names,
            (std::vector<std::string>{"single_nominal", "selected_1", "selected_2"}));
  // The zone-scheduled variant: RNMPC_MZ's zones, the selected pairs as extra constraints.
  EXPECT_EQ(m.controllers.at(kSelectedZonesEntry).zones, base.controllers.at("RNMPC_MZ").zones);
  EXPECT_EQ(m.controllers.at(kSelectedZonesEntry).constraints,
            (std::vector<std::string>{"selected_1", "selected_2"}));
  // Selecting again from the written manifest replaces the selection instead of adding to it.
  const narx::ModelsManifest again = WithSelectedEnsemble(m, r, out);
  EXPECT_EQ(again.pairs.size(), m.pairs.size());
}

TEST(EnsembleCover, ShippedSelectionLoadsInBothControllers) {
  // models/manifest_selected.json: RNMPC_MZ:RNMPC_SEL_MZ adds the selected pairs, constrained,
  // after the zone pairs; plain RNMPC_MZ on the same file has none of them.
  const narx::ModelsManifest m =
      narx::ReadManifest(fs::path(SRMPC_SOURCE_DIR) / "models" / "manifest_selected.json");
  const std::vector<std::string>& sel = m.controllers.at(kSelectedEntry).constraints;
  ASSERT_GE(sel.size(), 2u);
  const esp::Model plant;
  const ScenarioSpec spec = LoadScenario("1", "");
  ControllerConfig cfg = ParseControllerSpec("RNMPC_MZ:RNMPC_SEL_MZ");
  cfg.ensemble = {1};
  const Controller c = MakeController(plant, spec, cfg, &m);
  const std::size_t extra = sel.size() - 1;
  ASSERT_GT(c.model_names.size(), extra);
  for (std::size_t i = 0; i < extra; ++i) {
    EXPECT_EQ(c.model_names[c.model_names.size() - extra + i], sel[i + 1]);
    EXPECT_TRUE(c.constrained[c.constrained.size() - extra + i]);
  }
  EXPECT_TRUE(c.constrained[0]);  // zone 1, the ensemble
  cfg.entry.clear();
  const Controller plain = MakeController(plant, spec, cfg, &m);
  EXPECT_EQ(plain.model_names.size(), c.model_names.size() - extra);
  const Controller sz = MakeController(plant, spec, ParseControllerSpec("RNMPC_SZ:RNMPC_SEL"), &m);
  EXPECT_EQ(sz.model_names, sel);
}

TEST(EnsembleCover, ControllerSpecs) {
  EXPECT_EQ(ParseControllerSpec("RNMPC_SZ").entry, "");
  const ControllerConfig c = ParseControllerSpec("RNMPC_SZ:RNMPC_SEL");
  EXPECT_EQ(c.kind, ControllerKind::kRnmpcSz);
  EXPECT_EQ(c.entry, "RNMPC_SEL");
  EXPECT_THROW(ParseControllerSpec("RNMPC_SZ:"), Error);
  EXPECT_THROW(ParseControllerSpec("NMPC_MM:X"), Error);
  EXPECT_THROW(ParseControllerSpec("FOO:X"), Error);
  // A campaign reports a manifest entry under its name.
  const auto cs = ParseCampaignControllers("NMPC_SRM,RNMPC_SZ:RNMPC_SEL,RNMPC_MZ", "1;1,2");
  ASSERT_EQ(cs.size(), 4u);
  EXPECT_EQ(cs[1].key, "RNMPC_SEL");
  EXPECT_EQ(cs[1].config.entry, "RNMPC_SEL");
  EXPECT_EQ(cs[3].key, "RNMPC_MZ_12");
}

TEST(EnsembleCoverCli, SelectsWritesAndRejectsBadInput) {
  TinyCase t;
  const std::string out = (t.dir / "selected.json").string();
  const std::vector<std::string> common = {
      "ensemble",           "select",
      "--fronts",           (t.dir / "models/fronts").string(),
      "--models",           (t.dir / "models/manifest.json").string(),
      "--horizon",          "2",
      "--min-complexity",   "1",
      "--max-member-nrmse", "500",
      "--allow-input-free"};
  auto args = common;
  for (const char* a : {"--validation", "", "--max-models", "3", "--json", "--out", ""})
    args.push_back(a);
  args[args.size() - 6] = (t.dir / "val").string();
  args.back() = out;
  const auto r = srmpc::test::RunSrmpc(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["samples"], 38);
  EXPECT_EQ(j["outputs"][0]["picks"].size(), 3u);
  EXPECT_EQ(j["outputs"][0]["picks"][1]["complexity"], 2);
  EXPECT_EQ(narx::ReadManifest(out).controllers.at("RNMPC_SEL").constraints.size(), 3u);

  // Both modes, or neither: a flag error.
  auto both = args;
  both.push_back("--campaign");
  both.push_back(t.dir.path().string());
  EXPECT_EQ(srmpc::test::RunSrmpc(both).exit_code, 2);
  // The output may not replace the manifest it extends.
  auto onto_input = common;
  for (const std::string& a : {std::string("--validation"), (t.dir / "val").string(),
                               std::string("--out"), (t.dir / "models/manifest.json").string()}) {
    onto_input.push_back(a);
  }
  const std::string before = srmpc::test::ReadFile(t.dir / "models/manifest.json");
  EXPECT_EQ(srmpc::test::RunSrmpc(onto_input).exit_code, 1);
  EXPECT_EQ(srmpc::test::ReadFile(t.dir / "models/manifest.json"), before);
  // Validation data without the q_c data set: an error naming the folder, nothing written.
  fs::remove_all(t.dir / "val/plant0/qc");
  const std::string out2 = (t.dir / "selected2.json").string();
  args.back() = out2;
  const auto bad = srmpc::test::RunSrmpc(args);
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("val"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(out2));
}

}  // namespace
}  // namespace srmpc::selection
