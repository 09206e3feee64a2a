// End-to-end tests of `srmpc fit` and `srmpc front show`.
#include <cmath>
#include <fstream>

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "srmpc/common/json_io.h"
#include "srmpc/sr_engine/interpreter.h"
#include "srmpc/sr_engine/pareto.h"
#include "srmpc/sr_engine/search.h"

namespace srmpc::sr {
namespace {

using test::RunSrmpc;

// y = x0 * x1 + 1 on a grid, with an unused column.
void WriteCsv(const std::filesystem::path& p, int rows, double offset, bool with_nan = false) {
  std::ofstream out(p);
  out << "x0,x1,junk,y\n";
  for (int i = 0; i < rows; ++i) {
    const double a = std::sin(0.7 * i + offset) * 2, b = std::cos(0.3 * i) * 1.5;
    out << a << "," << b << ",0,"
        << (with_nan && i == 5 ? std::string("nan") : std::to_string(a * b + 1)) << "\n";
  }
}

void WriteOptions(const std::filesystem::path& p) {
  std::ofstream(p) << R"({"populations": 4, "population_size": 20, "ncycles_per_iteration": 30,
                          "niterations": 3, "maxsize": 15})";
}

TEST(SrCli, FitCsvWritesFrontAndTable) {
  test::TempDir dir;
  WriteCsv(dir / "train.csv", 120, 0.0);
  WriteCsv(dir / "valid.csv", 60, 0.5);
  WriteOptions(dir / "opts.json");
  const auto r = RunSrmpc({"fit", "--train", (dir / "train.csv").string(), "--valid",
                           (dir / "valid.csv").string(), "--target", "y", "--features", "x0,x1",
                           "--options", (dir / "opts.json").string(), "--seed", "5", "--threads",
                           "2", "--out", (dir / "front.json").string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find(">>"), std::string::npos) << r.out;
  const ParetoFront f = ReadFront(dir / "front.json");
  EXPECT_EQ(f.features, (std::vector<std::string>{"x0", "x1"}));
  EXPECT_EQ(f.seed, 5u);
  ASSERT_FALSE(f.members.empty());
  // Validation losses are the MSE of the stored expressions on valid.csv.
  const auto table = ReadCsv(dir / "valid.csv");
  for (const FrontMember& m : f.members) {
    double sum = 0;
    for (const auto& row : table.rows) {
      const double x[2] = {row[0], row[1]};
      const double d = EvaluateRow(m.expr, x) - row[3];
      sum += d * d;
    }
    EXPECT_NEAR(m.validation_loss, sum / table.rows.size(), 1e-9 * (1 + sum));
  }
  EXPECT_FALSE(test::ReadFile(dir / "front.csv").empty());
  const auto show =
      RunSrmpc({"front", "show", (dir / "front.json").string(), "--select", "accuracy"});
  ASSERT_EQ(show.exit_code, 0) << show.err;
  EXPECT_NE(show.out.find("selection rule: accuracy"), std::string::npos) << show.out;
  EXPECT_NE(show.out.find("complexity"), std::string::npos);
}

// A NARX data-set folder as --dataset: H_t0 from its own lag and one input lag.
void WriteDatasetFolder(const test::TempDir& dir) {
  std::ofstream(dir / "dataset.json") << R"({"schema": "srmpc.dataset", "schema_version": 2,
      "outputs": ["H"], "splits": {"train": "train.csv", "validation": "validation.csv"},
      "scaler": {"method": "zscore", "variables": {"H": {"offset": 0, "scale": 1},
                                                   "f": {"offset": 0, "scale": 1}}}})";
  for (const char* name : {"train.csv", "validation.csv"}) {
    std::ofstream out(dir / name);
    out << "H_t0,H_t1,f_t0\n";
    for (int i = 0; i < 80; ++i) {
      const double h1 = std::sin(0.2 * i), f0 = std::cos(0.45 * i);
      out << 0.9 * h1 + 0.1 * f0 << "," << h1 << "," << f0 << "\n";
    }
  }
}

