// NarxModel: physical-unit evaluation through the dataset's scaler, gradients, member selection
// and the errors of malformed fronts. Every expected value is computed independently in the
// test (the scaled expression written out with <cmath>, central differences).
#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "runtime_test_util.h"
#include "srmpc/common/error.h"
#include "srmpc/narx/model.h"
#include "srmpc/sr_engine/pareto.h"
#include "srmpc/sr_engine/template.h"

namespace srmpc::narx {
namespace {

using namespace srmpc::narx::test;

const std::vector<std::string> kFeatures = {"H_t1", "f_t0", "f_t1", "zc_t0", "zc_t1"};
const ScaleMap kScales = {
    {"H", {30.0, 12.0}}, {"f", {45.0, 8.66}}, {"zc", {0.34, 0.14}}, {"qc", {2.0, 0.7}}};

// F(s) = 0.8 s0 + sin(s1) s4 - exp(0.3 s2) + s3 / (2 + s1 s1) + tanh(s0 s4), on scaled values.
sr::Expression Expr() {
  return Add(Add(Sub(Add(Mul(C(0.8), V(0)), Mul(Sin(V(1)), V(4))), Exp(Mul(C(0.3), V(2)))),
                 Div(V(3), Add(C(2.0), Mul(V(1), V(1))))),
             Tanh(Mul(V(0), V(4))));
}
double ExprByHand(const double* s) {
  return 0.8 * s[0] + std::sin(s[1]) * s[4] - std::exp(0.3 * s[2]) + s[3] / (2.0 + s[1] * s[1]) +
         std::tanh(s[0] * s[4]);
}

NarxModel Model() {
  const auto front =
      MakeFront(kFeatures, "H_t0", DatasetJson("H", {"H", "qc"}, {"f", "zc"}, kScales), {Expr()});
  return NarxModel::FromFront(front, 0, "mem.json");
}

// Physical regressor values around the ESP operating range.
std::vector<double> RandomPoint(std::mt19937_64* rng) {
  std::uniform_real_distribution<double> H(15, 60), f(30, 60), zc(0.1, 0.58);
  return {H(*rng), f(*rng), f(*rng), zc(*rng), zc(*rng)};
}

TEST(NarxModelRuntime, RegressorsFromFeatureNames) {
  const NarxModel m = Model();
  EXPECT_EQ(m.output(), "H");
  ASSERT_EQ(m.num_regressors(), 5);
  EXPECT_EQ(m.regressors()[0].variable, "H");
  EXPECT_EQ(m.regressors()[0].lag, 1);
  EXPECT_TRUE(m.regressors()[0].is_output);
  EXPECT_EQ(m.regressors()[2].variable, "f");
  EXPECT_EQ(m.regressors()[2].lag, 1);
  EXPECT_FALSE(m.regressors()[2].is_output);
  EXPECT_EQ(m.regressors()[3].lag, 0);
  EXPECT_DOUBLE_EQ(m.regressors()[3].scaling.offset, 0.34);
  EXPECT_DOUBLE_EQ(m.regressors()[3].scaling.scale, 0.14);
  EXPECT_DOUBLE_EQ(m.output_offset(), 30.0);
  EXPECT_DOUBLE_EQ(m.output_scale(), 12.0);
  EXPECT_EQ(m.RegressorIndex("zc_t1"), 4);
  EXPECT_EQ(m.RegressorIndex("qc_t1"), -1);
  EXPECT_EQ(m.max_output_lag(), 1);
  EXPECT_EQ(m.max_input_lag(), 1);
  EXPECT_EQ(m.complexity(), sr::Complexity(Expr(), sr::ComplexityWeights{}));
  EXPECT_NE(m.Infix().find("zc_t1"), std::string::npos);
}

TEST(NarxModelRuntime, ParseRegressorName) {
  std::string var;
  int lag = -1;
  EXPECT_TRUE(ParseRegressorName("H_t12", &var, &lag));
  EXPECT_EQ(var, "H");
  EXPECT_EQ(lag, 12);
  EXPECT_TRUE(ParseRegressorName("p_in_t0", &var, &lag));  // underscores in the variable
  EXPECT_EQ(var, "p_in");
  EXPECT_EQ(lag, 0);
  EXPECT_FALSE(ParseRegressorName("H", &var, &lag));
  EXPECT_FALSE(ParseRegressorName("H_t", &var, &lag));
  EXPECT_FALSE(ParseRegressorName("_t1", &var, &lag));
  EXPECT_FALSE(ParseRegressorName("H_tx", &var, &lag));
}

TEST(NarxModelRuntime, PhysicalValueIsUnscaledScaledExpression) {
  const NarxModel m = Model();
  std::mt19937_64 rng(7);
  const std::vector<std::pair<double, double>> sc = {
      kScales.at("H"), kScales.at("f"), kScales.at("f"), kScales.at("zc"), kScales.at("zc")};
  for (int trial = 0; trial < 200; ++trial) {
    const auto x = RandomPoint(&rng);
    double s[5];
    for (int i = 0; i < 5; ++i) s[i] = (x[i] - sc[i].first) / sc[i].second;
    const double expected = 30.0 + 12.0 * ExprByHand(s);
    EXPECT_NEAR(m.Evaluate(x.data()), expected, 1e-12 * std::max(1.0, std::abs(expected)));
    double g[5];
    EXPECT_NEAR(m.ValueAndGradient(x.data(), g), expected,
                1e-12 * std::max(1.0, std::abs(expected)));
  }
}

TEST(NarxModelRuntime, GradientMatchesCentralDifferences) {
  const NarxModel m = Model();
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 100; ++trial) {
    auto x = RandomPoint(&rng);
    double g[5];
    m.ValueAndGradient(x.data(), g);
    for (int i = 0; i < 5; ++i) {
      const double h = 1e-5 * std::max(0.1, std::abs(x[i]));
      auto xp = x, xm = x;
      xp[i] += h;
      xm[i] -= h;
      const double fd = (m.Evaluate(xp.data()) - m.Evaluate(xm.data())) / (2 * h);
      EXPECT_NEAR(g[i], fd, 1e-6 * std::max(1.0, std::abs(fd)))
          << "regressor " << i << " trial " << trial;
    }
  }
}

// More regressors than one Jet pass holds (kJetWidth = 8): the chunked gradient, cross-output
// regressors (qc is an output through variables[].kind) and lags up to 3.
TEST(NarxModelRuntime, ManyRegressorsCrossOutputsAndLongLags) {
  const std::vector<std::string> features = {"H_t1", "H_t2", "H_t3",  "qc_t1", "qc_t2", "f_t0",
                                             "f_t1", "f_t2", "zc_t0", "zc_t1", "zc_t2"};
  const int n = static_cast<int>(features.size());
  ASSERT_GT(n, kJetWidth);
  // sum_i c_i s_i s_{i+1} + sin(s_0): every regressor enters non-linearly.
  sr::Expression e = Sin(V(0));
  for (int i = 0; i < n; ++i) e = Add(e, Mul(C(0.1 * (i + 1)), Mul(V(i), V((i + 1) % n))));
  const auto front =
      MakeFront(features, "H_t0", DatasetJson("H", {"H", "qc"}, {"f", "zc"}, kScales), {e});
  const NarxModel m = NarxModel::FromFront(front, 0, "many.json");
  EXPECT_TRUE(m.regressors()[3].is_output);
  EXPECT_EQ(m.regressors()[3].variable, "qc");
  EXPECT_EQ(m.max_output_lag(), 3);
  EXPECT_EQ(m.max_input_lag(), 2);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-2, 2);
  for (int trial = 0; trial < 30; ++trial) {
    std::vector<double> x(n);
    for (int i = 0; i < n; ++i) {
      const auto& os = kScales.at(m.regressors()[i].variable);
      x[i] = os.first + os.second * u(rng);
    }
    std::vector<double> g(n);
    const double v = m.ValueAndGradient(x.data(), g.data());
    EXPECT_NEAR(v, m.Evaluate(x.data()), 1e-12 * std::max(1.0, std::abs(v)));
    for (int i = 0; i < n; ++i) {
      const double h = 1e-5 * std::max(0.1, std::abs(x[i]));
      auto xp = x, xm = x;
      xp[i] += h;
      xm[i] -= h;
      const double fd = (m.Evaluate(xp.data()) - m.Evaluate(xm.data())) / (2 * h);
      EXPECT_NEAR(g[i], fd, 1e-6 * std::max(1.0, std::abs(fd))) << features[i];
    }
  }
}

