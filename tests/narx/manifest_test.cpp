// The models manifest: a valid file round-trips and loads pairs into predictors; every error
// path names the manifest file and the JSON path of the offending entry.
#include <fstream>
#include <functional>

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "runtime_test_util.h"
#include "srmpc/common/error.h"
#include "srmpc/narx/manifest.h"

namespace srmpc::narx {
namespace {

using namespace srmpc::narx::test;
namespace fs = std::filesystem;

const ScaleMap kScales = {
    {"H", {30.0, 12.0}}, {"qc", {2.0, 0.7}}, {"f", {45.0, 8.66}}, {"zc", {0.34, 0.14}}};

// fronts/single_H.json and fronts/single_qc.json: two members each (complexities 1 and 5).
void WriteFronts(const fs::path& dir) {
  fs::create_directories(dir / "fronts");
  sr::WriteFront(
      dir / "fronts/single_H.json",
      MakeFront({"H_t1", "f_t0"}, "H_t0", DatasetJson("H", {"H", "qc"}, {"f", "zc"}, kScales),
                {V(0), Add(V(0), Mul(C(0.1), V(1)))}));
  sr::WriteFront(
      dir / "fronts/single_qc.json",
      MakeFront({"qc_t1", "zc_t0"}, "qc_t0", DatasetJson("qc", {"H", "qc"}, {"f", "zc"}, kScales),
                {V(0), Add(V(0), Mul(C(0.2), V(1)))}));
}

nlohmann::json ValidManifest() {
  return nlohmann::json::parse(R"({
    "schema": "srmpc.models_manifest", "schema_version": 1,
    "inputs": ["f", "zc"], "outputs": ["H", "qc"],
    "pairs": {
      "single_nominal": {"H": {"front": "fronts/single_H.json", "select": {"rule": "best"}},
                         "qc": {"front": "fronts/single_qc.json", "select": {"complexity": 5}}, "zone": 0},
      "zone1": {"H": {"front": "fronts/single_H.json", "select": {"index": 0}},
                "qc": {"front": "fronts/single_qc.json"}, "zone": 1}
    },
    "controllers": {
      "NMPC_SRM": {"nominal": "single_nominal", "constraints": ["single_nominal"]},
      "RNMPC_MZ": {"zones": {"1": "zone1"}}
    }
  })");
}

void WriteJson(const fs::path& path, const nlohmann::json& j) { std::ofstream(path) << j.dump(2); }

TEST(NarxManifest, ReadsValidatesAndRoundTrips) {
  srmpc::test::TempDir dir;
  WriteFronts(dir.path());
  WriteJson(dir / "manifest.json", ValidManifest());
  const ModelsManifest m = ReadManifest(dir / "manifest.json");
  EXPECT_EQ(m.inputs, (std::vector<std::string>{"f", "zc"}));
  EXPECT_EQ(m.outputs, (std::vector<std::string>{"H", "qc"}));
  ASSERT_EQ(m.pairs.size(), 2u);
  EXPECT_EQ(m.pairs.at("zone1").zone, 1);
  EXPECT_EQ(m.pairs.at("single_nominal").models.at("qc").select.ToString(), "complexity=5");
  EXPECT_EQ(m.pairs.at("zone1").models.at("qc").select.ToString(), "rule=best");  // default
  EXPECT_EQ(m.controllers.at("NMPC_SRM").nominal, "single_nominal");
  EXPECT_EQ(m.controllers.at("RNMPC_MZ").zones.at(1), "zone1");
  EXPECT_EQ(m.ResolveFront("fronts/single_H.json"), dir.path() / "fronts/single_H.json");

  // Written (atomically: nothing else is left in the folder) and read back: the same content.
  fs::create_directories(dir / "copy/fronts");
  fs::copy(dir / "fronts", dir / "copy/fronts", fs::copy_options::recursive);
  WriteManifest(dir / "copy/manifest.json", m);
  EXPECT_EQ(srmpc::test::ListDir(dir / "copy"),
            (std::vector<std::string>{"fronts", "manifest.json"}));
  const ModelsManifest back = ReadManifest(dir / "copy/manifest.json");
  EXPECT_EQ(ManifestToJson(back), ManifestToJson(m));
}

TEST(NarxManifest, LoadPairBuildsThePredictor) {
  srmpc::test::TempDir dir;
  WriteFronts(dir.path());
  WriteJson(dir / "manifest.json", ValidManifest());
  const ModelsManifest m = ReadManifest(dir / "manifest.json");
  NarxPredictor p = LoadPair(m, "single_nominal");
  ASSERT_EQ(p.num_outputs(), 2);
  EXPECT_EQ(p.models()[0].output(), "H");
  EXPECT_EQ(p.models()[1].complexity(), 5);
  // Physical one-step prediction computed by hand from the scaled expressions.
  Eigen::VectorXd u(2), y(2), next;
  u << 50, 0.4;
  y << 40, 2.5;
  p.ResetSteady(u, y);
  ASSERT_TRUE(p.PredictOneStep(u, &next));
  // best rule on H: members s0 and s0 + 0.1 s1 with losses 1/2 and 1/3; PySR's "best" takes the
  // highest score among losses <= 1.5 x the lowest (both qualify; only member 1 has a score).
  const double sH = (40 - 30.0) / 12, sf = (50 - 45.0) / 8.66, sq = (2.5 - 2.0) / 0.7,
               sz = (0.4 - 0.34) / 0.14;
  EXPECT_NEAR(next(0), 30 + 12 * (sH + 0.1 * sf), 1e-12);
  EXPECT_NEAR(next(1), 2 + 0.7 * (sq + 0.2 * sz), 1e-12);
  const std::string err = srmpc::test::ErrorMessage([&] { LoadPair(m, "nope"); });
  EXPECT_NE(err.find("'nope'"), std::string::npos) << err;
}

TEST(NarxManifest, ErrorsNameTheFileAndTheJsonPath) {
  srmpc::test::TempDir dir;
  WriteFronts(dir.path());
  struct Case {
    std::string name;
    std::function<void(nlohmann::json*)> edit;
    std::string expect;
  };
  const std::vector<Case> cases = {
      {"schema", [](nlohmann::json* j) { (*j)["schema"] = "srmpc.other"; }, "schema"},
      {"version", [](nlohmann::json* j) { (*j)["schema_version"] = 2; }, "version"},
      {"missing_front",
       [](nlohmann::json* j) { (*j)["pairs"]["zone1"]["H"]["front"] = "fronts/zone1_H.json"; },
       "pairs.zone1.H.front"},
      {"missing_output", [](nlohmann::json* j) { (*j)["pairs"]["zone1"].erase("qc"); },
       "output 'qc'"},
      {"bad_zone", [](nlohmann::json* j) { (*j)["pairs"]["zone1"]["zone"] = 7; },
       "pairs.zone1.zone"},
      {"bad_select",
       [](nlohmann::json* j) {
         (*j)["pairs"]["zone1"]["H"]["select"] = {{"rule", "fastest"}};
       },
       "pairs.zone1.H.select"},
      {"text_complexity",
       [](nlohmann::json* j) {
         (*j)["pairs"]["zone1"]["H"]["select"] = {{"complexity", "5"}};
       },
       "pairs.zone1.H.select.complexity: must be an integer"},
      {"unknown_key", [](nlohmann::json* j) { (*j)["pairs"]["zone1"]["Q"] = 1; }, "'Q'"},
      {"unknown_nominal",
       [](nlohmann::json* j) { (*j)["controllers"]["NMPC_SRM"]["nominal"] = "single_x"; },
       "controllers.NMPC_SRM.nominal"},
      {"unknown_constraint",
       [](nlohmann::json* j) { (*j)["controllers"]["NMPC_SRM"]["constraints"].push_back("alt9"); },
       "controllers.NMPC_SRM.constraints[1]"},
      {"unknown_zone_pair",
       [](nlohmann::json* j) { (*j)["controllers"]["RNMPC_MZ"]["zones"]["2"] = "zone2"; },
       "controllers.RNMPC_MZ.zones.2"},
      {"bad_zone_key",
       [](nlohmann::json* j) { (*j)["controllers"]["RNMPC_MZ"]["zones"]["5"] = "zone1"; }, "zones"},
      {"empty_controller",
       [](nlohmann::json* j) { (*j)["controllers"]["X"] = nlohmann::json::object(); },
       "controllers.X"},
      {"no_inputs", [](nlohmann::json* j) { j->erase("inputs"); }, "inputs"},
  };
  for (const Case& c : cases) {
    nlohmann::json j = ValidManifest();
    c.edit(&j);
    const fs::path path = dir / (c.name + ".json");
    WriteJson(path, j);
    const std::string err = srmpc::test::ErrorMessage([&] { ReadManifest(path); });
    EXPECT_NE(err.find(path.string()), std::string::npos) << c.name << ": " << err;
    EXPECT_NE(err.find(c.expect), std::string::npos) << c.name << ": " << err;
  }
  // An unreadable manifest names itself.
  const std::string err = srmpc::test::ErrorMessage([&] { ReadManifest(dir / "absent.json"); });
  EXPECT_NE(err.find("absent.json"), std::string::npos) << err;
}

// A pair whose front predicts another output than the manifest says is refused when the
// manifest loads (and by LoadPair for a manifest built in code).
TEST(NarxManifest, LoadingChecksTheOutputOfEachFront) {
  srmpc::test::TempDir dir;
  WriteFronts(dir.path());
  nlohmann::json j = ValidManifest();
  j["pairs"]["single_nominal"]["H"]["front"] = "fronts/single_qc.json";
  WriteJson(dir / "manifest.json", j);
  std::string err = srmpc::test::ErrorMessage([&] { ReadManifest(dir / "manifest.json"); });
  EXPECT_NE(err.find("pairs.single_nominal.H.front"), std::string::npos) << err;
  EXPECT_NE(err.find("predicts 'qc', not 'H'"), std::string::npos) << err;
  WriteJson(dir / "good.json", ValidManifest());
  ModelsManifest m = ReadManifest(dir / "good.json");
  m.pairs.at("single_nominal").models.at("H").front = "fronts/single_qc.json";
  err = srmpc::test::ErrorMessage([&] { LoadPair(m, "single_nominal"); });
  EXPECT_NE(err.find("pairs.single_nominal.H"), std::string::npos) << err;
}

// A front whose complexity label does not match its nodes makes the manifest an error.
TEST(NarxManifest, AFrontWithAWrongLabelIsAnErrorOfTheManifest) {
  srmpc::test::TempDir dir;
  WriteFronts(dir.path());
  nlohmann::json front =
      nlohmann::json::parse(srmpc::test::ReadFile(dir / "fronts/single_qc.json"));
  front["front"][1]["complexity"] = 2;
  WriteJson(dir / "fronts/single_qc.json", front);
  WriteJson(dir / "manifest.json", ValidManifest());
  const std::string err = srmpc::test::ErrorMessage([&] { ReadManifest(dir / "manifest.json"); });
  EXPECT_NE(err.find("front[1].complexity: label 2 but the nodes give 5"), std::string::npos)
      << err;
}

}  // namespace
}  // namespace srmpc::narx