// The run is interrupted by an iteration budget (2 of 4), continued from its checkpoint, and
// must then equal one uninterrupted 4-iteration run with the same seed (on another thread
// count): a second run that started afresh would not say "resumed" and, from another random
// state, would not reproduce the uninterrupted front.
TEST(SrCli, FitDatasetFolderAndResume) {
  test::TempDir dir;
  WriteDatasetFolder(dir);
  WriteOptions(dir / "opts.json");
  const std::string out = (dir / "front.json").string(), ck = out + ".checkpoint.json";
  const std::vector<std::string> common = {
      "fit", "--dataset", dir.path().string(), "--target", "H_t0", "--seed", "11", "--quiet"};
  auto fit = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = common;
    args.insert(args.end(), extra.begin(), extra.end());
    return RunSrmpc(args);
  };
  auto r = fit({"--options", (dir / "opts.json").string(), "--niterations", "2", "--out", out,
                "--threads", "2", "--checkpoint-interval", "0"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json first = ReadJsonFile(out);
  EXPECT_EQ(first["features"], nlohmann::json({"H_t1", "f_t0"}));
  // The data set's scaler, stored once inside the copy of dataset.json (front schema v3).
  EXPECT_EQ(first["dataset"]["dataset_json"]["scaler"]["method"], "zscore");
  EXPECT_FALSE(first["dataset"].contains("scaler"));
  EXPECT_EQ(first["search"]["iterations"], 2);
  EXPECT_EQ(first["search"]["resumed"], false);
  ASSERT_TRUE(std::filesystem::exists(ck));
  SearchOptions stored;
  EXPECT_EQ(ReadCheckpoint(ck, &stored).iteration, 2);  // where the second run must start
  EXPECT_EQ(stored.seed, 11u);

  r = fit({"--niterations", "4", "--out", out, "--threads", "2", "--resume"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json resumed = ReadJsonFile(out);
  EXPECT_EQ(resumed["search"]["iterations"], 4);
  EXPECT_EQ(resumed["search"]["resumed"], true);
  EXPECT_EQ(ReadCheckpoint(ck, nullptr).iteration, 4);

  const std::string whole_out = (dir / "whole.json").string();
  r = fit({"--options", (dir / "opts.json").string(), "--niterations", "4", "--out", whole_out,
           "--threads", "1", "--no-checkpoint"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json whole = ReadJsonFile(whole_out);
  EXPECT_EQ(whole["search"]["resumed"], false);
  ASSERT_FALSE(resumed["front"].empty());
  EXPECT_EQ(resumed["front"], whole["front"]);
  EXPECT_EQ(resumed["search"]["evaluations"], whole["search"]["evaluations"]);
}

TEST(SrCli, BadInputGivesClearErrorsAndNoOutput) {
  test::TempDir dir;
  WriteCsv(dir / "train.csv", 50, 0.0);
  WriteCsv(dir / "nan.csv", 50, 0.0, true);
  WriteOptions(dir / "opts.json");
  std::ofstream(dir / "badop.json") << R"({"unary_operators": ["sine"]})";
  const std::string out = (dir / "front.json").string();
  auto r =
      RunSrmpc({"fit", "--train", (dir / "train.csv").string(), "--target", "zz", "--out", out});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("unknown target column 'zz'"), std::string::npos) << r.err;
  r = RunSrmpc({"fit", "--train", (dir / "nan.csv").string(), "--target", "y", "--out", out});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("nan.csv:7:4"), std::string::npos) << r.err;
  r = RunSrmpc({"fit", "--train", (dir / "train.csv").string(), "--target", "y", "--options",
                (dir / "badop.json").string(), "--out", out});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("unknown unary operator 'sine'"), std::string::npos) << r.err;
  r = RunSrmpc({"fit", "--train", (dir / "train.csv").string(), "--target", "y", "--features",
                "x0,nope", "--out", out});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("'nope'"), std::string::npos) << r.err;
  r = RunSrmpc({"fit", "--target", "y", "--out", out});
  EXPECT_EQ(r.exit_code, 2);  // neither --dataset nor --train: a usage error
  EXPECT_FALSE(std::filesystem::exists(out));
  r = RunSrmpc({"front", "show", (dir / "train.csv").string()});
  EXPECT_EQ(r.exit_code, 1);
  r = RunSrmpc({"front", "frobnicate"});
  EXPECT_EQ(r.exit_code, 2);
}

}  // namespace
}  // namespace srmpc::sr