TEST(NarxModelRuntime, RawDatasetNeedsNoScaler) {
  nlohmann::json ds = DatasetJson("H", {"H"}, {"f", "zc"}, kScales, /*raw=*/true);
  ds.erase("scaler");
  const auto front = MakeFront(kFeatures, "H_t0", ds, {Expr()});
  const NarxModel m = NarxModel::FromFront(front, 0, "raw.json");
  const double x[5] = {40, 50, 49, 0.3, 0.31};
  EXPECT_NEAR(m.Evaluate(x), ExprByHand(x), 1e-12 * std::abs(ExprByHand(x)));
}

TEST(NarxModelRuntime, FromFileSelectsMember) {
  srmpc::test::TempDir dir;
  const auto path = dir / "front.json";
  // Members: s0, s0 + s1, s0 * s1 + s3 (complexities 1, 3, 5: one per node).
  const auto front = MakeFront(kFeatures, "H_t0", DatasetJson("H", {"H"}, {"f", "zc"}, kScales),
                               {V(0), Add(V(0), V(1)), Add(Mul(V(0), V(1)), V(3))});
  sr::WriteFront(path, front);
  const double x[5] = {40, 50, 49, 0.3, 0.31};
  const double s0 = (40 - 30.0) / 12.0, s1 = (50 - 45.0) / 8.66, s3 = (0.3 - 0.34) / 0.14;
  const NarxModel c2 = NarxModel::FromFile(path, MemberSelection::Complexity(3));
  EXPECT_NEAR(c2.Evaluate(x), 30 + 12 * (s0 + s1), 1e-12);
  EXPECT_NE(c2.source().find("complexity=3"), std::string::npos);
  const NarxModel i2 = NarxModel::FromFile(path, MemberSelection::Index(2));
  EXPECT_NEAR(i2.Evaluate(x), 30 + 12 * (s0 * s1 + s3), 1e-12);
  EXPECT_EQ(i2.complexity(), 5);
  const std::string err =
      srmpc::test::ErrorMessage([&] { NarxModel::FromFile(path, MemberSelection::Complexity(9)); });
  EXPECT_NE(err.find(path.string()), std::string::npos) << err;
}

