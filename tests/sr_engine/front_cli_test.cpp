// End-to-end tests of `srmpc front select | export | import`: every action, and every bad input
// (exit code, a message that names the problem, and no output file left behind).
#include <cmath>
#include <cstdlib>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/test_util.h"
#include "srmpc/common/json_io.h"
#include "srmpc/narx/dataset_io.h"
#include "srmpc/sr_engine/dataset.h"
#include "srmpc/sr_engine/interpreter.h"
#include "srmpc/sr_engine/pareto.h"
#include "srmpc/sr_engine/parser.h"

namespace srmpc::sr {
namespace {

using test::RunSrmpc;

const std::string kGolden = std::string(SRMPC_SR_DATA_DIR) + "/golden_front_v1.json";

TEST(SrFrontCli, SelectAgreesWithTheFile) {
  const ParetoFront f = ReadFront(kGolden);
  ASSERT_GE(f.members.size(), 3u);
  for (const char* rule : {"best", "accuracy", "score"}) {
    const auto r = RunSrmpc({"front", "select", kGolden, "--rule", rule, "--json"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    // The file records each rule's pick in "selection"; the CLI must pick the same member.
    const int want = ReadJsonFile(kGolden)["selection"][rule].get<int>();
    EXPECT_EQ(j["index"].get<int>(), want) << rule;
    EXPECT_EQ(j["complexity"].get<int>(), f.members[want].complexity);
    EXPECT_EQ(j["infix"].get<std::string>(), ToInfix(f.members[want].expr, f.features));
    EXPECT_EQ(j["latex"].get<std::string>(), ToLatex(f.members[want].expr, f.features));
    EXPECT_EQ(j["selection"]["rule"], rule);
  }
  // By complexity and by index.
  const int c = f.members[1].complexity;
  auto r = RunSrmpc({"front", "select", kGolden, "--complexity", std::to_string(c), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["index"], 1);
  r = RunSrmpc({"front", "select", kGolden, "--index", "2", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["complexity"], f.members[2].complexity);
  // Text form.
  r = RunSrmpc({"front", "select", kGolden, "--index", "0"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("member 0 of " + std::to_string(f.members.size())), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find(ToInfix(f.members[0].expr, f.features)), std::string::npos) << r.out;
}

TEST(SrFrontCli, SelectOutWritesALoadableOneMemberFront) {
  test::TempDir dir;
  const ParetoFront f = ReadFront(kGolden);
  const auto out = dir / "member.json";
  const auto r = RunSrmpc({"front", "select", kGolden, "--index", "1", "--out", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const ParetoFront one = ReadFront(out);
  ASSERT_EQ(one.members.size(), 1u);
  EXPECT_EQ(one.members[0].expr, f.members[1].expr);
  EXPECT_EQ(one.members[0].complexity, f.members[1].complexity);
  EXPECT_EQ(one.features, f.features);
  EXPECT_EQ(one.target, f.target);
  EXPECT_EQ(one.dataset, f.dataset);  // scaler and metadata kept
  // Every rule of a one-member front picks that member, and the other actions read it.
  for (const char* rule : {"best", "accuracy", "score"}) EXPECT_EQ(SelectMember(one, rule), 0);
  EXPECT_EQ(RunSrmpc({"front", "show", out.string()}).exit_code, 0);
  EXPECT_EQ(RunSrmpc({"front", "export", out.string(), "--format", "infix"}).exit_code, 0);
}

TEST(SrFrontCli, SelectBadInputs) {
  test::TempDir dir;
  const std::string out = (dir / "m.json").string();
  auto r = RunSrmpc({"front", "select", kGolden, "--index", "99", "--out", out});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("index"), std::string::npos) << r.err;
  r = RunSrmpc({"front", "select", kGolden, "--complexity", "999", "--out", out});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("999"), std::string::npos) << r.err;
  r = RunSrmpc({"front", "select", kGolden, "--rule", "fastest", "--out", out});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("fastest"), std::string::npos) << r.err;
  r = RunSrmpc({"front", "select", kGolden, "--rule", "best", "--index", "0", "--out", out});
  EXPECT_EQ(r.exit_code, 2);  // exclusive flags: a usage error
  EXPECT_NE(r.err.find("at most one"), std::string::npos) << r.err;
  r = RunSrmpc({"front", "select", (dir / "missing.json").string(), "--out", out});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("missing.json"), std::string::npos) << r.err;
  std::ofstream(dir / "bad.json")
      << R"({"schema": "srmpc.pareto_front", "schema_version": 1, "target": "y"})";
  r = RunSrmpc({"front", "select", (dir / "bad.json").string(), "--out", out});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("bad.json"), std::string::npos) << r.err;
  EXPECT_EQ(RunSrmpc({"front", "select", kGolden, "--bogus"}).exit_code, 2);
  EXPECT_EQ(RunSrmpc({"front", "nosuchaction"}).exit_code, 2);
  EXPECT_EQ(test::ListDir(dir.path()), std::vector<std::string>{"bad.json"});  // nothing written
}

TEST(SrFrontCli, ExportEveryFormat) {
  test::TempDir dir;
  const ParetoFront f = ReadFront(kGolden);
  const Expression& e = f.members[2].expr;
  auto r = RunSrmpc({"front", "export", kGolden, "--index", "2", "--format", "infix"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_FALSE(r.out.empty());
  // The printed infix parses back to the very same tree.
  EXPECT_EQ(ParseInfix(r.out.substr(0, r.out.size() - 1), f.features), e);
  r = RunSrmpc({"front", "export", kGolden, "--index", "2", "--format", "latex"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, ToLatex(e, f.features) + "\n");
  r = RunSrmpc({"front", "export", kGolden, "--index", "2", "--format", "sympy"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("sin("), std::string::npos) << r.out;
  const auto c_file = dir / "model.c";
  r = RunSrmpc({"front", "export", kGolden, "--rule", "accuracy", "--format", "c", "--name",
                "well_H", "--out", c_file.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string src = test::ReadFile(c_file);
  EXPECT_NE(src.find("double well_H(const double* x)"), std::string::npos);
  EXPECT_NE(src.find("double well_H_grad(const double* x, double* g)"), std::string::npos);
  if (std::system("cc --version > /dev/null 2>&1") == 0) {
    const std::string cmd =
        "cc -std=c99 -fsyntax-only -Wall -Wextra -pedantic -Werror '" + c_file.string() + "'";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << src;
  }
  // Default name from the target.
  r = RunSrmpc({"front", "export", kGolden, "--format", "c"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("double " + f.target + "_model(const double* x)"), std::string::npos)
      << r.out;
}

TEST(SrFrontCli, ExportBadInputs) {
  test::TempDir dir;
  const std::string out = (dir / "m.c").string();
  // Usage errors (exit 2): an unknown format, a name that is not a valid function name, --name
  // without --format c.
  auto r = RunSrmpc({"front", "export", kGolden, "--format", "matlab", "--out", out});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("matlab"), std::string::npos) << r.err;
  for (const char* name : {"1fn", "int", "cos", "main"}) {
    r = RunSrmpc({"front", "export", kGolden, "--format", "c", "--name", name, "--out", out});
    EXPECT_EQ(r.exit_code, 2) << name;
    EXPECT_NE(r.err.find(std::string("--name: '") + name + "'"), std::string::npos) << r.err;
  }
  r = RunSrmpc({"front", "export", kGolden, "--format", "latex", "--name", "fn", "--out", out});
  EXPECT_EQ(r.exit_code, 2);
  r = RunSrmpc({"front", "export", kGolden, "--format", "c", "--index", "-1", "--out", out});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(RunSrmpc({"front", "export", kGolden}).exit_code, 2);  // --format is required
  EXPECT_TRUE(test::ListDir(dir.path()).empty());
}

// A NARX-style dataset folder: H_t0 = 0.9 H_t1 + 0.1 f_t0 exactly.
void WriteDataset(const std::filesystem::path& dir) {
  std::ofstream(dir / "dataset.json") << R"({"schema": "srmpc.dataset", "schema_version": 2,
      "outputs": ["H"], "splits": {"train": "train.csv", "validation": "validation.csv"},
      "scaler": {"method": "zscore", "variables": {"H": {"offset": 36.0, "scale": 2.5},
                                                   "f": {"offset": 0, "scale": 1}}}})";
  for (const char* name : {"train.csv", "validation.csv"}) {
    std::ofstream out(dir / name);
    out << "H_t0,H_t1,f_t0\n";
    const double phase = name[0] == 't' ? 0.0 : 0.3;
    for (int i = 0; i < 60; ++i) {
      const double h1 = std::sin(0.2 * i + phase), f0 = std::cos(0.45 * i);
      out << FormatNumber(0.9 * h1 + 0.1 * f0) << "," << FormatNumber(h1) << "," << FormatNumber(f0)
          << "\n";
    }
  }
}

// Mean squared error of a * H_t1 + b * f_t0 on one CSV, computed here from the file.
double Mse(const std::filesystem::path& csv, double a, double b) {
  const CsvTable t = ReadCsv(csv);
  double sum = 0;
  for (const auto& row : t.rows) {
    const double d = a * row[1] + b * row[2] - row[0];
    sum += d * d;
  }
  return sum / static_cast<double>(t.rows.size());
}

TEST(SrFrontCli, ImportFromDatasetFolder) {
  test::TempDir dir;
  WriteDataset(dir.path());
  const auto out = dir / "hand.json";
  auto r = RunSrmpc({"front", "import", "--equation", "0.5 * H_t1 + 0.3 * f_t0", "--dataset",
                     dir.path().string(), "--target", "H_t0", "--out", out.string(), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const ParetoFront f = ReadFront(out);
  ASSERT_EQ(f.members.size(), 1u);
  EXPECT_EQ(f.target, "H_t0");
  EXPECT_EQ(f.features, (std::vector<std::string>{"H_t1", "f_t0"}));
  // Complexity: 7 nodes with unit weights; losses: the MSE of the typed equation on each file.
  EXPECT_EQ(f.members[0].complexity, 7);
  const double train = Mse(dir / "train.csv", 0.5, 0.3),
               valid = Mse(dir / "validation.csv", 0.5, 0.3);
  EXPECT_NEAR(f.members[0].loss, train, 1e-12 * train);
  EXPECT_NEAR(f.members[0].validation_loss, valid, 1e-12 * valid);
  // The metadata (scaler included) is what `srmpc fit --dataset` records: the same loader's.
  EXPECT_EQ(f.dataset, narx::LoadDatasetDir(dir.path(), "H_t0").metadata);
  // stored once (v3)
  EXPECT_EQ(f.dataset["dataset_json"]["scaler"]["variables"]["H"]["scale"], 2.5);
  EXPECT_FALSE(f.dataset.contains("scaler"));
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["complexity"], 7);

  // --fit-constants recovers the true constants of the structure.
  r = RunSrmpc({"front", "import", "--equation", "0.5 * H_t1 + 0.3 * f_t0", "--dataset",
                dir.path().string(), "--target", "H_t0", "--out", out.string(), "--fit-constants"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const ParetoFront g = ReadFront(out);
  ASSERT_EQ(g.members[0].expr.constants.size(), 2u);
  EXPECT_NEAR(g.members[0].expr.constants[0], 0.9, 1e-8);
  EXPECT_NEAR(g.members[0].expr.constants[1], 0.1, 1e-8);
  EXPECT_LT(g.members[0].loss, 1e-16);
  EXPECT_EQ(g.search["fit_constants"]["status"], "improved");
}

TEST(SrFrontCli, ImportFromCsv) {
  test::TempDir dir;
  for (const char* name : {"a.csv", "b.csv"}) {
    std::ofstream out(dir / name);
    out << "x0,x1,junk,y\n";
    for (int i = 0; i < 40; ++i) {
      const double a = 0.1 * i + (name[0] == 'b'), b = std::cos(i);
      out << FormatNumber(a) << "," << FormatNumber(b) << ",7," << FormatNumber(a * a + std::sin(b))
          << "\n";
    }
  }
  const auto out = dir / "f.json";
  const auto r = RunSrmpc({"front", "import", "--equation", "x0^2 + sin(x1)", "--train",
                           (dir / "a.csv").string(), "--valid", (dir / "b.csv").string(),
                           "--target", "y", "--features", "x0,x1", "--out", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const ParetoFront f = ReadFront(out);
  EXPECT_EQ(f.features, (std::vector<std::string>{"x0", "x1"}));
  EXPECT_EQ(f.members[0].complexity, 6);
  EXPECT_LT(f.members[0].loss, 1e-28);  // pow(x, 2) = x * x exactly in glibc
  EXPECT_LT(f.members[0].validation_loss, 1e-28);
  EXPECT_NE(r.out.find("y = x0 ^ 2 + sin(x1)"), std::string::npos) << r.out;
}

TEST(SrFrontCli, ImportBadInputs) {
  test::TempDir dir;
  WriteDataset(dir.path());
  const std::string out = (dir / "hand.json").string();
  auto r = RunSrmpc({"front", "import", "--equation", "0.9 * H_t1 + 0.1 * foo", "--dataset",
                     dir.path().string(), "--target", "H_t0", "--out", out});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("unknown identifier 'foo' at column 20"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("\n  0.9 * H_t1 + 0.1 * foo\n" + std::string(2 + 19, ' ') + "^"),
            std::string::npos)
      << r.err;
  r = RunSrmpc({"front", "import", "--equation", "sin(H_t1", "--dataset", dir.path().string(),
                "--target", "H_t0", "--out", out});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("unbalanced parenthesis"), std::string::npos) << r.err;
  r = RunSrmpc({"front", "import", "--equation", "H_t0 * 2", "--dataset", dir.path().string(),
                "--target", "H_t0", "--out", out});
  EXPECT_EQ(r.exit_code, 1);  // the target is not a regressor
  EXPECT_NE(r.err.find("unknown identifier 'H_t0'"), std::string::npos) << r.err;
  r = RunSrmpc({"front", "import", "--equation", "H_t1", "--dataset", dir.path().string(),
                "--train", (dir / "train.csv").string(), "--target", "H_t0", "--out", out});
  EXPECT_EQ(r.exit_code, 2);  // --dataset and --train exclude each other
  r = RunSrmpc({"front", "import", "--equation", "H_t1", "--dataset", (dir / "nowhere").string(),
                "--target", "H_t0", "--out", out});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("nowhere"), std::string::npos) << r.err;
  r = RunSrmpc({"front", "import", "--equation", "H_t1", "--dataset", dir.path().string(),
                "--target", "Q_t0", "--out", out});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("Q_t0"), std::string::npos) << r.err;
  EXPECT_EQ(RunSrmpc({"front", "import", "--dataset", dir.path().string(), "--target", "H_t0",
                      "--out", out})
                .exit_code,
            2);  // --equation is required
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
}  // namespace srmpc::sr
