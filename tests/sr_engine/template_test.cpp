// Template expressions (template.h) and guesses: parsing and expansion, shared constant fits, a
// templated search that recovers a law with a repeated sub-expression the plain search misses at
// the same budget, JSON / parser / C round trips, v1 fronts, checkpoints, determinism, guesses.
#include "srmpc/sr_engine/template.h"

#include <dlfcn.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "mutation.h"
#include "srmpc/common/error.h"
#include "srmpc/sr_engine/export.h"
#include "srmpc/sr_engine/interpreter.h"
#include "srmpc/sr_engine/pareto.h"
#include "srmpc/sr_engine/parser.h"
#include "srmpc/sr_engine/search.h"

namespace srmpc::sr {
namespace {

const std::vector<std::string> kNames = {"x1", "x2", "x3", "x4", "x5"};
const char* kTemplate = "y = x3 + G(x1, x2) - G(x4, x5)";

double G(double a, double b) { return a * b + a * a; }

// y = x3 + G(x1, x2) - G(x4, x5), G = x1 x2 + x1^2, 200 rows on [-2, 2]^5.
Dataset LawData() {
  std::vector<std::vector<double>> cols(5);
  std::vector<double> y;
  Rng rng(42);
  for (int i = 0; i < 200; ++i) {
    double v[5];
    for (int f = 0; f < 5; ++f) {
      v[f] = 4 * rng.Uniform() - 2;
      cols[f].push_back(v[f]);
    }
    y.push_back(v[2] + G(v[0], v[1]) - G(v[3], v[4]));
  }
  Dataset d = MakeDataset(cols, y, kNames);
  d.target_name = "y";
  return d;
}

SearchOptions SmallBudget() {
  SearchOptions o;
  o.niterations = 5;
  o.populations = 8;
  o.ncycles_per_iteration = 100;
  o.early_stop_condition = 1e-12;
  return o;
}

double BestLoss(const SearchResult& r) {
  double best = INFINITY;
  for (const Member& m : r.front) best = std::min(best, m.loss);
  return best;
}

TEST(SrTemplate, ParseAndExpand) {
  const TemplateSpec t = ParseTemplate("y = F(x1, x2 * 2) + p1 * x3 * K(x3) - F(x4, x5)", kNames);
  EXPECT_EQ(t.target, "y");
  ASSERT_EQ(t.subs.size(), 2u);
  EXPECT_EQ(t.subs[0].name, "F");
  EXPECT_EQ(t.subs[0].arity, 2);
  EXPECT_EQ(t.subs[1].name, "K");
  EXPECT_EQ(t.subs[1].arity, 1);
  ASSERT_EQ(t.params, std::vector<std::string>{"p1"});
  EXPECT_EQ(t.calls.size(), 3u);
  EXPECT_EQ(CombinerToInfix(t), "F(x1, x2 * 2) + p1 * x3 * K(x3) - F(x4, x5)");

  const TemplateParts p = ParseParts(t, "F = a0 * a1 + 0.5; K(u) = cos(u) * 3; p1 = 1.25");
  EXPECT_EQ(TemplateComplexity(p, ComplexityWeights{}), 5 + 4);
  const Expression e = ExpandTemplate(t, p);
  const Expression shared = [&] {
    int nfree = 0;
    Expression s = ExpandTemplateShared(t, p, &nfree);
    EXPECT_EQ(nfree, 3);  // 0.5, 3, p1 (the 2 in "x2 * 2" is fixed)
    EXPECT_EQ(s.constants.size(), 4u);
    return s;
  }();
  auto F = [](double a, double b) { return a * b + 0.5; };
  Rng rng(3);
  for (int k = 0; k < 20; ++k) {
    double x[5];
    for (double& v : x) v = 4 * rng.Uniform() - 2;
    const double want = F(x[0], x[1] * 2) + 1.25 * x[2] * (std::cos(x[2]) * 3) - F(x[3], x[4]);
    EXPECT_NEAR(EvaluateRow(e, x), want, 1e-12);
    EXPECT_EQ(EvaluateRow(shared, x), EvaluateRow(e, x));
  }
  // Errors name the problem.
  auto message = [](const std::string& text) {
    try {
      ParseTemplate(text, kNames);
    } catch (const srmpc::Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message("y = x1 + x2").find("no sub-expression"), std::string::npos);
  EXPECT_NE(message("y = G(x1) + G(x1, x2)").find("arguments"), std::string::npos);
  EXPECT_NE(message("y = G(x9)").find("x9"), std::string::npos);
  EXPECT_NE(message("y = G(x1").find("unbalanced"), std::string::npos);
  EXPECT_THROW(ParseParts(t, "F = a0"), srmpc::Error);          // K missing
  EXPECT_THROW(ParseParts(t, "F = a0; K = a1"), srmpc::Error);  // K has one argument
}

TEST(SrTemplate, SharedConstantsAreFittedTogether) {
  // G(a0) = a0 * c appears twice; one parameter c = 0.7 and p1 = -2 are recovered.
  const TemplateSpec t = ParseTemplate("y = G(x1) + p1 * G(x2)", kNames);
  std::vector<std::vector<double>> cols(5);
  std::vector<double> y;
  for (int i = 0; i < 50; ++i) {
    for (int f = 0; f < 5; ++f) cols[f].push_back(std::sin(0.3 * i + f));
    y.push_back(0.7 * cols[0].back() - 2 * 0.7 * cols[1].back() + 0.1 * cols[1].back() * 0);
  }
  const Dataset d = MakeDataset(cols, y, kNames);
  TemplateParts p = ParseParts(t, "G = a0 * 1.5; p1 = 1");
  ConstantRefitOptions refit;  // the defaults: 100 iterations, no time bound
  const FitSummary s = RefitTemplateConstants(t, d.view(), d.y.data(), refit, &p);
  EXPECT_EQ(s.status, FitStatus::kImproved);
  EXPECT_NEAR(p.subs[0].constants[0], 0.7, 1e-9);
  EXPECT_NEAR(p.params[0], -2, 1e-9);
}

TEST(SrTemplate, TemplatedSearchRecoversARepeatedSubexpressionThePlainSearchMisses) {
  const Dataset d = LawData();
  for (unsigned long long seed : {1ULL, 2ULL, 3ULL}) {
    SearchOptions o = SmallBudget();
    o.seed = seed;
    RunControl c;
    c.threads = 1;
    SearchOptions ot = o;
    ot.template_expression = kTemplate;
    const SearchResult rt = RunSearch(d, ot, c);
    EXPECT_LT(BestLoss(rt), 1e-20) << "seed " << seed;
    bool exact_at_5 = false;
    for (const Member& m : rt.front) exact_at_5 |= m.complexity == 5 && m.loss < 1e-20;
    EXPECT_TRUE(exact_at_5) << "seed " << seed << ": G(a0, a1) = a0 * (a0 + a1) has complexity 5";
    // The plain search gets the same number of iterations (not wall time) and does not get close.
    const SearchResult rp = RunSearch(d, o, c);
    EXPECT_EQ(rp.summary.iterations, o.niterations) << "seed " << seed;
    EXPECT_GT(BestLoss(rp), 1e-3) << "seed " << seed;
  }
}

TEST(SrTemplate, SameSeedSameFrontForAnyThreadCount) {
  const Dataset d = LawData();
  SearchOptions o = SmallBudget();
  o.early_stop_condition = -1;
  o.niterations = 3;
  o.template_expression = "y = x3 + G(x1, x2) - G(x4, x5) + p1 * K(x3)";
  DatasetBundle b;
  b.train = d;
  std::string dumps[2];
  for (int threads : {1, 2}) {
    RunControl c;
    c.threads = threads;
    dumps[threads - 1] = FrontToJson(MakeFront(RunSearch(d, o, c), o, b)).dump();
  }
  EXPECT_EQ(dumps[0], dumps[1]);
}

TEST(SrTemplate, CheckpointResumeContinuesExactly) {
  const Dataset d = LawData();
  SearchOptions o = SmallBudget();
  o.early_stop_condition = -1;
  o.populations = 4;
  o.ncycles_per_iteration = 20;
  o.template_expression = "y = x3 + G(x1, x2) - G(x4, x5) + p1 * K(x3)";
  test::TempDir dir;
  const std::string ck = (dir / "ck.json").string();
  SearchOptions o3 = o, o6 = o;
  o3.niterations = 3;
  o6.niterations = 6;
  RunControl first;
  first.threads = 1;
  first.checkpoint_path = ck;
  RunSearch(d, o3, first);
  SearchOptions stored;
  const SearchState state = ReadCheckpoint(ck, &stored);
  EXPECT_EQ(stored.template_expression, o.template_expression);
  RunControl resume;
  resume.threads = 1;
  resume.resume = &state;
  const SearchResult resumed = RunSearch(d, o6, resume);
  RunControl plain;
  plain.threads = 1;
  const SearchResult whole = RunSearch(d, o6, plain);
  ASSERT_EQ(resumed.front.size(), whole.front.size());
  for (std::size_t k = 0; k < whole.front.size(); ++k) {
    EXPECT_EQ(resumed.front[k].expr, whole.front[k].expr);
    EXPECT_EQ(resumed.front[k].parts, whole.front[k].parts);
    EXPECT_EQ(resumed.front[k].loss, whole.front[k].loss);
  }
  // A checkpoint of a templated run does not resume a plain one.
  SearchOptions no_template = o6;
  no_template.template_expression.clear();
  EXPECT_THROW(RunSearch(d, no_template, resume), srmpc::Error);
}

// A templated front with two sub-expressions and a parameter, from a short search.
ParetoFront TemplatedFront() {
  const Dataset d = LawData();
  SearchOptions o = SmallBudget();
  o.niterations = 2;
  o.early_stop_condition = -1;
  o.unary_operators = {"cos", "exp"};
  o.template_expression = "y = x3 + G(x1, x2) - G(x4, x5) + p1 * K(x3)";
  RunControl c;
  c.threads = 1;
  DatasetBundle b;
  b.train = d;
  return MakeFront(RunSearch(d, o, c), o, b);
}

// A member's "template" object is read through JsonReader: an ill-typed field fails with the
// front's name and the field's whole path.
TEST(SrTemplate, BadTemplatePartsNameTheFieldPath) {
  const nlohmann::json j = FrontToJson(TemplatedFront());
  const auto expect = [&](const std::function<void(nlohmann::json*)>& spoil,
                          const std::string& path) {
    nlohmann::json bad = j;
    spoil(&bad["front"][0]["template"]);
    const std::string m = srmpc::test::ErrorMessage([&] { FrontFromJson(bad, "f.json"); });
    EXPECT_EQ(m.rfind("f.json: front[0].template." + path + ": must be", 0), 0u) << m;
  };
  expect([](nlohmann::json* t) { (*t)["parameters"][0]["value"] = "two"; }, "parameters[0].value");
  expect([](nlohmann::json* t) { (*t)["subexpressions"][1]["name"] = "Q"; },
         "subexpressions[1].name");
  expect([](nlohmann::json* t) { (*t)["subexpressions"] = 3; }, "subexpressions");
  expect([](nlohmann::json* t) { (*t)["subexpressions"].erase(1); }, "subexpressions");
}

TEST(SrTemplate, FrontJsonRoundTripAndV1Files) {
  const ParetoFront f = TemplatedFront();
  ASSERT_FALSE(f.members.empty());
  const nlohmann::json j = FrontToJson(f);
  EXPECT_EQ(j["schema_version"], 3);
  EXPECT_EQ(j["template"], f.template_expression);
  const ParetoFront back = FrontFromJson(j, "test");
  ASSERT_EQ(back.members.size(), f.members.size());
  const TemplateSpec spec = back.Template();
  for (std::size_t k = 0; k < f.members.size(); ++k) {
    ASSERT_FALSE(f.members[k].parts.empty());
    EXPECT_EQ(back.members[k].parts, f.members[k].parts);
    EXPECT_EQ(back.members[k].expr, f.members[k].expr);
    EXPECT_EQ(ExpandTemplate(spec, back.members[k].parts), back.members[k].expr);
    // The definitions string parses back to the same parts.
    EXPECT_EQ(ParseParts(spec, PartsToString(spec, f.members[k].parts)), f.members[k].parts);
  }
  EXPECT_EQ(FrontToJson(back).dump(), j.dump());
  // A member whose stored expansion does not match its sub-expressions is rejected.
  nlohmann::json bad = j;
  bad["front"][0]["template"]["subexpressions"][0]["nodes"] =
      nlohmann::json::array({{"var", 0, 1, 0}});
  bad["front"][0]["template"]["subexpressions"][0]["constants"] = nlohmann::json::array();
  if (!(ExpandTemplate(spec, PartsFromJson(spec, JsonReader(bad["front"][0]["template"], "t"))) ==
        f.members[0].expr)) {
    EXPECT_THROW(FrontFromJson(bad, "test"), srmpc::Error);
  }
  // Version 1 files (no template) still load; the golden file is the one pareto_test keeps.
  const ParetoFront v1 =
      ReadFront(std::filesystem::path(SRMPC_SR_DATA_DIR) / "golden_front_v1.json");
  EXPECT_TRUE(v1.template_expression.empty());
  EXPECT_FALSE(v1.members.empty());
  for (const FrontMember& m : v1.members) EXPECT_TRUE(m.parts.empty());
}

TEST(SrTemplate, PartsStringRoundTripOfRandomSubexpressions) {
  const TemplateSpec t = ParseTemplate("y = x3 + G(x1, x2) - G(x4, x5) + p1 * K(x3) + p2", kNames);
  SearchOptions o;
  o.unary_operators = {"sin", "cos", "exp", "log", "sqrt", "square", "abs", "neg", "inv"};
  o.binary_operators = {"+", "-", "*", "/", "pow"};
  const internal::Grammar g2(o, 2), g1(o, 1);
  Rng rng(7);
  for (int k = 0; k < 300; ++k) {
    TemplateParts p;
    p.subs = {g2.RandomTree(rng, 1 + rng.Int(8)), g1.RandomTree(rng, 1 + rng.Int(5))};
    p.params = {(rng.Uniform() - 0.5) * 1e3, rng.Normal()};
    const TemplateParts back = ParseParts(t, PartsToString(t, p));
    ASSERT_TRUE(CheckTemplateParts(t, back, nullptr));
    // Printing is a fixed point, and the expansions evaluate bitwise identically.
    EXPECT_EQ(PartsToString(t, back), PartsToString(t, p));
    const Expression a = ExpandTemplate(t, p), b = ExpandTemplate(t, back);
    double x[5];
    for (double& v : x) v = 4 * rng.Uniform() - 2;
    const double va = EvaluateRow(a, x), vb = EvaluateRow(b, x);
    EXPECT_TRUE(va == vb || (std::isnan(va) && std::isnan(vb))) << PartsToString(t, p);
  }
}

TEST(SrTemplate, CExportOfTheExpansionMatchesTheInterpreter) {
  if (std::system("cc --version > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "no C compiler (cc) on PATH";
  const ParetoFront f = TemplatedFront();
  test::TempDir dir;
  {
    std::ofstream src(dir / "m.c");
    for (std::size_t k = 0; k < f.members.size(); ++k) {
      src << ExportExpression(f.members[k].expr, f.features, ExportFormat::kC,
                              "m" + std::to_string(k))
          << "\n";
    }
  }
  const std::string cmd =
      "cc -std=c99 -O2 -shared -fPIC -ffp-contract=off -Wall -Wextra -pedantic -Werror -o '" +
      (dir / "m.so").string() + "' '" + (dir / "m.c").string() + "' -lm 2> '" +
      (dir / "cc.log").string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << test::ReadFile(dir / "cc.log");
  void* lib = dlopen((dir / "m.so").c_str(), RTLD_NOW | RTLD_LOCAL);
  ASSERT_NE(lib, nullptr) << dlerror();
  using ValueFn = double (*)(const double*);
  using GradFn = double (*)(const double*, double*);
  Rng rng(5);
  for (std::size_t k = 0; k < f.members.size(); ++k) {
    const std::string name = "m" + std::to_string(k);
    auto value = reinterpret_cast<ValueFn>(dlsym(lib, name.c_str()));
    auto grad = reinterpret_cast<GradFn>(dlsym(lib, (name + "_grad").c_str()));
    ASSERT_TRUE(value && grad);
    for (int r = 0; r < 20; ++r) {
      double x[5], g[5], gi[5];
      for (double& v : x) v = 4 * rng.Uniform() - 2;
      const double want = EvaluateRow(f.members[k].expr, x);
      const double vg_want = ValueAndGradient(f.members[k].expr, x, 5, gi);
      const double got = value(x), vg = grad(x, g);
      auto close = [](double a, double b) {
        return (std::isnan(a) && std::isnan(b)) || a == b ||
               std::abs(a - b) <= 1e-12 * std::max(std::abs(a), std::abs(b));
      };
      EXPECT_TRUE(close(got, want)) << name << ": " << got << " vs " << want;
      EXPECT_TRUE(close(vg, vg_want)) << name;
      for (int i = 0; i < 5; ++i) EXPECT_TRUE(close(g[i], gi[i])) << name << " d/dx" << i;
    }
  }
  dlclose(lib);
  // LaTeX and sympy show the sub-expression once and the expanded equation.
  const TemplateSpec spec = f.Template();
  const FrontMember& m = f.members.back();
  const std::string sympy = TemplateToSympy(spec, m.parts, f.target);
  EXPECT_EQ(sympy.rfind("# G(a0, a1) = ", 0), 0u) << sympy;
  EXPECT_NE(sympy.find("# y = "), std::string::npos);
  EXPECT_EQ(sympy.substr(sympy.rfind('\n') + 1), ToSympy(m.expr, f.features));
  const std::string latex = TemplateToLatex(spec, m.parts, f.target);
  EXPECT_EQ(latex.rfind("G\\left(a_{0}, a_{1}\\right) = ", 0), 0u) << latex;
  EXPECT_NE(latex.find("G\\left(x_{1}, x_{2}\\right)"), std::string::npos) << latex;
}

TEST(SrTemplate, GuessesSeedThePopulation) {
  const Dataset d = LawData();
  SearchOptions o = SmallBudget();
  o.niterations = 1;
  o.ncycles_per_iteration = 1;
  o.populations = 2;
  o.population_size = 20;
  o.early_stop_condition = -1;
  RunControl c;
  c.threads = 1;
  // Plain: the exact law with wrong constants; they are refitted.
  o.guesses = nlohmann::json::array({"x3 + 0.9 * (x1 * x2 + x1 * x1) - 1.2 * (x4 * x5 + x4 * x4)"});
  EXPECT_LT(BestLoss(RunSearch(d, o, c)), 1e-20);
  // Without the guess the same budget finds nothing close.
  SearchOptions none = o;
  none.guesses = nlohmann::json::array();
  EXPECT_GT(BestLoss(RunSearch(d, none, c)), 1e-3);
  // Templated: the sub-expression in both guess forms.
  o.template_expression = kTemplate;
  for (const nlohmann::json& g : {nlohmann::json("G = a0 * a1 + 0.8 * a0 * a0"),
                                  nlohmann::json({{"G(u, v)", "u * v + u * u"}})}) {
    o.guesses = nlohmann::json::array({g});
    const SearchResult r = RunSearch(d, o, c);
    EXPECT_LT(BestLoss(r), 1e-20) << g.dump();
  }
  // A bad guess names itself.
  o.guesses = nlohmann::json::array({"G = a0", "G = a7"});
  try {
    RunSearch(d, o, c);
    ADD_FAILURE() << "no error";
  } catch (const srmpc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("guesses[1]"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace srmpc::sr
