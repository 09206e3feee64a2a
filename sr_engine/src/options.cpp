#include "srmpc/sr_engine/options.h"

#include <cmath>
#include <limits>
#include <set>

#include "srmpc/common/error.h"
#include "srmpc/common/json_reader.h"

namespace srmpc::sr {

namespace {

// One list of fields drives ToJson, FromJson and the unknown-key check.
template <typename O, typename F>
void VisitFields(O& o, F&& f) {
  f("binary_operators", o.binary_operators);
  f("unary_operators", o.unary_operators);
  f("maxsize", o.maxsize);
  f("maxdepth", o.maxdepth);
  f("warmup_maxsize_by", o.warmup_maxsize_by);
  f("complexity_of_operators", o.complexity_of_operators);
  f("complexity_of_constants", o.complexity_of_constants);
  f("complexity_of_variables", o.complexity_of_variables);
  f("constraints", o.constraints);
  f("nested_constraints", o.nested_constraints);
  f("niterations", o.niterations);
  f("populations", o.populations);
  f("population_size", o.population_size);
  f("ncycles_per_iteration", o.ncycles_per_iteration);
  f("timeout_in_seconds", o.timeout_in_seconds);
  f("max_evals", o.max_evals);
  f("early_stop_condition", o.early_stop_condition);
  f("early_stop_max_complexity", o.early_stop_max_complexity);
  f("tournament_selection_n", o.tournament_selection_n);
  f("tournament_selection_p", o.tournament_selection_p);
  f("parsimony", o.parsimony);
  f("use_frequency", o.use_frequency);
  f("use_frequency_in_tournament", o.use_frequency_in_tournament);
  f("adaptive_parsimony_scaling", o.adaptive_parsimony_scaling);
  f("annealing", o.annealing);
  f("alpha", o.alpha);
  f("crossover_probability", o.crossover_probability);
  f("skip_mutation_failures", o.skip_mutation_failures);
  f("perturbation_factor", o.perturbation_factor);
  f("probability_negate_constant", o.probability_negate_constant);
  f("should_simplify", o.should_simplify);
  f("should_optimize_constants", o.should_optimize_constants);
  f("optimize_probability", o.optimize_probability);
  f("optimizer_iterations", o.optimizer_iterations);
  f("optimizer_nrestarts", o.optimizer_nrestarts);
  f("final_refit_iterations", o.final_refit_iterations);
  f("optimizer_max_rows", o.optimizer_max_rows);
  f("prune_front", o.prune_front);
  f("arithmetic_island_fraction", o.arithmetic_island_fraction);
  f("migration", o.migration);
  f("hof_migration", o.hof_migration);
  f("fraction_replaced", o.fraction_replaced);
  f("fraction_replaced_hof", o.fraction_replaced_hof);
  f("topn", o.topn);
  f("batching", o.batching);
  f("batch_size", o.batch_size);
  f("template", o.template_expression);
  f("guesses", o.guesses);
  f("loss_horizon", o.loss_horizon);
  f("model_selection", o.model_selection);
  f("seed", o.seed);
}

template <typename W, typename F>
void VisitWeights(W& w, F&& f) {
  f("weight_add_node", w.add_node);
  f("weight_insert_node", w.insert_node);
  f("weight_delete_node", w.delete_node);
  f("weight_do_nothing", w.do_nothing);
  f("weight_mutate_constant", w.mutate_constant);
  f("weight_mutate_operator", w.mutate_operator);
  f("weight_mutate_feature", w.mutate_feature);
  f("weight_swap_operands", w.swap_operands);
  f("weight_rotate_tree", w.rotate_tree);
  f("weight_randomize", w.randomize);
  f("weight_simplify", w.simplify);
  f("weight_optimize", w.optimize);
}

// One option's value, typed by the field it goes into; errors name the file and the key.
template <typename T>
void ReadField(const JsonReader& v, T* out) {
  if constexpr (std::is_same_v<T, int>) {
    *out = static_cast<int>(
        v.AsInteger(std::numeric_limits<int>::min(), std::numeric_limits<int>::max()));
  } else if constexpr (std::is_same_v<T, long long>) {
    *out = v.AsInteger();
  } else if constexpr (std::is_same_v<T, unsigned long long>) {
    *out = v.AsUnsigned();
  } else if constexpr (std::is_same_v<T, double>) {
    *out = v.json().is_null() ? -1.0 : v.AsNumber();  // null = off (early_stop_condition-like)
  } else if constexpr (std::is_same_v<T, bool>) {
    *out = v.AsBool();
  } else if constexpr (std::is_same_v<T, std::string>) {
    *out = v.AsString();
  } else {
    // Lists and maps (operators, constraints): nlohmann's conversion, its reason kept.
    try {
      *out = v.json().get<T>();
    } catch (const nlohmann::json::exception& e) {
      v.Fail(std::string("has the wrong type (") + e.what() + "): " + v.json().dump());
    }
  }
}

}  // namespace

std::vector<Op> SearchOptions::BinaryOps() const {
  std::vector<Op> out;
  for (const auto& s : binary_operators) {
    if (auto op = ParseOperator(s); op && Arity(*op) == 2) out.push_back(*op);
  }
  return out;
}

std::vector<Op> SearchOptions::UnaryOps() const {
  std::vector<Op> out;
  for (const auto& s : unary_operators) {
    if (auto op = ParseOperator(s); op && Arity(*op) == 1) out.push_back(*op);
  }
  return out;
}

ComplexityWeights SearchOptions::Weights() const {
  ComplexityWeights w;
  w.constant = complexity_of_constants;
  w.variable = complexity_of_variables;
  for (const auto& [name, v] : complexity_of_operators) {
    if (auto op = ParseOperator(name)) w.op[static_cast<int>(*op)] = v;
  }
  return w;
}

bool SearchOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (binary_operators.empty() && unary_operators.empty()) return fail("no operators given");
  std::set<std::string> used;
  for (const auto& s : binary_operators) {
    auto op = ParseOperator(s);
    if (!op) return fail("unknown binary operator '" + s + "'");
    if (Arity(*op) != 2) return fail("'" + s + "' is not a binary operator");
    if (!used.insert(Name(*op)).second) return fail("operator '" + s + "' given twice");
  }
  for (const auto& s : unary_operators) {
    auto op = ParseOperator(s);
    if (!op) return fail("unknown unary operator '" + s + "'");
    if (Arity(*op) != 1) return fail("'" + s + "' is not a unary operator");
    if (!used.insert(Name(*op)).second) return fail("operator '" + s + "' given twice");
  }
  if (binary_operators.empty()) return fail("at least one binary operator is required");
  auto known = [&](const std::string& s) {
    auto op = ParseOperator(s);
    return op && used.count(Name(*op));
  };
  if (maxsize < 3 || maxsize > 1000) return fail("maxsize must be in [3, 1000]");
  if (maxdepth < 0) return fail("maxdepth must be >= 0 (0 = no limit)");
  if (!(warmup_maxsize_by >= 0 && warmup_maxsize_by <= 1))
    return fail("warmup_maxsize_by must be in [0, 1]");
  for (const auto& [name, v] : complexity_of_operators) {
    if (!known(name))
      return fail("complexity_of_operators: '" + name + "' is not a selected operator");
    if (!(v >= 0 && std::isfinite(v)))
      return fail("complexity_of_operators['" + name + "'] must be >= 0");
  }
  if (!(complexity_of_constants >= 0) || !(complexity_of_variables >= 0)) {
    return fail("complexity_of_constants and complexity_of_variables must be >= 0");
  }
  for (const auto& [name, lim] : constraints) {
    if (!known(name)) return fail("constraints: '" + name + "' is not a selected operator");
    const int arity = Arity(*ParseOperator(name));
    if (static_cast<int>(lim.size()) != arity) {
      return fail("constraints['" + name + "'] needs " + std::to_string(arity) + " value(s)");
    }
  }
  for (const auto& [outer, inner] : nested_constraints) {
    if (!known(outer))
      return fail("nested_constraints: '" + outer + "' is not a selected operator");
    if (Arity(*ParseOperator(outer)) == 0) return fail("nested_constraints: bad operator");
    for (const auto& [name, n] : inner) {
      if (!known(name))
        return fail("nested_constraints['" + outer + "']: '" + name +
                    "' is not a selected operator");
      if (n < 0) return fail("nested_constraints values must be >= 0");
    }
  }
  if (niterations < 1) return fail("niterations must be >= 1");
  if (populations < 1) return fail("populations must be >= 1");
  if (population_size < 2) return fail("population_size must be >= 2");
  if (ncycles_per_iteration < 1) return fail("ncycles_per_iteration must be >= 1");
  if (!(timeout_in_seconds >= 0)) return fail("timeout_in_seconds must be >= 0 (0 = none)");
  if (max_evals < 0) return fail("max_evals must be >= 0 (0 = none)");
  if (tournament_selection_n < 1 || tournament_selection_n > population_size) {
    return fail("tournament_selection_n must be in [1, population_size]");
  }
  if (!(tournament_selection_p > 0 && tournament_selection_p <= 1)) {
    return fail("tournament_selection_p must be in (0, 1]");
  }
  if (!(parsimony >= 0)) return fail("parsimony must be >= 0");
  if (!(adaptive_parsimony_scaling >= 0)) return fail("adaptive_parsimony_scaling must be >= 0");
  if (!(alpha > 0)) return fail("alpha must be > 0");
  const MutationWeights& w = mutation_weights;
  double total = 0;
  bool negative = false;
  VisitWeights(w, [&](const char*, double v) {
    total += v;
    negative |= !(v >= 0);
  });
  if (negative) return fail("mutation weights must be >= 0");
  if (!(total > 0)) return fail("at least one mutation weight must be positive");
  if (!(crossover_probability >= 0 && crossover_probability <= 1))
    return fail("crossover_probability must be in [0, 1]");
  if (!(perturbation_factor >= 0)) return fail("perturbation_factor must be >= 0");
  if (!(probability_negate_constant >= 0 && probability_negate_constant <= 1))
    return fail("probability_negate_constant must be in [0, 1]");
  if (!(optimize_probability >= 0 && optimize_probability <= 1))
    return fail("optimize_probability must be in [0, 1]");
  if (optimizer_iterations < 1) return fail("optimizer_iterations must be >= 1");
  if (optimizer_nrestarts < 0) return fail("optimizer_nrestarts must be >= 0");
  if (final_refit_iterations < 0) return fail("final_refit_iterations must be >= 0");
  if (optimizer_max_rows < 1) return fail("optimizer_max_rows must be >= 1");
  if (!(fraction_replaced >= 0 && fraction_replaced <= 1))
    return fail("fraction_replaced must be in [0, 1]");
  if (!(fraction_replaced_hof >= 0 && fraction_replaced_hof <= 1))
    return fail("fraction_replaced_hof must be in [0, 1]");
  if (topn < 1) return fail("topn must be >= 1");
  if (!(arithmetic_island_fraction >= 0 && arithmetic_island_fraction <= 1)) {
    return fail("arithmetic_island_fraction must be in [0, 1]");
  }
  if (batch_size < 1) return fail("batch_size must be >= 1");
  if (!guesses.is_null() && !guesses.is_array()) return fail("guesses must be an array");
  if (loss_horizon < 1) return fail("loss_horizon must be >= 1");
  if (guesses.is_array()) {
    for (const auto& g : guesses) {
      if (!g.is_string() && !(g.is_object() && !template_expression.empty())) {
        return fail(template_expression.empty() ? "guesses must be infix strings"
                                                : "guesses must be strings (\"G = a0 * a1; ...\") "
                                                  "or objects ({\"G\": \"a0 * a1\"})");
      }
    }
  }
  if (model_selection != "best" && model_selection != "accuracy" && model_selection != "score") {
    return fail("model_selection must be \"best\", \"accuracy\" or \"score\"");
  }
  return true;
}

