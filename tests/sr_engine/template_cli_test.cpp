// End-to-end tests of the template and guess flags of `srmpc fit` (--template, --guesses-from),
// templated members in `srmpc front select | export | import`, and `srmpc baseline`.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/test_util.h"
#include "srmpc/common/json_io.h"
#include "srmpc/common/random.h"
#include "srmpc/sr_engine/pareto.h"
#include "srmpc/sr_engine/template.h"

namespace srmpc::sr {
namespace {

using test::RunSrmpc;

const char* kTemplate = "y = x3 + G(x1, x2) - G(x4, x5)";

// y = x3 + G(x1, x2) - G(x4, x5), G = x1 x2 + x1^2.
void WriteLaw(const std::filesystem::path& path) {
  std::ofstream f(path);
  f.precision(17);
  f << "y,x1,x2,x3,x4,x5\n";
  Rng rng(4);
  for (int i = 0; i < 150; ++i) {
    double x[5];
    for (double& v : x) v = 4 * rng.Uniform() - 2;
    const double y = x[2] + (x[0] * x[1] + x[0] * x[0]) - (x[3] * x[4] + x[3] * x[3]);
    f << y << "," << x[0] << "," << x[1] << "," << x[2] << "," << x[3] << "," << x[4] << "\n";
  }
}

TEST(SrTemplateCli, FitSelectExportImportAndGuesses) {
  test::TempDir dir;
  WriteLaw(dir / "t.csv");
  {
    std::ofstream(dir / "o.json")
        << R"({"niterations": 5, "populations": 8, "ncycles_per_iteration": 100,
                                        "early_stop_condition": 1e-12})";
  }
  const std::string front = (dir / "f.json").string();
  auto r = RunSrmpc({"fit", "--train", (dir / "t.csv").string(), "--target", "y", "--options",
                     (dir / "o.json").string(), "--template", kTemplate, "--threads", "1", "--seed",
                     "1", "--quiet", "--no-checkpoint", "--out", front});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("template: " + std::string(kTemplate)), std::string::npos) << r.out;
  const ParetoFront f = ReadFront(front);
  EXPECT_EQ(f.template_expression, kTemplate);
  EXPECT_EQ(ReadJsonFile(front)["schema_version"], 3);
  ASSERT_FALSE(f.members.empty());
  EXPECT_LT(f.members.back().loss, 1e-20);

  r = RunSrmpc({"front", "select", front, "--rule", "accuracy", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto sel = nlohmann::json::parse(r.out);
  EXPECT_EQ(sel["template"], kTemplate);
  EXPECT_EQ(sel["definitions"].get<std::string>().rfind("G(a0, a1) = ", 0), 0u) << sel.dump();

  // sympy: definitions as comments, the expansion last; C: the expansion compiles.
  r = RunSrmpc({"front", "export", front, "--rule", "accuracy", "--format", "sympy"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("# G(a0, a1) = ", 0), 0u) << r.out;
  const auto c_out = dir / "m.c";
  r = RunSrmpc(
      {"front", "export", front, "--rule", "accuracy", "--format", "c", "--out", c_out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  if (std::system("cc --version > /dev/null 2>&1") == 0) {
    EXPECT_EQ(std::system(("cc -std=c99 -fsyntax-only -Wall -Wextra -pedantic -Werror '" +
                           c_out.string() + "'")
                              .c_str()),
              0);
  }

  // A templated import with refitted constants.
  const std::string imported = (dir / "imp.json").string();
  r = RunSrmpc({"front", "import", "--train", (dir / "t.csv").string(), "--target", "y",
                "--template", kTemplate, "--equation", "G = a0 * a1 + 0.8 * a0 * a0",
                "--fit-constants", "--out", imported});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const ParetoFront imp = ReadFront(imported);
  ASSERT_EQ(imp.members.size(), 1u);
  EXPECT_EQ(imp.members[0].complexity, 9);
  EXPECT_LT(imp.members[0].loss, 1e-20);
  EXPECT_EQ(ExpandTemplate(imp.Template(), imp.members[0].parts), imp.members[0].expr);

  // --guesses-from: a one-cycle budget returns the seeded law; a plain search too (the infix).
  {
    std::ofstream(dir / "tiny.json")
        << R"({"niterations": 1, "populations": 2, "population_size": 20,
                                           "ncycles_per_iteration": 1})";
  }
  for (bool templated : {true, false}) {
    const std::string out = (dir / (templated ? "g1.json" : "g2.json")).string();
    std::vector<std::string> args = {"fit",
                                     "--train",
                                     (dir / "t.csv").string(),
                                     "--target",
                                     "y",
                                     "--options",
                                     (dir / "tiny.json").string(),
                                     "--guesses-from",
                                     imported,
                                     "--threads",
                                     "1",
                                     "--quiet",
                                     "--no-checkpoint",
                                     "--out",
                                     out};
    if (templated) {
      args.push_back("--template");
      args.push_back(kTemplate);
    }
    r = RunSrmpc(args);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    double best = INFINITY;
    for (const FrontMember& m : ReadFront(out).members) best = std::min(best, m.loss);
    EXPECT_LT(best, 1e-20) << (templated ? "templated" : "plain");
  }
  // A front with another template cannot seed this one.
  r = RunSrmpc({"fit", "--train", (dir / "t.csv").string(), "--target", "y", "--options",
                (dir / "tiny.json").string(), "--guesses-from", imported, "--template",
                "y = x3 + G(x1, x2)", "--quiet", "--no-checkpoint", "--out",
                (dir / "g3.json").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("same template"), std::string::npos) << r.err;
  // A bad template is an error naming it.
  r = RunSrmpc({"fit", "--train", (dir / "t.csv").string(), "--target", "y", "--options",
                (dir / "tiny.json").string(), "--template", "y = x3 + x1", "--quiet",
                "--no-checkpoint", "--out", (dir / "g4.json").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no sub-expression"), std::string::npos) << r.err;
}

TEST(SrTemplateCli, BaselineRecoversAQuadraticIncrementLaw) {
  // A series with H(t) = H(t-1) + G(f(t), zc(t)) - G(f(t-1), zc(t-1)), G quadratic: the degree-2
  // baseline is exact (z-scoring is affine, so G stays quadratic in the scaled inputs).
  test::TempDir dir;
  {
    std::ofstream f(dir / "series.csv");
    f.precision(17);
    f << "f_Hz,zc,H_m,qc_m3h\n";
    Rng rng(8);
    double fp = 50, zp = 0.5, h = 100;
    auto G = [](double fr, double z) {
      return 0.3 * fr + 2 * z + 0.01 * fr * fr - 0.5 * fr * z + z * z;
    };
    for (int t = 0; t < 400; ++t) {
      const double fr = 40 + 20 * rng.Uniform(), z = rng.Uniform();
      if (t > 0) h += G(fr, z) - G(fp, zp);
      f << fr << "," << z << "," << h << "," << 0.1 * h + fr << "\n";
      fp = fr;
      zp = z;
    }
  }
  // Row t holds the input that was held up to t and produced H(t): input timing "until".
  auto r = RunSrmpc({"narx", "--from-csv", (dir / "series.csv").string(), "--input-timing", "until",
                     "--out", (dir / "ds").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunSrmpc({"baseline", "--dataset", (dir / "ds" / "H").string(), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["baselines"].size(), 2u);
  EXPECT_EQ(j["baselines"][0]["degree"], 2);
  EXPECT_EQ(j["baselines"][0]["coefficients"].size(), 5u);
  EXPECT_EQ(j["baselines"][1]["coefficients"].size(), 9u);
  for (const char* split : {"train_mse", "validation_mse", "test_mse"}) {
    EXPECT_LT(j["baselines"][0][split].get<double>(), 1e-20) << split;
  }
  EXPECT_EQ(j["baselines"][0]["template"], "H_t0 = H_t1 + G(f_t0, zc_t0) - G(f_t1, zc_t1)");

  // dataset.json is read through JsonReader: a bad field fails (exit 1) naming file and path.
  const auto meta_path = dir / "ds" / "H" / "dataset.json";
  const std::string meta_text = test::ReadFile(meta_path);
  for (const auto& [key, path] : std::vector<std::pair<std::string, std::string>>{
           {"values", "values"}, {"splits", "splits.test"}}) {
    nlohmann::json meta = nlohmann::json::parse(meta_text);
    if (key == "values") meta["values"] = 3;
    if (key == "splits") meta["splits"]["test"] = 5;
    std::ofstream(meta_path) << meta.dump();
    r = RunSrmpc({"baseline", "--dataset", (dir / "ds" / "H").string(), "--json"});
    EXPECT_EQ(r.exit_code, 1) << key;
    EXPECT_NE(r.err.find(meta_path.string() + ": " + path + ": must be a string"),
              std::string::npos)
        << r.err;
  }
  std::ofstream(meta_path) << meta_text;

  // --degrees is a flag: a degree outside 1..6 or a bad element is a usage error (exit 2) that
  // names the flag and the element.
  for (const std::string degrees : {"2,7", "2,,3", "x"}) {
    r = RunSrmpc({"baseline", "--dataset", (dir / "ds" / "H").string(), "--degrees", degrees});
    EXPECT_EQ(r.exit_code, 2) << degrees;
    EXPECT_NE(r.err.find("--degrees"), std::string::npos) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
  r = RunSrmpc({"baseline", "--dataset", (dir / "ds" / "H").string(), "--degrees", "3", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["baselines"].size(), 1u);

  // A multi-step loss needs a chronological split: a stratified set is refused, naming the field.
  r = RunSrmpc({"narx", "--from-csv", (dir / "series.csv").string(), "--input-timing", "until",
                "--split", "stratified", "--out", (dir / "strat").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ofstream(dir / "h2.json") << R"({"loss_horizon": 2, "niterations": 1})";
  r = RunSrmpc({"fit", "--dataset", (dir / "strat" / "H").string(), "--target", "H_t0", "--options",
                (dir / "h2.json").string(), "--quiet", "--no-checkpoint", "--out",
                (dir / "h2_front.json").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find((dir / "strat" / "H" / "dataset.json").string() +
                       ": split.method: must be \"chrono\""),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "h2_front.json"));
}

}  // namespace
}  // namespace srmpc::sr
