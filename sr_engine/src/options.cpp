#include "srmpc/sr_engine/options.h"

#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <utility>

#include "srmpc/common/error.h"
#include "srmpc/common/json_reader.h"
#include "srmpc/common/validation.h"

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

namespace {

// One row of the numeric checks of SearchOptions::IsValid: the field must lie in [lo, hi]
// (the bound excluded where `open_lo` / `open_hi`); NaN always fails. `note` explains a special
// value, e.g. "0 = none".
struct RangeRule {
  const char* field;
  double value;
  double lo, hi;
  bool open_lo = false, open_hi = false;
  const char* note = nullptr;
};

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string FormatBound(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

// "search.alpha: must be > 0", "search.maxsize: must be in [3, 1000]", ...
bool CheckRange(const RangeRule& r, std::string* error) {
  const bool above = r.open_lo ? r.value > r.lo : r.value >= r.lo;
  const bool below = r.open_hi ? r.value < r.hi : r.value <= r.hi;
  if (above && below) return true;
  std::string range;
  if (r.hi == kInf) {
    range = (r.open_lo ? "> " : ">= ") + FormatBound(r.lo);
  } else {
    range = std::string("in ") + (r.open_lo ? "(" : "[") + FormatBound(r.lo) + ", " +
            FormatBound(r.hi) + (r.open_hi ? ")" : "]");
  }
  if (r.note) range += std::string(" (") + r.note + ")";
  return Fail(error, std::string("search.") + r.field + ": must be " + range);
}

// Every operator name is known, of the right arity and given once; the names go to *used.
bool CheckOperators(const SearchOptions& o, std::set<std::string>* used, std::string* error) {
  if (o.binary_operators.empty() && o.unary_operators.empty())
    return Fail(error, "search.binary_operators: no operators given");
  const std::pair<const std::vector<std::string>*, int> lists[] = {{&o.binary_operators, 2},
                                                                   {&o.unary_operators, 1}};
  for (const auto& [names, arity] : lists) {
    const std::string kind = arity == 2 ? "binary" : "unary";
    for (const auto& s : *names) {
      auto op = ParseOperator(s);
      if (!op)
        return Fail(error,
                    "search." + kind + "_operators: unknown " + kind + " operator '" + s + "'");
      if (Arity(*op) != arity)
        return Fail(error,
                    "search." + kind + "_operators: '" + s + "' is not a " + kind + " operator");
      if (!used->insert(Name(*op)).second)
        return Fail(error, "search." + kind + "_operators: operator '" + s + "' given twice");
    }
  }
  if (o.binary_operators.empty())
    return Fail(error, "search.binary_operators: at least one binary operator is required");
  return true;
}

// complexity_of_operators, constraints and nested_constraints name selected operators only.
bool CheckOperatorTables(const SearchOptions& o, const std::set<std::string>& used,
                         std::string* error) {
  auto known = [&](const std::string& s) {
    auto op = ParseOperator(s);
    return op && used.count(Name(*op));
  };
  for (const auto& [name, v] : o.complexity_of_operators) {
    if (!known(name))
      return Fail(error,
                  "search.complexity_of_operators: '" + name + "' is not a selected operator");
    if (!(v >= 0 && std::isfinite(v)))
      return Fail(error, "search.complexity_of_operators['" + name + "']: must be >= 0");
  }
  for (const auto& [name, lim] : o.constraints) {
    if (!known(name))
      return Fail(error, "search.constraints: '" + name + "' is not a selected operator");
    const int arity = Arity(*ParseOperator(name));
    if (static_cast<int>(lim.size()) != arity) {
      return Fail(error, "search.constraints['" + name + "']: must have " + std::to_string(arity) +
                             " value(s)");
    }
  }
  for (const auto& [outer, inner] : o.nested_constraints) {
    if (!known(outer))
      return Fail(error, "search.nested_constraints: '" + outer + "' is not a selected operator");
    if (Arity(*ParseOperator(outer)) == 0)
      return Fail(error, "search.nested_constraints: '" + outer + "' is not an operator");
    for (const auto& [name, n] : inner) {
      if (!known(name))
        return Fail(error, "search.nested_constraints['" + outer + "']: '" + name +
                               "' is not a selected operator");
      if (n < 0) return Fail(error, "search.nested_constraints['" + outer + "']: must be >= 0");
    }
  }
  return true;
}

// The mutation weights are >= 0 and not all zero; the guesses are strings (or, with a template,
// objects); model_selection is a known rule.
bool CheckWeightsGuessesAndSelection(const SearchOptions& o, std::string* error) {
  double total = 0;
  bool negative = false;
  VisitWeights(o.mutation_weights, [&](const char*, double v) {
    total += v;
    negative |= !(v >= 0);
  });
  if (negative) return Fail(error, "search.mutation_weights: must be >= 0");
  if (!(total > 0)) return Fail(error, "search.mutation_weights: at least one must be > 0");
  if (!o.guesses.is_null() && !o.guesses.is_array())
    return Fail(error, "search.guesses: must be an array");
  for (size_t i = 0; o.guesses.is_array() && i < o.guesses.size(); ++i) {
    const nlohmann::json& g = o.guesses[i];
    if (!g.is_string() && !(g.is_object() && !o.template_expression.empty())) {
      return Fail(error, o.template_expression.empty()
                             ? "search.guesses: must be infix strings"
                             : "search.guesses: must be strings (\"G = a0 * a1; ...\") or "
                               "objects ({\"G\": \"a0 * a1\"})");
    }
  }
  if (o.model_selection != "best" && o.model_selection != "accuracy" &&
      o.model_selection != "score") {
    return Fail(error, "search.model_selection: must be \"best\", \"accuracy\" or \"score\"");
  }
  return true;
}

}  // namespace

bool SearchOptions::IsValid(std::string* error) const {
  std::set<std::string> used;
  if (!CheckOperators(*this, &used, error)) return false;
  const RangeRule ranges[] = {
      {"maxsize", double(maxsize), 3, 1000},
      {"maxdepth", double(maxdepth), 0, kInf, false, false, "0 = no limit"},
      {"warmup_maxsize_by", warmup_maxsize_by, 0, 1},
      {"complexity_of_constants", complexity_of_constants, 0, kInf},
      {"complexity_of_variables", complexity_of_variables, 0, kInf},
      {"niterations", double(niterations), 1, kInf},
      {"populations", double(populations), 1, kInf},
      {"population_size", double(population_size), 2, kInf},
      {"ncycles_per_iteration", double(ncycles_per_iteration), 1, kInf},
      {"timeout_in_seconds", timeout_in_seconds, 0, kInf, false, false, "0 = none"},
      {"max_evals", double(max_evals), 0, kInf, false, false, "0 = none"},
      {"tournament_selection_n", double(tournament_selection_n), 1, double(population_size), false,
       false, "at most population_size"},
      {"tournament_selection_p", tournament_selection_p, 0, 1, true},
      {"parsimony", parsimony, 0, kInf},
      {"adaptive_parsimony_scaling", adaptive_parsimony_scaling, 0, kInf},
      {"alpha", alpha, 0, kInf, true},
      {"crossover_probability", crossover_probability, 0, 1},
      {"perturbation_factor", perturbation_factor, 0, kInf},
      {"probability_negate_constant", probability_negate_constant, 0, 1},
      {"optimize_probability", optimize_probability, 0, 1},
      {"optimizer_iterations", double(optimizer_iterations), 1, kInf},
      {"optimizer_nrestarts", double(optimizer_nrestarts), 0, kInf},
      {"final_refit_iterations", double(final_refit_iterations), 0, kInf},
      {"optimizer_max_rows", double(optimizer_max_rows), 1, kInf},
      {"fraction_replaced", fraction_replaced, 0, 1},
      {"fraction_replaced_hof", fraction_replaced_hof, 0, 1},
      {"topn", double(topn), 1, kInf},
      {"arithmetic_island_fraction", arithmetic_island_fraction, 0, 1},
      {"batch_size", double(batch_size), 1, kInf},
      {"loss_horizon", double(loss_horizon), 1, kInf},
  };
  for (const RangeRule& r : ranges) {
    if (!CheckRange(r, error)) return false;
  }
  return CheckOperatorTables(*this, used, error) && CheckWeightsGuessesAndSelection(*this, error);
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
