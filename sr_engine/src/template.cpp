#include "srmpc/sr_engine/template.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <set>

#include "srmpc/common/error.h"
#include "srmpc/sr_engine/export.h"
#include "srmpc/sr_engine/parser.h"
#include "srmpc/sr_engine/search.h"  // ExpressionFromJson (checkpoint.cpp)

namespace srmpc::sr {

namespace {

bool IsIdentStart(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }
bool IsIdentChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

std::string Trim(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

bool IsFunctionName(const std::string& id) {
  if (id == "ln") return true;
  const auto op = ParseOperator(id);
  return op && Arity(*op) > 0;
}

bool IsParamName(const std::string& id) {
  if (id.size() < 2 || id[0] != 'p') return false;
  return std::all_of(id.begin() + 1, id.end(),
                     [](char c) { return std::isdigit(static_cast<unsigned char>(c)); });
}

std::string CallPlaceholder(int k) { return "QQcall" + std::to_string(k) + "QQ"; }

// Emits the expansion and records, for each emitted constant (in leaf order), where it comes
// from: >= 0 an index into the free constants, < 0 a fixed number -1 - l (literals[l]).
struct Expander {
  const TemplateSpec& t;
  const TemplateParts& p;
  ExpressionBuilder b;
  std::vector<int> source;
  std::vector<double> literals;
  std::vector<int> sub_offset;
  int param_offset = 0;

  Expander(const TemplateSpec& spec, const TemplateParts& parts) : t(spec), p(parts) {
    int off = 0;
    for (const Expression& s : p.subs) {
      sub_offset.push_back(off);
      off += static_cast<int>(s.constants.size());
    }
    param_offset = off;
  }
  void Literal(double v) {
    b.Constant(v);
    source.push_back(-1 - static_cast<int>(literals.size()));
    literals.push_back(v);
  }
  void Arg(const Expression& a) {
    for (int k = 0; k < a.size(); ++k) {
      if (a.nodes[k].op == Op::kConstant)
        Literal(a.constants[a.nodes[k].index]);
      else
        b.CopyNode(a, k);
    }
  }
  void Sub(int s, const std::vector<Expression>& args) {
    const Expression& e = p.subs[s];
    for (int i = 0; i < e.size(); ++i) {
      const Node& n = e.nodes[i];
      if (n.op == Op::kVariable) {
        Arg(args[n.index]);
      } else if (n.op == Op::kConstant) {
        b.Constant(e.constants[n.index]);
        source.push_back(sub_offset[s] + n.index);
      } else {
        b.CopyNode(e, i);
      }
    }
  }
  Expression Run() {
    const int nf = t.num_features(), nc = static_cast<int>(t.calls.size());
    const Expression& c = t.combiner;
    for (int i = 0; i < c.size(); ++i) {
      const Node& n = c.nodes[i];
      if (n.op == Op::kVariable) {
        if (n.index < nf) {
          b.Variable(n.index);
        } else if (n.index < nf + nc) {
          const auto& call = t.calls[n.index - nf];
          Sub(call.sub, call.args);
        } else {
          const int j = n.index - nf - nc;
          b.Constant(p.params[j]);
          source.push_back(param_offset + j);
        }
      } else if (n.op == Op::kConstant) {
        Literal(c.constants[n.index]);
      } else {
        b.CopyNode(c, i);
      }
    }
    return b.Build();
  }
};

void Require(bool ok, const std::string& message) {
  if (!ok) throw srmpc::Error(message);
}

}  // namespace

int TemplateSpec::SubIndex(const std::string& name) const {
  for (int k = 0; k < static_cast<int>(subs.size()); ++k) {
    if (subs[k].name == name) return k;
  }
  return -1;
}

std::vector<std::string> TemplateSpec::ArgNames(int sub) const {
  std::vector<std::string> out;
  for (int i = 0; i < subs[sub].arity; ++i) out.push_back("a" + std::to_string(i));
  return out;
}

namespace {

// The arguments of the call whose '(' is at rhs[open], split at top-level commas; *close is set
// to the offset of the matching ')'.
std::vector<std::string> CallArguments(const std::string& rhs, std::size_t open,
                                       const std::string& where, const std::string& id,
                                       std::size_t* close) {
  std::vector<std::string> args;
  int depth = 0;
  std::size_t start = open + 1, m = open;
  for (; m < rhs.size(); ++m) {
    const char ch = rhs[m];
    if (ch == '(') {
      ++depth;
    } else if (ch == ')') {
      if (--depth == 0) break;
    } else if (ch == ',' && depth == 1) {
      args.push_back(rhs.substr(start, m - start));
      start = m + 1;
    }
  }
  Require(m < rhs.size(), where + ": unbalanced parenthesis after '" + id + "'");
  args.push_back(rhs.substr(start, m - start));
  Require(!(args.size() == 1 && Trim(args[0]).empty()),
          where + ": sub-expression " + id + " needs at least one argument");
  *close = m;
  return args;
}

// Records the call id(args...) in t (declaring the sub-expression at its first call, checking
// the arity at later ones) and returns the placeholder variable that stands for it.
std::string AddCall(TemplateSpec* t, const std::string& id, const std::vector<std::string>& args,
                    const std::string& where, const std::vector<std::string>& feature_names) {
  TemplateSpec::Call call;
  int s = t->SubIndex(id);
  if (s < 0) {
    Require(!IsParamName(id), where + ": '" + id + "' is a parameter name, not a sub-expression");
    t->subs.push_back({id, static_cast<int>(args.size())});
    s = static_cast<int>(t->subs.size()) - 1;
  }
  Require(t->subs[s].arity == static_cast<int>(args.size()),
          where + ": sub-expression " + id + " is called with " + std::to_string(args.size()) +
              " arguments here and " + std::to_string(t->subs[s].arity) + " before");
  call.sub = s;
  for (const std::string& a : args) {
    try {
      call.args.push_back(ParseInfix(Trim(a), feature_names));
    } catch (const srmpc::Error& e) {
      throw srmpc::Error(where + ": argument '" + Trim(a) + "' of " + id + ": " + e.what());
    }
  }
  const std::string placeholder = CallPlaceholder(static_cast<int>(t->calls.size()));
  t->calls.push_back(std::move(call));
  return placeholder;
}

// The right-hand side with every sub-expression call replaced by its placeholder; parameter
// names (p1, p2, ...) go to *params.
std::string RewriteCalls(TemplateSpec* t, const std::string& rhs, const std::string& where,
                         std::set<std::string>* params) {
  const std::set<std::string> features(t->feature_names.begin(), t->feature_names.end());
  std::string rewritten;
  std::size_t i = 0;
  while (i < rhs.size()) {
    if (!IsIdentStart(rhs[i]) || (i > 0 && (IsIdentChar(rhs[i - 1]) || rhs[i - 1] == '.'))) {
      rewritten += rhs[i++];
      continue;
    }
    std::size_t j = i;
    while (j < rhs.size() && IsIdentChar(rhs[j])) ++j;
    const std::string id = rhs.substr(i, j - i);
    std::size_t k = j;
    while (k < rhs.size() && std::isspace(static_cast<unsigned char>(rhs[k]))) ++k;
    const bool called = k < rhs.size() && rhs[k] == '(';
    if (called && !IsFunctionName(id) && !features.count(id)) {
      std::size_t close = k;
      const std::vector<std::string> args = CallArguments(rhs, k, where, id, &close);
      rewritten += AddCall(t, id, args, where, t->feature_names);
      i = close + 1;
      continue;
    }
    if (!called && IsParamName(id) && !features.count(id)) params->insert(id);
    rewritten += id;
    i = j;
  }
  return rewritten;
}

}  // namespace

TemplateSpec ParseTemplate(const std::string& text, const std::vector<std::string>& feature_names) {
  const std::string where = "template '" + text + "'";
  TemplateSpec t;
  t.text = text;
  t.feature_names = feature_names;
  std::string rhs = text;
  const auto eq = text.find('=');
  if (eq != std::string::npos) {
    t.target = Trim(text.substr(0, eq));
    rhs = text.substr(eq + 1);
    Require(!t.target.empty() && IsIdentStart(t.target[0]) &&
                std::all_of(t.target.begin(), t.target.end(), IsIdentChar),
            where + ": the left-hand side of '=' must be the target's name");
    Require(rhs.find('=') == std::string::npos, where + ": more than one '='");
  }
  std::set<std::string> params;
  const std::string rewritten = RewriteCalls(&t, rhs, where, &params);
  Require(!t.calls.empty(), where + ": no sub-expression call (write e.g. y = F(x0, x1))");
  t.params.assign(params.begin(), params.end());
  std::sort(t.params.begin(), t.params.end(), [](const std::string& a, const std::string& b) {
    return std::stoll(a.substr(1)) < std::stoll(b.substr(1));
  });
  std::vector<std::string> names = feature_names;
  for (int c = 0; c < static_cast<int>(t.calls.size()); ++c) names.push_back(CallPlaceholder(c));
  for (const std::string& p : t.params) names.push_back(p);
  try {
    t.combiner = ParseInfix(rewritten, names);
  } catch (const srmpc::Error& e) {
    throw srmpc::Error(where + ": " + e.what());
  }
  return t;
}

Expression ExpandTemplate(const TemplateSpec& t, const TemplateParts& p) {
  Expander x(t, p);
  return x.Run();
}

Expression ExpandTemplateShared(const TemplateSpec& t, const TemplateParts& p, int* num_free) {
  Expander x(t, p);
  Expression e = x.Run();
  const int nfree = NumFreeConstants(p);
  std::vector<double> constants = FreeConstants(p);
  constants.insert(constants.end(), x.literals.begin(), x.literals.end());
  for (Node& n : e.nodes) {
    if (n.op != Op::kConstant) continue;
    const int s = x.source[n.index];
    n.index = s >= 0 ? s : nfree + (-1 - s);
  }
  e.constants = std::move(constants);
  if (num_free) *num_free = nfree;
  return e;
}

FitSummary FitTemplateConstants(const TemplateSpec& t, const DataView& x, const double* y,
                                const ConstantFitOptions& options, Rng* rng, TemplateParts* p) {
  ConstantFitOptions shared = options;
  Expression e = ExpandTemplateShared(t, *p, &shared.num_fitted);
  const FitSummary s = FitConstants(x, y, shared, rng, &e);
  if (s.status == FitStatus::kImproved) SetFreeConstants(e.constants, p);
  return s;
}

FitSummary RefitTemplateConstants(const TemplateSpec& t, const DataView& x, const double* y,
                                  const ConstantRefitOptions& options, TemplateParts* p) {
  ConstantRefitOptions shared = options;
  Expression e = ExpandTemplateShared(t, *p, &shared.num_fitted);
  const FitSummary s = RefitConstants(x, y, shared, &e);
  if (s.status == FitStatus::kImproved) SetFreeConstants(e.constants, p);
  return s;
}

std::vector<double> FreeConstants(const TemplateParts& p) {
  std::vector<double> out;
  for (const Expression& s : p.subs) out.insert(out.end(), s.constants.begin(), s.constants.end());
  out.insert(out.end(), p.params.begin(), p.params.end());
  return out;
}

int NumFreeConstants(const TemplateParts& p) {
  std::size_t n = p.params.size();
  for (const Expression& s : p.subs) n += s.constants.size();
  return static_cast<int>(n);
}

void SetFreeConstants(const std::vector<double>& values, TemplateParts* p) {
  std::size_t k = 0;
  for (Expression& s : p->subs) {
    for (double& c : s.constants) c = values[k++];
  }
  for (double& c : p->params) c = values[k++];
}

int TemplateComplexity(const TemplateParts& p, const ComplexityWeights& w) {
  int c = 0;
  for (const Expression& s : p.subs) c += Complexity(s, w);
  return c;
}

Expression SubstituteArguments(const Expression& e, const std::vector<Expression>& args) {
  ExpressionBuilder b;
  for (int i = 0; i < e.size(); ++i) {
    const Node& n = e.nodes[i];
    if (n.op == Op::kVariable)
      b.CopySubtree(args[n.index], args[n.index].size() - 1);
    else
      b.CopyNode(e, i);
  }
  return b.Build();
}

bool CheckTemplateParts(const TemplateSpec& t, const TemplateParts& p, std::string* error) {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (p.subs.size() != t.subs.size()) {
    return fail(std::to_string(p.subs.size()) + " sub-expressions, the template has " +
                std::to_string(t.subs.size()));
  }
  if (p.params.size() != t.params.size()) {
    return fail(std::to_string(p.params.size()) + " parameters, the template has " +
                std::to_string(t.params.size()));
  }
  for (std::size_t k = 0; k < p.subs.size(); ++k) {
    std::string err;
    if (!IsWellFormed(p.subs[k], t.subs[k].arity, &err)) {
      return fail("sub-expression " + t.subs[k].name + ": " + err);
    }
  }
  return true;
}

std::string PartsToString(const TemplateSpec& t, const TemplateParts& p) {
  std::string out;
  for (std::size_t k = 0; k < t.subs.size(); ++k) {
    const auto names = t.ArgNames(static_cast<int>(k));
    std::string args;
    for (const auto& n : names) args += (args.empty() ? "" : ", ") + n;
    out += (out.empty() ? "" : "; ") + t.subs[k].name + "(" + args +
           ") = " + ToInfix(p.subs[k], names);
  }
  for (std::size_t j = 0; j < t.params.size(); ++j) {
    out += "; " + t.params[j] + " = " + FormatNumber(p.params[j]);
  }
  return out;
}

namespace {

// One definition "NAME = text" or "NAME(u, v) = text" into *p (marks *defined).
void ParseDefinition(const TemplateSpec& t, const std::string& lhs_in, const std::string& rhs,
                     const std::string& where, TemplateParts* p, std::vector<bool>* defined) {
  const std::string lhs = Trim(lhs_in);
  std::string name = lhs;
  std::vector<std::string> arg_names;
  const auto open = lhs.find('(');
  if (open != std::string::npos) {
    Require(lhs.back() == ')', where + ": malformed definition '" + lhs + "'");
    name = Trim(lhs.substr(0, open));
    std::string inner = lhs.substr(open + 1, lhs.size() - open - 2);
    std::size_t start = 0;
    for (std::size_t i = 0; i <= inner.size(); ++i) {
      if (i == inner.size() || inner[i] == ',') {
        arg_names.push_back(Trim(inner.substr(start, i - start)));
        start = i + 1;
      }
    }
  }
  for (std::size_t j = 0; j < t.params.size(); ++j) {
    if (t.params[j] != name) continue;
    Require(open == std::string::npos, where + ": parameter " + name + " takes no arguments");
    try {
      const Expression e = ParseInfix(Trim(rhs), {});
      Require(e.size() == 1 && e.nodes[0].op == Op::kConstant,
              where + ": " + name + " must be a number");
      p->params[j] = e.constants[0];
    } catch (const srmpc::Error& e) {
      throw srmpc::Error(where + ": parameter " + name + ": " + e.what());
    }
    return;
  }
  const int s = t.SubIndex(name);
  Require(s >= 0, where + ": '" + name + "' is not a sub-expression or parameter of the template");
  if (arg_names.empty()) arg_names = t.ArgNames(s);
  Require(static_cast<int>(arg_names.size()) == t.subs[s].arity,
          where + ": " + name + " takes " + std::to_string(t.subs[s].arity) + " arguments");
  try {
    p->subs[s] = ParseInfix(Trim(rhs), arg_names);
  } catch (const srmpc::Error& e) {
    throw srmpc::Error(where + ": " + name + ": " + e.what());
  }
  (*defined)[s] = true;
}

}  // namespace

TemplateParts ParseParts(const TemplateSpec& t, const std::string& text) {
  const std::string where = "template parts '" + text + "'";
  TemplateParts p;
  p.subs.resize(t.subs.size());
  p.params.assign(t.params.size(), 1.0);
  std::vector<bool> defined(t.subs.size(), false);
  std::size_t start = 0;
  for (std::size_t i = 0; i <= text.size(); ++i) {
    if (i < text.size() && text[i] != ';' && text[i] != '\n') continue;
    const std::string def = Trim(text.substr(start, i - start));
    start = i + 1;
    if (def.empty()) continue;
    const auto eq = def.find('=');
    Require(eq != std::string::npos,
            where + ": '" + def + "' is not of the form NAME = expression");
    ParseDefinition(t, def.substr(0, eq), def.substr(eq + 1), where, &p, &defined);
  }
  for (std::size_t k = 0; k < t.subs.size(); ++k) {
    Require(defined[k], where + ": sub-expression " + t.subs[k].name + " is not defined");
  }
  return p;
}

TemplateParts PartsFromGuess(const TemplateSpec& t, const nlohmann::json& guess,
                             const std::string& where) {
  if (guess.is_string()) return ParseParts(t, guess.get<std::string>());
  Require(guess.is_object(),
          where + ": a template guess is a string or an object {\"G\": \"infix\", ...}");
  TemplateParts p;
  p.subs.resize(t.subs.size());
  p.params.assign(t.params.size(), 1.0);
  std::vector<bool> defined(t.subs.size(), false);
  for (auto it = guess.begin(); it != guess.end(); ++it) {
    const std::string key = it.key();
    std::string rhs;
    if (it.value().is_string())
      rhs = it.value().get<std::string>();
    else if (it.value().is_number())
      rhs = FormatNumber(it.value().get<double>());
    else
      throw srmpc::Error(where + "." + key + ": expected a string (or a number for a parameter)");
    ParseDefinition(t, key, rhs, where, &p, &defined);
  }
  for (std::size_t k = 0; k < t.subs.size(); ++k) {
    Require(defined[k], where + ": sub-expression " + t.subs[k].name + " is not defined");
  }
  return p;
}

nlohmann::json PartsToJson(const TemplateSpec& t, const TemplateParts& p) {
  nlohmann::json subs = nlohmann::json::array();
  for (std::size_t k = 0; k < t.subs.size(); ++k) {
    const auto names = t.ArgNames(static_cast<int>(k));
    nlohmann::json nodes = nlohmann::json::array();
    for (const Node& n : p.subs[k].nodes) {
      nodes.push_back(nlohmann::json::array({Name(n.op), n.arity, n.length, n.index}));
    }
    nlohmann::json constants = nlohmann::json::array();
    for (double c : p.subs[k].constants)
      constants.push_back(std::isfinite(c) ? nlohmann::json(c) : nlohmann::json());
    subs.push_back({{"name", t.subs[k].name},
                    {"arguments", names},
                    {"infix", ToInfix(p.subs[k], names)},
                    {"nodes", nodes},
                    {"constants", constants}});
  }
  nlohmann::json params = nlohmann::json::array();
  for (std::size_t j = 0; j < t.params.size(); ++j) {
    params.push_back(
        {{"name", t.params[j]},
         {"value", std::isfinite(p.params[j]) ? nlohmann::json(p.params[j]) : nlohmann::json()}});
  }
  return {{"subexpressions", subs}, {"parameters", params}};
}

TemplateParts PartsFromJson(const TemplateSpec& t, const JsonReader& j) {
  const std::vector<JsonReader> subs = j.RequireObject().Array("subexpressions").Elements();
  if (subs.size() != t.subs.size()) {
    j.Fail("subexpressions", "must be an array of " + std::to_string(t.subs.size()) +
                                 " entries, one per sub-expression of the template (got " +
                                 std::to_string(subs.size()) + ")");
  }
  TemplateParts p;
  p.subs.resize(t.subs.size());
  for (std::size_t k = 0; k < subs.size(); ++k) {
    const JsonReader& s = subs[k].RequireObject();
    if (s.Has("name") && s.String("name") != t.subs[k].name) {
      s.Fail("name", "must be the template's " + t.subs[k].name);
    }
    p.subs[k] = ExpressionFromJson(s.Array("nodes").json(), s.Array("constants").json(),
                                   t.subs[k].arity, s.Where());
  }
  p.params.assign(t.params.size(), 1.0);
  if (!j.Has("parameters")) {
    if (!t.params.empty()) j.Fail("parameters", "is missing (the template has parameters)");
    return p;
  }
  const std::vector<JsonReader> ps = j.Array("parameters").Elements();
  if (ps.size() != t.params.size()) {
    j.Fail("parameters", "must be an array of " + std::to_string(t.params.size()) +
                             " entries, one per parameter (got " + std::to_string(ps.size()) + ")");
  }
  for (std::size_t q = 0; q < ps.size(); ++q) {
    // {"name", "value"} objects (what PartsToJson writes) or bare numbers; null = not finite.
    const JsonReader v = ps[q].IsObject() ? ps[q].At("value") : ps[q];
    p.params[q] = v.json().is_null() ? std::nan("") : v.AsNumber();
  }
  return p;
}

namespace {

// Replaces each placeholder name (as printed) by the rendered call.
std::string ReplaceAll(std::string s, const std::string& from, const std::string& to) {
  for (std::size_t pos = s.find(from); pos != std::string::npos;
       pos = s.find(from, pos + to.size())) {
    s.replace(pos, from.size(), to);
  }
  return s;
}

template <typename Print>
std::string RenderCombiner(const TemplateSpec& t, Print print, const std::string& open,
                           const std::string& close,
                           const std::string& placeholder_as_printed_prefix,
                           const std::string& placeholder_as_printed_suffix) {
  std::vector<std::string> names = t.feature_names;
  for (int c = 0; c < static_cast<int>(t.calls.size()); ++c) names.push_back(CallPlaceholder(c));
  for (const std::string& p : t.params) names.push_back(p);
  std::string s = print(t.combiner, names);
  // The QQ suffix keeps QQcall1QQ from matching inside QQcall10QQ.
  for (int c = static_cast<int>(t.calls.size()) - 1; c >= 0; --c) {
    const auto& call = t.calls[c];
    std::string args;
    for (const Expression& a : call.args)
      args += (args.empty() ? "" : ", ") + print(a, t.feature_names);
    s = ReplaceAll(
        s, placeholder_as_printed_prefix + CallPlaceholder(c) + placeholder_as_printed_suffix,
        t.subs[call.sub].name + open + args + close);
  }
  return s;
}

}  // namespace

std::string CombinerToInfix(const TemplateSpec& t) {
  return RenderCombiner(
      t, [](const Expression& e, const std::vector<std::string>& n) { return ToInfix(e, n); }, "(",
      ")", "", "");
}

std::string TemplateToLatex(const TemplateSpec& t, const TemplateParts& p,
                            const std::string& target) {
  std::string out;
  for (std::size_t k = 0; k < t.subs.size(); ++k) {
    std::vector<std::string> names, latex_names;
    for (int i = 0; i < t.subs[k].arity; ++i) {
      names.push_back("a" + std::to_string(i));
      latex_names.push_back("a_{" + std::to_string(i) + "}");
    }
    std::string args;
    for (const auto& n : latex_names) args += (args.empty() ? "" : ", ") + n;
    out += t.subs[k].name + "\\left(" + args + "\\right) = " + ToLatex(p.subs[k], names) + " \\\\ ";
  }
  for (std::size_t j = 0; j < t.params.size(); ++j) {
    out += ToLatex(MakeVariable(0), {t.params[j]}) + " = " + FormatNumber(p.params[j]) + " \\\\ ";
  }
  const std::string lhs = target.empty() ? "y" : ToLatex(MakeVariable(0), {target});
  out +=
      lhs + " = " +
      RenderCombiner(
          t, [](const Expression& e, const std::vector<std::string>& n) { return ToLatex(e, n); },
          "\\left(", "\\right)", "\\mathrm{", "}") +
      " \\\\ ";
  out += lhs + " = " + ToLatex(ExpandTemplate(t, p), t.feature_names);
  return out;
}

std::string TemplateToSympy(const TemplateSpec& t, const TemplateParts& p,
                            const std::string& target) {
  std::string out;
  for (std::size_t k = 0; k < t.subs.size(); ++k) {
    const auto names = t.ArgNames(static_cast<int>(k));
    std::string args;
    for (const auto& n : names) args += (args.empty() ? "" : ", ") + n;
    out += "# " + t.subs[k].name + "(" + args + ") = " + ToSympy(p.subs[k], names) + "\n";
  }
  for (std::size_t j = 0; j < t.params.size(); ++j) {
    out += "# " + t.params[j] + " = " + FormatNumber(p.params[j]) + "\n";
  }
  out +=
      "# " + (target.empty() ? std::string("y") : target) + " = " +
      RenderCombiner(
          t, [](const Expression& e, const std::vector<std::string>& n) { return ToSympy(e, n); },
          "(", ")", "", "") +
      "\n";
  out += ToSympy(ExpandTemplate(t, p), t.feature_names);
  return out;
}

}  // namespace srmpc::sr