nlohmann::json ToJson(const SearchOptions& o) {
  nlohmann::json j = nlohmann::json::object();
  VisitFields(o, [&](const char* key, const auto& v) { j[key] = v; });
  nlohmann::json w = nlohmann::json::object();
  VisitWeights(o.mutation_weights, [&](const char* key, double v) { w[key] = v; });
  j["mutation_weights"] = w;
  return j;
}

void MergeOptionsJson(const nlohmann::json& j, const std::string& source, SearchOptions* o) {
  if (!j.is_object()) throw srmpc::Error(source + ": options must be a JSON object");
  const JsonReader r(j, source);
  std::set<std::string> keys;
  VisitFields(*o, [&](const char* key, auto& v) {
    keys.insert(key);
    if (const auto field = r.Find(key)) ReadField(*field, &v);
  });
  std::set<std::string> wkeys;
  const auto read_weights = [&](const JsonReader& src) {
    VisitWeights(o->mutation_weights, [&](const char* key, double& v) {
      wkeys.insert(key);
      if (const auto field = src.Find(key)) ReadField(*field, &v);
    });
  };
  read_weights(r);  // PySR style: weight_* at top level
  if (const auto w = r.OptionalObject("mutation_weights")) {
    read_weights(*w);
    for (const auto& [k, v] : w->Members()) {
      if (!wkeys.count(k)) w->Fail("unknown key '" + k + "'");
    }
  }
  for (const auto& [k, v] : j.items()) {
    if (k == "mutation_weights" || keys.count(k) || wkeys.count(k)) continue;
    throw srmpc::Error(source + ": unknown option '" + k + "'");
  }
}

SearchOptions OptionsFromJson(const nlohmann::json& j, const std::string& source) {
  SearchOptions o;
  MergeOptionsJson(j, source, &o);
  return o;
}

}  // namespace srmpc::sr
