// Template expressions (PySR's TemplateExpressionSpec): a fixed combining expression over the
// data's columns that calls one or more evolved sub-expressions, e.g.
//   H_t0 = H_t1 + G(f_t0, zc_t0) - G(f_t1, zc_t1)
//   y = F(x1, x2) + p1 * x3 * K(x3)
// The search evolves the sub-expressions (G, F, K, each over its formal arguments a0..a{k-1});
// the parameters p1, p2, ... are fitted together with the sub-expressions' constants. A
// templated member is evaluated through its expansion: one plain Expression over the data's
// features in which every call is replaced by the sub-expression with its formal arguments
// substituted by the call's argument sub-trees. So a templated member costs per row what the
// equivalent plain tree costs, and every consumer of plain expressions (interpreter, exporters'
// value path, NARX runtime, controllers) works on the expansion unchanged.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "srmpc/common/json_reader.h"
#include "srmpc/sr_engine/constant_fitter.h"
#include "srmpc/sr_engine/expression.h"

namespace srmpc::sr {

// The evolved parts of one templated member.
struct TemplateParts {
  // subs[k]: sub-expression k of the template over its formal arguments (variable i = a_i).
  std::vector<Expression> subs;
  // Parameter values in TemplateSpec::params order (p1, p2, ...).
  std::vector<double> params;

  bool empty() const { return subs.empty(); }
  bool operator==(const TemplateParts&) const = default;
};

struct TemplateSpec {
  struct Sub {
    std::string name;
    int arity = 0;
  };
  struct Call {
    int sub = 0;                   // index into subs
    std::vector<Expression> args;  // argument sub-trees over the features
  };
  std::string text;    // as given
  std::string target;  // the left-hand side, empty when there is none
  std::vector<std::string> feature_names;
  std::vector<Sub> subs;            // in order of first appearance
  std::vector<std::string> params;  // p1, p2, ... sorted by number
  std::vector<Call> calls;          // in order of appearance
  // The combining expression. Its variables are: [0, nf) the features, [nf, nf + calls) the
  // calls, [nf + calls, ...) the parameters. Its constants (numbers typed in the template, and
  // those inside call arguments) are fixed: they are never fitted.
  Expression combiner;

  int num_features() const { return static_cast<int>(feature_names.size()); }
  int SubIndex(const std::string& name) const;       // -1 when there is no such sub-expression
  std::vector<std::string> ArgNames(int sub) const;  // a0, a1, ...
};

// Parses a template over the given feature names. Sub-expressions are identifiers called with
// arguments that are neither operators (sin, pow, ...) nor features; parameters are identifiers
// p<digits> that are not features. An optional "target =" comes first. Call arguments are plain
// expressions over the features (no nested calls). Every call of one sub-expression must have
// the same number (>= 1) of arguments. Throws srmpc::Error naming the problem.
TemplateSpec ParseTemplate(const std::string& text, const std::vector<std::string>& feature_names);

// The expansion: a plain expression over the features with its constants in leaf order (a
// sub-expression called twice has its constants twice).
Expression ExpandTemplate(const TemplateSpec& t, const TemplateParts& p);
// The same tree with shared constants: constants = [sub 0's, sub 1's, ..., parameters, fixed
// numbers], each copy of a sub-expression's constant node refers to the one entry, and
// *num_free (if not null) = the number of sub-expression constants and parameters, the prefix a
// constant fit may change (FitConstants / RefitConstants with options.num_fitted). Evaluates
// exactly as ExpandTemplate's tree.
Expression ExpandTemplateShared(const TemplateSpec& t, const TemplateParts& p, int* num_free);
// The free constants (sub-expressions' constants in order, then the parameters) and their count.
std::vector<double> FreeConstants(const TemplateParts& p);
int NumFreeConstants(const TemplateParts& p);
// Sets the free constants from the first NumFreeConstants(p) entries of `values`.
void SetFreeConstants(const std::vector<double>& values, TemplateParts* p);
// Sum of the sub-expressions' complexities (the combiner costs nothing).
int TemplateComplexity(const TemplateParts& p, const ComplexityWeights& w);
// e (over formal arguments) with variable i replaced by args[i].
Expression SubstituteArguments(const Expression& e, const std::vector<Expression>& args);
// Structure checks of parts against the template (counts, arities, well-formed trees).
bool CheckTemplateParts(const TemplateSpec& t, const TemplateParts& p, std::string* error);

// Constant fits of a templated member: the shared expansion's free constants (every
// sub-expression constant is one parameter however many calls copy it, plus p1, p2, ...) are
// fitted together, and written back into *p when the loss improved. The options' num_fitted is
// ignored (the template decides which constants are free).
FitSummary FitTemplateConstants(const TemplateSpec& t, const DataView& x, const double* y,
                                const ConstantFitOptions& options, Rng* rng, TemplateParts* p);
FitSummary RefitTemplateConstants(const TemplateSpec& t, const DataView& x, const double* y,
                                  const ConstantRefitOptions& options, TemplateParts* p);

// Text forms. PartsToString: "G(a0, a1) = a0 * a1 + 0.5; p1 = 2" (infix, round-trip numbers).
std::string PartsToString(const TemplateSpec& t, const TemplateParts& p);
// Reads the string form: definitions separated by ';' or newlines, each "NAME = infix" (formal
// arguments a0, a1, ...) or "NAME(u, v) = infix" (the given argument names), parameters as
// "p1 = number". Every sub-expression must be defined; parameters not given start at 1.
TemplateParts ParseParts(const TemplateSpec& t, const std::string& text);
// A guess as JSON: a string (ParseParts) or an object {"G": "infix", "G(u, v)": "infix", "p1": 2}.
TemplateParts PartsFromGuess(const TemplateSpec& t, const nlohmann::json& guess,
                             const std::string& where);
// The front-JSON form: {"subexpressions": [{"name", "arguments", "infix", "nodes",
// "constants"}], "parameters": [{"name", "value"}]}.
nlohmann::json PartsToJson(const TemplateSpec& t, const TemplateParts& p);
// Reads what PartsToJson wrote; errors name the reader's file and JSON path
// ("f.json: front[3].template.parameters[0].value: must be a number ...").
TemplateParts PartsFromJson(const TemplateSpec& t, const JsonReader& j);

// LaTeX / sympy of a templated member: each sub-expression once, then the template, then the
// expanded equation. LaTeX lines are separated by " \\ "; the sympy form has the definitions
// and the template as '#' comment lines and the expanded expression (parse_expr-able) last.
std::string TemplateToLatex(const TemplateSpec& t, const TemplateParts& p,
                            const std::string& target);
std::string TemplateToSympy(const TemplateSpec& t, const TemplateParts& p,
                            const std::string& target);
// The combiner printed with the calls written out, in infix ("H_t1 + G(f_t0, zc_t0) - ...").
std::string CombinerToInfix(const TemplateSpec& t);

}  // namespace srmpc::sr
