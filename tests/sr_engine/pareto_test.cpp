#include "srmpc/sr_engine/pareto.h"

#include <cmath>
#include <fstream>

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "srmpc/common/error.h"
#include "srmpc/common/json_io.h"
#include "srmpc/sr_engine/interpreter.h"

namespace srmpc::sr {
namespace {

const std::filesystem::path kGolden =
    std::filesystem::path(SRMPC_SR_DATA_DIR) / "golden_front_v1.json";

TEST(SrPareto, GoldenV1FileKeepsLoading) {
  const ParetoFront f = ReadFront(kGolden);
  EXPECT_EQ(f.target, "y");
  EXPECT_EQ(f.features, (std::vector<std::string>{"x0", "x1"}));
  EXPECT_EQ(f.seed, 7u);
  EXPECT_EQ(f.dataset["scaler"]["x0"]["std"], 2.0);
  ASSERT_EQ(f.members.size(), 3u);
  EXPECT_EQ(f.members[1].complexity, 5);
  EXPECT_DOUBLE_EQ(f.members[1].loss, 0.001);
  EXPECT_TRUE(std::isnan(f.members[2].validation_loss));  // null
  // The loaded expressions compute what the file says they are.
  for (double a : {-1.5, 0.25, 3.0}) {
    for (double b : {-2.0, 0.5, 7.0}) {
      const double x[2] = {a, b};
      EXPECT_EQ(EvaluateRow(f.members[0].expr, x), 3.0);
      EXPECT_EQ(EvaluateRow(f.members[1].expr, x), 2.5 * (a * b));
      EXPECT_NEAR(EvaluateRow(f.members[2].expr, x), 2.5 * a * b + std::sin(a / 0.1), 1e-12);
    }
  }
  EXPECT_EQ(ToInfix(f.members[2].expr, f.features),
            "2.5 * (x0 * x1) + sin(x0 / 0.1)");  // faithful: the tree is 2.5 * (x0 * x1)
  // The selection rules agree with the indices stored in the file.
  EXPECT_EQ(SelectMember(f, "best"), 1);
  EXPECT_EQ(SelectMember(f, "accuracy"), 2);
  EXPECT_EQ(SelectMember(f, "score"), 1);
}

TEST(SrPareto, ScoresAndSelectionFollowPySR) {
  std::vector<FrontMember> ms(4);
  const int c[4] = {1, 3, 4, 9};
  const double l[4] = {10.0, 1.0, 0.5, 0.45};
  for (int i = 0; i < 4; ++i) {
    ms[i].complexity = c[i];
    ms[i].loss = l[i];
    ms[i].expr = MakeConstant(i);
  }
  ComputeScores(&ms, 0.0);
  EXPECT_EQ(ms[0].score, 0.0);
  EXPECT_NEAR(ms[1].score, std::log(10.0) / 2, 1e-15);
  EXPECT_NEAR(ms[2].score, std::log(2.0) / 1, 1e-15);
  EXPECT_NEAR(ms[3].score, std::log(0.5 / 0.45) / 5, 1e-15);
  ParetoFront f;
  f.members = ms;
  EXPECT_EQ(SelectMember(f, "accuracy"), 3);
  EXPECT_EQ(SelectMember(f, "score"), 1);
  // best: highest score among losses <= 1.5 * 0.45 = 0.675 -> members 2 and 3 -> 2.
  EXPECT_EQ(SelectMember(f, "best"), 2);
  EXPECT_THROW(SelectMember(f, "fastest"), srmpc::Error);
  // The floor: round-off level losses do not earn a score.
  std::vector<FrontMember> exact = {ms[0], ms[1]};
  exact[1].loss = 1e-40;
  ComputeScores(&exact, 1e-20);
  EXPECT_NEAR(exact[1].score, -std::log(1e-20 / 10.0) / 2, 1e-12);
}

// An exact law (loss at round-off) must stay the "best" pick when a larger member reaches a
// loss a hundred times smaller, which is only less round-off: raw 1.5x window would exclude it.
TEST(SrPareto, BestKeepsTheExactLawAgainstRoundOffImprovements) {
  const double baseline = 2.0;
  std::vector<FrontMember> ms(4);
  const int c[4] = {1, 5, 11, 17};
  const double l[4] = {1.9, 0.01, 1e-31, 1e-33};
  for (int i = 0; i < 4; ++i) {
    ms[i].complexity = c[i];
    ms[i].loss = l[i];
    ms[i].expr = MakeConstant(i);
  }
  ComputeScores(&ms, kLossFloorRelative * baseline);
  ParetoFront f;
  f.members = ms;
  EXPECT_EQ(SelectMember(f, "best"), 3);  // no baseline recorded: PySR's rule on raw losses
  f.search = {{"baseline_loss", baseline}};
  EXPECT_EQ(SelectMember(f, "best"), 2);
  EXPECT_EQ(SelectMember(f, "accuracy"), 3);
  // A real improvement above the floor still wins: 1e-20 vs 1e-12.
  f.members[2].loss = 1e-12;
  f.members[3].loss = 1e-20;
  ComputeScores(&f.members, kLossFloorRelative * baseline);
  EXPECT_EQ(SelectMember(f, "best"), 3);
}

TEST(SrPareto, JsonRoundTripIsExact) {
  ParetoFront f = ReadFront(kGolden);
  f.members[2].expr.constants[1] = 1.0 / 3.0;
  f.members[2].loss = std::numeric_limits<double>::infinity();  // written as null
  const nlohmann::json j = FrontToJson(f);
  EXPECT_TRUE(j["front"][2]["loss"].is_null());
  EXPECT_EQ(j["schema_version"], 3);  // written as v3; the v1 golden file loads
  EXPECT_TRUE(j["template"].is_null());
  test::TempDir dir;
  WriteFront(dir / "f.json", f);
  const ParetoFront back = ReadFront(dir / "f.json");
  ASSERT_EQ(back.members.size(), f.members.size());
  for (std::size_t i = 0; i < f.members.size(); ++i) {
    EXPECT_EQ(back.members[i].expr, f.members[i].expr);
  }
  EXPECT_EQ(back.members[2].expr.constants[1], 1.0 / 3.0);  // bit-exact
  EXPECT_TRUE(std::isnan(back.members[2].loss));
  // The file read back serializes exactly as the front that was written (a lossless round trip).
  EXPECT_EQ(FrontToJson(back).dump(), FrontToJson(f).dump());
  const std::string csv = FrontCsv(back);
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "complexity,loss,validation_loss,score,equation");
  EXPECT_NE(csv.find("\"2.5 * (x0 * x1)\""), std::string::npos);
}

TEST(SrPareto, MalformedFilesAreClearErrors) {
  nlohmann::json j = ReadJsonFile(kGolden);
  auto error_of = [](const nlohmann::json& v) {
    try {
      FrontFromJson(v, "f.json");
    } catch (const srmpc::Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  nlohmann::json newer = j;
  newer["schema_version"] = 4;
  EXPECT_NE(error_of(newer).find("schema_version 4"), std::string::npos);
  nlohmann::json baseline = j;
  baseline["search"]["baseline_loss"] = "small";
  EXPECT_EQ(error_of(baseline).rfind("f.json: search.baseline_loss: must be a number or null", 0),
            0u)
      << error_of(baseline);
  nlohmann::json op = j;
  op["front"][1]["nodes"][3][0] = "frobnicate";
  EXPECT_NE(error_of(op).find("front[1].nodes[3]: unknown operator 'frobnicate'"),
            std::string::npos)
      << error_of(op);
  nlohmann::json var = j;
  var["front"][1]["nodes"][2][3] = 5;  // feature 5 of 2
  EXPECT_NE(error_of(var).find("feature index 5"), std::string::npos) << error_of(var);
  // An index of 2^32 (or 2^64 - 1) must not wrap around to feature 0.
  for (const nlohmann::json& huge :
       {nlohmann::json(4294967296ULL), nlohmann::json(18446744073709551615ULL),
        nlohmann::json(-4294967296LL)}) {
    nlohmann::json wrap = j;
    wrap["front"][1]["nodes"][1][3] = huge;
    EXPECT_NE(error_of(wrap).find("front[1].nodes[1]: index " + huge.dump() + " is out of range"),
              std::string::npos)
        << error_of(wrap);
  }
  nlohmann::json len = j;
  len["front"][1]["nodes"][4][2] = 4;
  EXPECT_NE(error_of(len).find("subtree length"), std::string::npos) << error_of(len);
}

}  // namespace
}  // namespace srmpc::sr
