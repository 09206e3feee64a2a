// `srmpc validate` end to end: a series from a known law goes through `srmpc narx --from-csv`;
// fronts holding the exact law and a perturbed one are validated and their metrics checked
// against an independent computation on the test rows (read back from test.csv here).
#include <cmath>
#include <fstream>
#include <random>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/test_util.h"
#include "runtime_test_util.h"
#include "srmpc/common/csv.h"
#include "srmpc/common/json_io.h"
#include "srmpc/sr_engine/interpreter.h"
#include "srmpc/sr_engine/pareto.h"

namespace srmpc::narx {
namespace {

using namespace srmpc::narx::test;
using srmpc::test::RunSrmpc;
using srmpc::test::TempDir;
namespace fs = std::filesystem;

// The law, in dataset terms: H_t0 = 0.8 H_t1 + b f_t0 - 0.002 f_t0^2 + 0.05 f_t1.
double Law(double H1, double f0, double f1, double b) {
  return 0.8 * H1 + b * f0 - 0.002 * f0 * f0 + 0.05 * f1;
}
constexpr double kB = 0.3;

// A 400-sample series (input timing "from sample": row k's f acts over [t_k, t_k+1), so H of row
// k comes from the f of row k-1) turned into a data set DIR/ds/H by the real CLI.
fs::path MakeDataset(const TempDir& dir, const std::string& split = "chrono") {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> level(30, 60);
  std::ofstream csv(dir / "plant.csv");
  csv << "t_s,f_Hz,H_m\n";
  double H_prev = 40, f_prev = 45, f_prev2 = 45, f = 45;
  for (int k = 0; k < 400; ++k) {
    if (k % 7 == 0) f = level(rng);
    const double H = k == 0 ? H_prev : Law(H_prev, f_prev, f_prev2, kB);
    csv.precision(17);
    csv << 30 * k << "," << f << "," << H << "\n";
    f_prev2 = f_prev;
    f_prev = f;
    H_prev = H;
  }
  csv.close();
  const auto r =
      RunSrmpc({"narx", "--from-csv", (dir / "plant.csv").string(), "--inputs", "f_Hz", "--outputs",
                "H_m", "--time-column", "t_s", "--split", split, "--out", (dir / "ds").string()});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return dir / "ds" / "H";
}

// The law with coefficient b on the data set's scaled regressors (H_t1, f_t0, f_t1), scaled output.
sr::Expression ScaledLaw(const nlohmann::json& meta, double b) {
  const auto& sv = meta["scaler"]["variables"];
  auto phys = [&](int i, const std::string& var) {
    return Add(C(sv[var]["offset"].get<double>()), Mul(C(sv[var]["scale"].get<double>()), V(i)));
  };
  const auto H1 = phys(0, "H"), f0 = phys(1, "f"), f1 = phys(2, "f");
  const sr::Expression law =
      Add(Sub(Add(Mul(C(0.8), H1), Mul(C(b), f0)), Mul(C(0.002), Mul(f0, f0))), Mul(C(0.05), f1));
  return Div(Sub(law, C(sv["H"]["offset"].get<double>())), C(sv["H"]["scale"].get<double>()));
}

// A front whose only member is the law with coefficient b, written on the scaled regressors.
fs::path WriteLawFront(const TempDir& dir, const fs::path& ds, double b, const std::string& name) {
  const nlohmann::json meta = ReadJsonFile(ds / "dataset.json");
  const auto features = meta["features"].get<std::vector<std::string>>();
  EXPECT_EQ(features, (std::vector<std::string>{"H_t1", "f_t0", "f_t1"}));
  const auto& sv = meta["scaler"]["variables"];
  auto phys = [&](int i, const std::string& var) {
    return Add(C(sv[var]["offset"].get<double>()), Mul(C(sv[var]["scale"].get<double>()), V(i)));
  };
  const auto H1 = phys(0, "H"), f0 = phys(1, "f"), f1 = phys(2, "f");
  const sr::Expression law =
      Add(Sub(Add(Mul(C(0.8), H1), Mul(C(b), f0)), Mul(C(0.002), Mul(f0, f0))), Mul(C(0.05), f1));
  const double oH = sv["H"]["offset"].get<double>(), sH = sv["H"]["scale"].get<double>();
  const sr::Expression scaled = Div(Sub(law, C(oH)), C(sH));
  sr::ParetoFront f = test::MakeFront(features, "H_t0", meta, {scaled});
  const fs::path path = dir / (name + ".json");
  sr::WriteFront(path, f);
  return path;
}

struct Independent {
  double mse = 0, nrmse = 0;
  int rows = 0;
};

// MSE (z-scored) on measured rows and the free-run NRMSE of the law with coefficient b,
// computed from test.csv and the scaler alone.
Independent Compute(const fs::path& ds, double b) {
  const nlohmann::json meta = ReadJsonFile(ds / "dataset.json");
  const auto& sv = meta["scaler"]["variables"];
  const double oH = sv["H"]["offset"], sH = sv["H"]["scale"], of = sv["f"]["offset"],
               sf = sv["f"]["scale"];
  const CsvTable t = ReadCsv(ds / "test.csv");
  const int cH0 = t.RequireColumn("H_t0"), cH1 = t.RequireColumn("H_t1"),
            cf0 = t.RequireColumn("f_t0"), cf1 = t.RequireColumn("f_t1");
  Independent out;
  out.rows = static_cast<int>(t.rows.size());
  double se = 0, se_free = 0, lo = 1e300, hi = -1e300, H_free = oH + sH * t.rows[0][cH1];
  for (const auto& row : t.rows) {
    const double H0 = oH + sH * row[cH0], H1 = oH + sH * row[cH1], f0 = of + sf * row[cf0],
                 f1 = of + sf * row[cf1];
    const double e = (Law(H1, f0, f1, b) - H0) / sH;
    se += e * e;
    H_free = Law(H_free, f0, f1, b);
    se_free += (H_free - H0) * (H_free - H0);
    lo = std::min(lo, H0);
    hi = std::max(hi, H0);
  }
  out.mse = se / out.rows;
  out.nrmse = 100 * std::sqrt(se_free / out.rows) / (hi - lo);
  return out;
}

TEST(NarxValidateCli, ExactModelHasNoError) {
  TempDir dir;
  const fs::path ds = MakeDataset(dir);
  const fs::path front = WriteLawFront(dir, ds, kB, "exact");
  const auto r =
      RunSrmpc({"validate", "--front", front.string(), "--dataset", ds.string(), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key : {"test_mse", "test_mae", "one_step_mse", "free_run_nrmse", "complexity"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_LT(j["test_mse"].get<double>(), 1e-20);
  EXPECT_LT(j["test_mae"].get<double>(), 1e-9);
  EXPECT_LT(j["one_step_mse"].get<double>(), 1e-20);
  EXPECT_LT(j["free_run_nrmse"].get<double>(), 1e-8);
  EXPECT_EQ(j["complexity"],
            sr::Complexity(sr::ReadFront(front).members[0].expr, sr::ComplexityWeights{}));
  EXPECT_EQ(j["status"], "success");
  EXPECT_EQ(j["one_step_method"], "predictor");
}

TEST(NarxValidateCli, PerturbedModelMatchesIndependentMetrics) {
  TempDir dir;
  const fs::path ds = MakeDataset(dir);
  const fs::path front = WriteLawFront(dir, ds, kB * 1.02, "perturbed");
  const auto r = RunSrmpc({"validate", "--front", front.string(), "--dataset", ds.string(),
                           "--json", "--out", (dir / "val").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const Independent ref = Compute(ds, kB * 1.02);
  ASSERT_GT(ref.mse, 1e-6);  // the perturbation is visible
  EXPECT_NEAR(j["test_mse"].get<double>(), ref.mse, 1e-9 * ref.mse);
  // With ny = nu = 1 the realigned one-step prediction is the measured-row prediction.
  EXPECT_NEAR(j["one_step_mse"].get<double>(), j["test_mse"].get<double>(), 1e-9 * ref.mse);
  EXPECT_NEAR(j["free_run_nrmse"].get<double>(), ref.nrmse, 1e-8 * ref.nrmse);
  EXPECT_EQ(j["rows"], ref.rows);

  // The files: validation.json equals the printed object; one CSV row per test row.
  EXPECT_EQ(ReadJsonFile(dir / "val" / "validation.json"), j);
  const CsvTable csv = ReadCsv(dir / "val" / "validation.csv", {});
  ASSERT_EQ(static_cast<int>(csv.rows.size()), ref.rows);
  EXPECT_EQ(csv.columns, (std::vector<std::string>{"t", "measured", "one_step", "free_run"}));
  // t counts series samples: consecutive, the last one is the series' last sample (399).
  EXPECT_EQ(csv.rows.back()[0], 399);
  EXPECT_EQ(csv.rows.back()[0] - csv.rows.front()[0], ref.rows - 1);
  const CsvTable test = ReadCsv(ds / "test.csv");
  const nlohmann::json meta = ReadJsonFile(ds / "dataset.json");
  const double oH = meta["scaler"]["variables"]["H"]["offset"],
               sH = meta["scaler"]["variables"]["H"]["scale"];
  for (int i = 0; i < ref.rows; i += 17) {
    EXPECT_NEAR(csv.rows[i][1], oH + sH * test.rows[i][0], 1e-9) << i;
  }
}

// A front from the real `srmpc fit --dataset` (its metadata layout, not a hand-made one): the
// validated test MSE equals the member's MSE computed in the SR engine's own scaled space
// (sr::EvaluateRow on the scaled test.csv columns), i.e. the runtime's scale-in/scale-out
// round trip is exact.
TEST(NarxValidateCli, FitThenValidateAgreesWithTheEnginesScaledSpace) {
  TempDir dir;
  const fs::path ds = MakeDataset(dir);
  std::ofstream(dir / "opts.json")
      << R"({"niterations": 2, "populations": 4, "population_size": 20, "ncycles_per_iteration": 50,
             "binary_operators": ["+", "-", "*"], "unary_operators": []})";
  const fs::path front_path = dir / "front.json";
  const auto fit = RunSrmpc({"fit", "--dataset", ds.string(), "--target", "H_t0", "--options",
                             (dir / "opts.json").string(), "--seed", "1", "--threads", "1",
                             "--quiet", "--no-checkpoint", "--out", front_path.string()});
  ASSERT_EQ(fit.exit_code, 0) << fit.err;
  const auto r =
      RunSrmpc({"validate", "--front", front_path.string(), "--dataset", ds.string(), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);

  const sr::ParetoFront front = sr::ReadFront(front_path);
  const int pick = sr::SelectMember(front, "best");
  const sr::Expression& e = front.members[pick].expr;
  EXPECT_EQ(j["complexity"], front.members[pick].complexity);
  const CsvTable t = ReadCsv(ds / "test.csv");
  std::vector<int> cols;
  for (const auto& f : front.features) cols.push_back(t.RequireColumn(f));
  const int target = t.RequireColumn("H_t0");
  double se = 0;
  for (const auto& row : t.rows) {
    std::vector<double> x;
    for (int c : cols) x.push_back(row[c]);
    const double d = sr::EvaluateRow(e, x.data()) - row[target];
    se += d * d;
  }
  const double mse = se / t.rows.size();
  EXPECT_NEAR(j["test_mse"].get<double>(), mse, 1e-9 * mse + 1e-15);
  EXPECT_NEAR(j["one_step_mse"].get<double>(), mse, 1e-9 * mse + 1e-15);
}

TEST(NarxValidateCli, ErrorsNameTheFileAndLeaveNoOutput) {
  TempDir dir;
  const fs::path ds = MakeDataset(dir);
  const fs::path front = WriteLawFront(dir, ds, kB, "exact");
  const std::string out = (dir / "val").string();
  {
    const auto r = RunSrmpc({"validate", "--front", (dir / "nope.json").string(), "--dataset",
                             ds.string(), "--out", out});
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_NE(r.err.find("nope.json"), std::string::npos) << r.err;
  }
  {
    const auto r = RunSrmpc({"validate", "--front", front.string(), "--dataset",
                             (dir / "nods").string(), "--out", out});
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_NE(r.err.find("nods"), std::string::npos) << r.err;
  }
  {
    const auto r = RunSrmpc({"validate", "--front", front.string(), "--dataset", ds.string(),
                             "--complexity", "7", "--out", out});
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_NE(r.err.find("complexity 7"), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(out));
  {
    const auto r = RunSrmpc({"validate", "--front", front.string(), "--dataset", ds.string(),
                             "--index", "0", "--complexity", "1"});
    EXPECT_EQ(r.exit_code, 2);
  }
  // A stratified split has no consecutive test rows: refused, naming dataset.json.
  TempDir dir2;
  const fs::path strat = MakeDataset(dir2, "stratified");
  const auto r = RunSrmpc({"validate", "--front", front.string(), "--dataset", strat.string(),
                           "--split", "validation"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("dataset.json"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("chronological"), std::string::npos) << r.err;
}

// `srmpc extrapolation`: a two-member front (the first with a wrong gain b = 0.36, the second,
// more complex, the exact law) on one data set used as zone and envelope data. The exact member
// has no error anywhere and a lower in-zone loss, so the rule must pick it; the wrong one's 8-step
// error is above its one-step error (the lag feeds the error back).
TEST(NarxValidateCli, ExtrapolationRanksMembersAndPicksTheExactOne) {
  TempDir dir;
  const fs::path ds = MakeDataset(dir);
  const nlohmann::json meta = ReadJsonFile(ds / "dataset.json");
  const auto features = meta["features"].get<std::vector<std::string>>();
  sr::ParetoFront f =
      test::MakeFront(features, "H_t0", meta, {ScaledLaw(meta, 0.36), ScaledLaw(meta, kB)});
  const fs::path front = dir / "two.json";
  sr::WriteFront(front, f);
  const auto r = RunSrmpc({"extrapolation", "--front", front.string(), "--dataset", ds.string(),
                           "--envelope-dataset", ds.string(), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["schema"], "srmpc.extrapolation");
  EXPECT_EQ(j["horizon"], 8);
  ASSERT_EQ(j["members"].size(), 2u);
  EXPECT_EQ(j["selected_complexity"], f.members[1].complexity);
  const auto& wrong = j["members"][0];
  const auto& exact = j["members"][1];
  EXPECT_LT(exact["in_zone_loss"].get<double>(), 1e-20);
  EXPECT_LT(exact["envelope_mse"].get<double>(), 1e-20);
  EXPECT_GT(wrong["envelope_mse"].get<double>(), wrong["in_zone_loss"].get<double>());
  // Flag errors exit 2, a missing data set 1.
  EXPECT_EQ(RunSrmpc({"extrapolation", "--front", front.string(), "--dataset", ds.string(),
                      "--envelope-dataset", ds.string(), "--horizon", "0"})
                .exit_code,
            2);
  const auto missing = RunSrmpc({"extrapolation", "--front", front.string(), "--dataset",
                                 ds.string(), "--envelope-dataset", (dir / "nods").string()});
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("nods"), std::string::npos) << missing.err;
}

}  // namespace
}  // namespace srmpc::narx
