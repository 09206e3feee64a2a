#include "srmpc/sr_engine/options.h"

#include <gtest/gtest.h>

#include "srmpc/common/error.h"

namespace srmpc::sr {
namespace {

TEST(SrOptions, DefaultsAreValidAndArePySRs) {
  SearchOptions o;
  std::string err;
  EXPECT_TRUE(o.IsValid(&err)) << err;
  // PySR's current defaults (PySRRegressor signature).
  EXPECT_EQ(o.populations, 31);
  EXPECT_EQ(o.population_size, 27);
  EXPECT_EQ(o.ncycles_per_iteration, 380);
  EXPECT_EQ(o.tournament_selection_n, 15);
  EXPECT_DOUBLE_EQ(o.tournament_selection_p, 0.982);
  EXPECT_DOUBLE_EQ(o.optimize_probability, 0.14);
  EXPECT_DOUBLE_EQ(o.mutation_weights.rotate_tree, 4.26);
  EXPECT_DOUBLE_EQ(o.crossover_probability, 0.0259);
  EXPECT_DOUBLE_EQ(o.adaptive_parsimony_scaling, 1040.0);
  EXPECT_EQ(o.maxsize, 30);
}

TEST(SrOptions, JsonRoundTrip) {
  SearchOptions o;
  o.unary_operators = {"sin", "exp"};
  o.maxsize = 17;
  o.constraints = {{"pow", {-1, 1}}};
  o.nested_constraints = {{"sin", {{"sin", 0}}}};
  o.binary_operators.push_back("pow");
  o.mutation_weights.add_node = 0.5;
  o.seed = 12345678901234ULL;
  const SearchOptions back = OptionsFromJson(ToJson(o), "test");
  EXPECT_EQ(ToJson(back), ToJson(o));
  EXPECT_EQ(back.maxsize, 17);
  EXPECT_EQ(back.seed, 12345678901234ULL);
  EXPECT_DOUBLE_EQ(back.mutation_weights.add_node, 0.5);
  std::string err;
  EXPECT_TRUE(back.IsValid(&err)) << err;
}

TEST(SrOptions, PySRStyleTopLevelWeights) {
  const auto j = nlohmann::json::parse(R"({"weight_rotate_tree": 1.0, "populations": 4})");
  const SearchOptions o = OptionsFromJson(j, "opts.json");
  EXPECT_DOUBLE_EQ(o.mutation_weights.rotate_tree, 1.0);
  EXPECT_EQ(o.populations, 4);
}

TEST(SrOptions, UnknownKeysAndWrongTypesAreClearErrors) {
  try {
    OptionsFromJson(nlohmann::json::parse(R"({"populatons": 4})"), "opts.json");
    FAIL() << "no error";
  } catch (const srmpc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown option 'populatons'"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("opts.json"), std::string::npos);
  }
  try {
    OptionsFromJson(nlohmann::json::parse(R"({"maxsize": "big"})"), "opts.json");
    FAIL() << "no error";
  } catch (const srmpc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("opts.json: maxsize: must be an integer"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(OptionsFromJson(nlohmann::json::parse(R"({"maxsize": 2.5})"), "o"), srmpc::Error);
}

TEST(SrOptions, InvalidValuesAndUnknownOperators) {
  std::string err;
  SearchOptions o;
  o.unary_operators = {"sine"};
  EXPECT_FALSE(o.IsValid(&err));
  EXPECT_NE(err.find("unknown unary operator 'sine'"), std::string::npos) << err;
  o = SearchOptions();
  o.binary_operators = {"+", "sin"};
  EXPECT_FALSE(o.IsValid(&err));
  EXPECT_NE(err.find("not a binary operator"), std::string::npos) << err;
  o = SearchOptions();
  o.maxsize = 2;
  EXPECT_FALSE(o.IsValid(&err));
  o = SearchOptions();
  o.tournament_selection_n = 100;
  EXPECT_FALSE(o.IsValid(&err));
  o = SearchOptions();
  o.constraints = {{"sin", {3}}};  // sin is not selected
  EXPECT_FALSE(o.IsValid(&err));
  EXPECT_NE(err.find("constraints"), std::string::npos) << err;
  o = SearchOptions();
  o.constraints = {{"*", {3}}};  // binary needs two limits
  EXPECT_FALSE(o.IsValid(&err));
  o = SearchOptions();
  o.model_selection = "fastest";
  EXPECT_FALSE(o.IsValid(&err));
  o = SearchOptions();
  o.mutation_weights.add_node = -1;
  EXPECT_FALSE(o.IsValid(&err));
  o = SearchOptions();
  o.arithmetic_island_fraction = 1.5;
  EXPECT_FALSE(o.IsValid(&err));
  EXPECT_NE(err.find("arithmetic_island_fraction"), std::string::npos) << err;
  o.arithmetic_island_fraction = -0.1;
  EXPECT_FALSE(o.IsValid(&err));
  o = SearchOptions();
  EXPECT_EQ(o.ArithmeticIslands(), 3);  // 0.1 x 31
}

TEST(SrOptions, ParsedOperatorsAndWeights) {
  SearchOptions o;
  o.unary_operators = {"square", "p2", "inv"};
  o.complexity_of_operators = {{"square", 2.0}};
  std::string err;
  ASSERT_TRUE(o.IsValid(&err)) << err;
  EXPECT_EQ(o.BinaryOps(), (std::vector<Op>{Op::kAdd, Op::kSub, Op::kMul, Op::kDiv}));
  EXPECT_EQ(o.UnaryOps(), (std::vector<Op>{Op::kSquare, Op::kCube, Op::kInv}));
  EXPECT_DOUBLE_EQ(o.Weights().op[static_cast<int>(Op::kSquare)], 2.0);
  EXPECT_DOUBLE_EQ(o.Weights().op[static_cast<int>(Op::kCube)], 1.0);
}

}  // namespace
}  // namespace srmpc::sr
