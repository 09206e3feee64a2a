// `srmpc qp`: output keys and values on a Maros–Mészáros problem (objective including r checked
// against the file's reference), the text form, and clear errors with exit 1 for bad input.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/test_util.h"

namespace srmpc::qp {
namespace {

TEST(QpCli, JsonOutputOnMarosMeszarosProblem) {
  const auto path = test::TestDataFile("qp/maros_meszaros/HS21.json");
  SRMPC_ASSERT_DATA_FILE(path);
  const test::CommandResult r = test::RunSrmpc({"qp", "--problem", path.string(), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  for (const char* key : {"status", "objective", "x", "iterations", "solve_time_us"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["status"], "solved");
  // HS21: min 0.01 x1^2 + x2^2 - 100 with the reference optimum -99.96 (includes r = -100).
  EXPECT_NEAR(j["objective"].get<double>(), -99.96, 1e-6 * 99.96);
  ASSERT_EQ(j["x"].size(), 2u);
  const double x1 = j["x"][0], x2 = j["x"][1];
  EXPECT_NEAR(0.01 * x1 * x1 + x2 * x2 - 100.0, j["objective"].get<double>(), 1e-9);
  EXPECT_GE(10.0 * x1 - x2, 10.0 - 1e-9);  // the general row of HS21
  EXPECT_GE(j["solve_time_us"].get<double>(), 0.0);
  EXPECT_GE(j["iterations"].get<int>(), 1);
}

TEST(QpCli, TextOutput) {
  const auto path = test::TestDataFile("qp/maros_meszaros/QAFIRO.json");
  SRMPC_ASSERT_DATA_FILE(path);
  const test::CommandResult r = test::RunSrmpc({"qp", "--problem", path.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // One "key value" line per field.
  for (const char* key : {"status", "objective", "x", "iterations", "solve_time_us"}) {
    EXPECT_NE(r.out.find(std::string("\n") + key + " "), std::string::npos)
        << key << " missing in\n"
        << r.out;
  }
  EXPECT_NE(r.out.find("solved"), std::string::npos);
}

TEST(QpCli, BadInputFailsWithFileAndField) {
  test::TempDir dir;
  const auto bad = dir / "bad.json";
  std::ofstream(bad) << R"({"n": 2, "m": 1, "P": {"i": [], "j": [], "x": []}, "q": [1, 2],
    "A": {"i": [0], "j": [0], "x": [1]}, "l": [0, 1], "u": [1]})";
  test::CommandResult r = test::RunSrmpc({"qp", "--problem", bad.string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(bad.string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(": l: has 2 entries, expected 1"), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;

  const auto syntax = dir / "syntax.json";
  std::ofstream(syntax) << "{\"n\": ";
  r = test::RunSrmpc({"qp", "--problem", syntax.string(), "--json"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(syntax.string()), std::string::npos) << r.err;

  r = test::RunSrmpc({"qp", "--problem", (dir / "absent.json").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("absent.json"), std::string::npos) << r.err;

  r = test::RunSrmpc({"qp"});
  EXPECT_NE(r.exit_code, 0);  // missing --problem is a usage error
}

TEST(QpCli, InfeasibleProblemExitsNonZeroWithStatus) {
  test::TempDir dir;
  const auto path = dir / "infeasible.json";
  std::ofstream(path) << R"({"n": 1, "m": 2, "P": {"i": [0], "j": [0], "x": [1]}, "q": [0],
    "A": {"i": [0, 1], "j": [0, 0], "x": [1, 1]}, "l": [1, null], "u": [null, 0]})";
  const test::CommandResult r = test::RunSrmpc({"qp", "--problem", path.string(), "--json"});
  EXPECT_EQ(r.exit_code, 1);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["status"], "primal_infeasible");
  ASSERT_TRUE(j.contains("primal_certificate"));
  // y = (y0, y1): A'y = y0 + y1 = 0 and u'y+ + l'y- = 0*y1 + 1*y0 < 0 needs y0 < 0 < y1.
  const double y0 = j["primal_certificate"][0], y1 = j["primal_certificate"][1];
  EXPECT_NEAR(y0 + y1, 0.0, 1e-12);
  EXPECT_LT(y0, 0.0);
}

}  // namespace
}  // namespace srmpc::qp
