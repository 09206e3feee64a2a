// Options of the search. Names and defaults follow PySR (PySRRegressor, current release) so a
// PySR user can carry settings over; fields that PySR does not have are marked "srmpc".
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "srmpc/sr_engine/expression.h"

namespace srmpc::sr {

// Relative likelihoods of the mutations (PySR's weight_* options). Only ratios matter.
struct MutationWeights {
  double add_node = 2.47;       // grow a leaf into an operator, or wrap the root
  double insert_node = 0.0112;  // insert an operator above a random node
  double delete_node = 0.870;   // replace an operator by one of its children
  double do_nothing = 0.273;
  double mutate_constant = 0.0346;  // scale a constant by a random factor (maybe negate it)
  double mutate_operator = 0.293;   // replace an operator by another of the same arity
  double mutate_feature = 0.1;      // change which feature a variable leaf reads
  double swap_operands = 0.198;     // swap the children of a binary operator
  double rotate_tree = 4.26;        // tree rotation around a random operator
  double randomize = 0.000502;      // replace by a fresh random tree
  double simplify = 0.00209;        // algebraic simplification and constant folding
  double optimize = 0.0;            // constant optimisation as a mutation
};

struct SearchOptions {
  // --- operators and expression limits ------------------------------------------------------
  std::vector<std::string> binary_operators = {"+", "-", "*", "/"};
  std::vector<std::string> unary_operators = {};
  int maxsize = 30;                // maximum complexity, >= 3 (PySR default 30)
  int maxdepth = 0;                // maximum depth; 0 = no limit (PySR: None)
  double warmup_maxsize_by = 0.0;  // fraction of the run over which maxsize grows from 3; 0 = off
  // Complexity weights: complexity = round(sum of node weights).
  std::map<std::string, double> complexity_of_operators = {};  // default 1 per operator
  double complexity_of_constants = 1.0;
  double complexity_of_variables = 1.0;
  // Argument-size limits: unary op -> max complexity of its argument; binary op -> [left, right]
  // (-1 = no limit), e.g. {"pow": [-1, 1], "sin": [5]}.
  std::map<std::string, std::vector<int>> constraints = {};
  // nested_constraints[outer][inner] = max times `inner` may nest inside `outer`'s arguments,
  // e.g. {"sin": {"sin": 0, "cos": 0}} forbids sin(cos(x)).
  std::map<std::string, std::map<std::string, int>> nested_constraints = {};

  // --- search size and budget ---------------------------------------------------------------
  int niterations = 100;  // synchronisation rounds (PySR default 100)
  int populations = 31;
  int population_size = 27;
  int ncycles_per_iteration = 380;
  double timeout_in_seconds = 0.0;  // wall-clock limit; 0 = none
  long long max_evals = 0;          // limit on evaluated expressions; 0 = none
  // Stop once an expression has loss <= early_stop_condition (and complexity <=
  // early_stop_max_complexity when that is > 0). Negative = off.
  double early_stop_condition = -1.0;
  int early_stop_max_complexity = 0;  // srmpc (PySR expresses this in a Julia string)

  // --- selection -----------------------------------------------------------------------------
  int tournament_selection_n = 15;
  double tournament_selection_p = 0.982;
  double parsimony = 0.0;     // cost += parsimony * complexity
  bool use_frequency = true;  // adaptive parsimony in annealing acceptance
  bool use_frequency_in_tournament = true;
  double adaptive_parsimony_scaling = 1040.0;
  bool annealing = false;
  double alpha = 3.17;  // annealing temperature scale

  // --- variation -------------------------------------------------------------------------------
  MutationWeights mutation_weights;
  double crossover_probability = 0.0259;
  bool skip_mutation_failures = true;  // keep the parent when no valid mutant is found
  double perturbation_factor = 0.129;
  double probability_negate_constant = 0.00743;
  bool should_simplify = true;

  // --- constant optimisation -----------------------------------------------------------------
  bool should_optimize_constants = true;
  double optimize_probability = 0.14;  // per member, after each iteration
  int optimizer_iterations = 8;        // Levenberg-Marquardt iterations per start
  int optimizer_nrestarts = 2;         // extra starts from perturbed constants
  int final_refit_iterations = 100;    // srmpc: ceres::Problem refit of the final front; 0 = off
  int optimizer_max_rows = 10000;      // srmpc: rows used per per-member fit (subsampled above)
  // srmpc: after the search, shrink each front member greedily (subtree -> child or constant,
  // constants refitted) while its loss holds; finds the compact form of bloated exact laws.
  bool prune_front = true;
  // srmpc: the last floor(fraction x populations) islands mutate with the binary operators
  // only (no unary ones), so that rational and polynomial laws are not crowded out by
  // transcendental approximations; members still migrate both ways. 0 = off (PySR). 0.1 gives
  // 3 of PySR's 31 islands (measured on the recovery suite: docs/results/sr_engine.md).
  double arithmetic_island_fraction = 0.1;
  int ArithmeticIslands() const {
    return static_cast<int>(arithmetic_island_fraction * populations);
  }

  // --- migration -------------------------------------------------------------------------------
  bool migration = true;
  bool hof_migration = true;
  double fraction_replaced = 0.00036;
  double fraction_replaced_hof = 0.0614;
  int topn = 12;

  // --- data ------------------------------------------------------------------------------------
  bool batching = false;
  int batch_size = 50;

  // --- template expressions and guesses (template.h, docs/sr_engine.md) -----------------------
  // PySR's TemplateExpressionSpec as a string, e.g. "y = x3 + G(x1, x2) - G(x4, x5)"; empty =
  // plain expressions. JSON key "template".
  std::string template_expression;
  // PySR's guesses: a JSON array of infix strings over the features (plain searches) or, with a
  // template, of sub-expression definitions: "G = a0 * a1; p1 = 2" or {"G": "a0 * a1"}.
  nlohmann::json guesses = nlohmann::json::array();

  // --- loss ------------------------------------------------------------------------------------
  // srmpc: k >= 1; k > 1 = the MSE of k-step free runs (NARX targets "<y>_t0" with features
  // "<y>_t1", ...; rows consecutive in time), free_run.h. 1 = the one-step MSE.
  int loss_horizon = 1;

  // --- output ----------------------------------------------------------------------------------
  std::string model_selection = "best";  // "best", "accuracy" or "score"

  // --- reproducibility ---------------------------------------------------------------------------
  unsigned long long seed = 0;  // PySR random_state

  bool IsValid(std::string* error) const;

  // Parsed forms (valid only when IsValid()).
  std::vector<Op> BinaryOps() const;
  std::vector<Op> UnaryOps() const;
  ComplexityWeights Weights() const;
};

// JSON with every field (nested "mutation_weights" object). FromJson accepts any subset and
// rejects unknown keys and wrongly typed values with srmpc::Error naming the key and `source`.
nlohmann::json ToJson(const SearchOptions& o);
SearchOptions OptionsFromJson(const nlohmann::json& j, const std::string& source);
void MergeOptionsJson(const nlohmann::json& j, const std::string& source, SearchOptions* o);

}  // namespace srmpc::sr