// A templated member (front JSON v2) runs on its stored expansion: values against the scaled
// law written out by hand, gradients against central differences.
TEST(NarxModelRuntime, TemplatedMemberRunsOnItsExpansion) {
  srmpc::test::TempDir dir;
  const auto path = dir / "templated.json";
  const std::string tmpl = "H_t0 = H_t1 + G(f_t0, zc_t0) - G(f_t1, zc_t1)";
  const sr::TemplateSpec spec = sr::ParseTemplate(tmpl, kFeatures);
  const sr::TemplateParts parts = sr::ParseParts(spec, "G = a0 * a1 + 0.5 * a0 * a0 - cube(a1)");
  auto front = MakeFront(kFeatures, "H_t0", DatasetJson("H", {"H"}, {"f", "zc"}, kScales),
                         {sr::ExpandTemplate(spec, parts)});
  front.template_expression = tmpl;
  front.members[0].parts = parts;
  front.members[0].complexity = sr::TemplateComplexity(parts, sr::ComplexityWeights{});
  sr::WriteFront(path, front);
  const NarxModel m = NarxModel::FromFile(path, MemberSelection::Index(0));
  auto G = [](double a, double b) { return a * b + 0.5 * a * a - b * b * b; };
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 50; ++trial) {
    auto x = RandomPoint(&rng);
    const double s0 = (x[0] - 30.0) / 12.0, f0 = (x[1] - 45.0) / 8.66, f1 = (x[2] - 45.0) / 8.66,
                 z0 = (x[3] - 0.34) / 0.14, z1 = (x[4] - 0.34) / 0.14;
    EXPECT_NEAR(m.Evaluate(x.data()), 30 + 12 * (s0 + G(f0, z0) - G(f1, z1)), 1e-9);
    double g[5];
    m.ValueAndGradient(x.data(), g);
    for (int i = 0; i < 5; ++i) {
      const double h = 1e-5 * std::max(0.1, std::abs(x[i]));
      auto xp = x, xm = x;
      xp[i] += h;
      xm[i] -= h;
      const double fd = (m.Evaluate(xp.data()) - m.Evaluate(xm.data())) / (2 * h);
      EXPECT_NEAR(g[i], fd, 1e-6 * std::max(1.0, std::abs(fd))) << "regressor " << i;
    }
  }
}

// Each malformed front fails with a message naming the file and what is wrong.
TEST(NarxModelRuntime, BadFrontsNameTheFile) {
  srmpc::test::TempDir dir;
  struct Case {
    std::string name;
    std::vector<std::string> features;
    nlohmann::json dataset;
    std::string expect;
  };
  nlohmann::json no_scaler = DatasetJson("H", {"H"}, {"f", "zc"}, kScales);
  no_scaler.erase("scaler");
  ScaleMap no_zc = kScales;
  no_zc.erase("zc");
  // The scaler is read by narx::Scaler, whose errors carry the JSON path inside the front.
  nlohmann::json text_scale = DatasetJson("H", {"H"}, {"f", "zc"}, kScales);
  text_scale["scaler"]["variables"]["H"]["scale"] = "x";
  nlohmann::json zero_scale = DatasetJson("H", {"H"}, {"f", "zc"}, kScales);
  zero_scale["scaler"]["variables"]["f"]["scale"] = 0.0;
  const std::vector<Case> cases = {
      {"no_scaler", kFeatures, no_scaler, "scaler"},
      {"unknown_var",
       {"H_t1", "f_t0", "f_t1", "p_t0", "zc_t1"},
       DatasetJson("H", {"H"}, {"f", "zc"}, kScales),
       "'p'"},
      {"no_lag",
       {"H_t1", "f_t0", "f_t1", "zc", "zc_t1"},
       DatasetJson("H", {"H"}, {"f", "zc"}, kScales),
       "<variable>_t<lag>"},
      {"unscaled_var", kFeatures, DatasetJson("H", {"H"}, {"f", "zc"}, no_zc), "zc"},
      {"output_lag0",
       {"H_t1", "f_t0", "f_t1", "H_t0", "zc_t1"},
       DatasetJson("H", {"H"}, {"f", "zc"}, kScales),
       "lag >= 1"},
      {"no_metadata", kFeatures, nlohmann::json::object(), "dataset metadata"},
      {"text_scale", kFeatures, text_scale,
       ": dataset.dataset_json.scaler.variables.H.scale: must be a finite number"},
      {"zero_scale", kFeatures, zero_scale,
       ": dataset.dataset_json.scaler.variables.f.scale: must be > 0"},
  };
  for (const Case& c : cases) {
    auto front = MakeFront(c.features, "H_t0", c.dataset, {Expr()});
    if (c.dataset.empty()) front.dataset = nlohmann::json::object();
    const auto path = dir / (c.name + ".json");
    sr::WriteFront(path, front);
    const std::string err = srmpc::test::ErrorMessage([&] { NarxModel::FromFile(path); });
    EXPECT_NE(err.find(path.string()), std::string::npos) << c.name << ": " << err;
    EXPECT_NE(err.find(c.expect), std::string::npos) << c.name << ": " << err;
  }
}

// A hand-typed equation (sr::ParseInfix) over the dataset's regressor names.
TEST(NarxModelRuntime, FromInfixScaledAndPhysical) {
  nlohmann::json meta = DatasetJson("H", {"H", "qc"}, {"f", "zc"}, kScales);
  meta["features"] = kFeatures;
  const double x[5] = {40, 50, 49, 0.3, 0.31};
  double s[5];
  const std::vector<std::pair<double, double>> sc = {
      kScales.at("H"), kScales.at("f"), kScales.at("f"), kScales.at("zc"), kScales.at("zc")};
  for (int i = 0; i < 5; ++i) s[i] = (x[i] - sc[i].first) / sc[i].second;
  // On scaled variables (as the SR engine fits them): the same value as the built expression.
  const NarxModel scaled = NarxModel::FromInfix(
      "0.8 * H_t1 + sin(f_t0) * zc_t1 - exp(0.3 * f_t1) + zc_t0 / (2 + f_t0 * f_t0) + tanh(H_t1 * "
      "zc_t1)",
      meta,
      /*scaled=*/true, "typed");
  EXPECT_NEAR(scaled.Evaluate(x), 30 + 12 * ExprByHand(s), 1e-12 * 40);
  EXPECT_EQ(scaled.output(), "H");
  EXPECT_GT(scaled.complexity(), 10);
  // On physical variables: no scaler at all.
  const NarxModel phys =
      NarxModel::FromInfix("H_t1 + 0.5 * (f_t0 - f_t1) - 2 * zc_t0", meta, false, "typed");
  EXPECT_NEAR(phys.Evaluate(x), 40 + 0.5 * (50 - 49) - 2 * 0.3, 1e-12);
  double g[5];
  phys.ValueAndGradient(x, g);
  EXPECT_NEAR(g[0], 1.0, 1e-15);
  EXPECT_NEAR(g[1], 0.5, 1e-15);
  EXPECT_NEAR(g[2], -0.5, 1e-15);
  EXPECT_NEAR(g[3], -2.0, 1e-15);
  EXPECT_EQ(g[4], 0.0);
  // A typo points at its column and names the source.
  const std::string err = srmpc::test::ErrorMessage(
      [&] { NarxModel::FromInfix("H_t1 + Hq_t1", meta, true, "typed.txt"); });
  EXPECT_NE(err.find("typed.txt"), std::string::npos) << err;
  EXPECT_NE(err.find("column 8"), std::string::npos) << err;
}

}  // namespace
}  // namespace srmpc::narx
