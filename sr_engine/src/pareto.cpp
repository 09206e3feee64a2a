#include "srmpc/sr_engine/pareto.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <set>
#include <sstream>

#include "srmpc/common/atomic_file.h"
#include "srmpc/common/error.h"
#include "srmpc/common/json_io.h"
#include "srmpc/common/json_reader.h"
#include "srmpc/common/version.h"
#include "srmpc/sr_engine/free_run.h"
#include "srmpc/sr_engine/interpreter.h"
#include "srmpc/sr_engine/operators.h"
#include "srmpc/sr_engine/template.h"

namespace srmpc::sr {

namespace {

nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

// Size limits of a front file (docs/formats.md), checked before any member is built: a node's
// subtree length is 16 bits, so no expression can have more nodes than that.
constexpr std::size_t kMaxFrontMembers = 100000;
constexpr std::size_t kMaxExpressionNodes = 65535;
constexpr std::size_t kMaxFeatures = 100000;

// The complexity weights the front's labels were computed with: the complexity_of_* keys of its
// "options" (the defaults where absent). Only those keys are read, so a front written with other
// options (or by an older version) still loads.
ComplexityWeights FrontWeights(const JsonReader& options) {
  SearchOptions o;
  const auto weight = [](const JsonReader& v) {
    const double w = v.AsFiniteNumber();
    if (w < 0) v.Fail("must be >= 0 (got " + FormatNumber(w) + ")");
    return w;
  };
  options.RequireObject();
  if (const auto c = options.Find("complexity_of_constants"))
    o.complexity_of_constants = weight(*c);
  if (const auto v = options.Find("complexity_of_variables"))
    o.complexity_of_variables = weight(*v);
  if (const auto ops = options.OptionalObject("complexity_of_operators")) {
    for (const auto& [name, v] : ops->Members()) {
      if (!ParseOperator(name)) v.Fail("unknown operator");
      o.complexity_of_operators[name] = weight(v);
    }
  }
  return o.Weights();
}

// A stored loss is a mean squared error: >= 0, or null for "not measured".
double LossOrNan(const JsonReader& m, const std::string& key) {
  const double v = m.NumberOrNull(key);
  if (v < 0) m.Fail(key, "a loss must be >= 0 (got " + FormatNumber(v) + ")");
  return v;
}

// The fields above the member list; the optional objects default to empty ones.
void ReadFrontHeader(const JsonReader& r, ParetoFront* f) {
  f->producer = r.String("producer", "");
  f->target = r.String("target");
  f->features = r.StringArray("features");
  f->seed = r.Unsigned("seed", 0);
  f->options = r.OptionalObject("options") ? r.At("options").json() : nlohmann::json::object();
  f->dataset = r.OptionalObject("dataset") ? r.At("dataset").json() : nlohmann::json::object();
  f->search = r.OptionalObject("search") ? r.At("search").json() : nlohmann::json::object();
  // The one search field a reader uses (SelectMember's round-off floor): checked here, so that
  // a bad value is an error naming the file, not a silent "unknown".
  if (const auto search = r.OptionalObject("search"); search && search->Has("baseline_loss")) {
    search->NumberOrNull("baseline_loss");
  }
  f->model_selection = r.String("model_selection", "best");
  if (r.Has("template") && !r.At("template").json().is_null()) {
    f->template_expression = r.String("template");
  }
  if (f->features.empty() || f->features.size() > kMaxFeatures) {
    r.Fail("features", std::to_string(f->features.size()) + " names (need 1.." +
                           std::to_string(kMaxFeatures) + ")");
  }
  if (f->target.empty()) r.Fail("target", "empty name");
  std::set<std::string> seen;
  for (std::size_t i = 0; i < f->features.size(); ++i) {
    const std::string key = "features[" + std::to_string(i) + "]";
    if (f->features[i].empty()) r.Fail(key, "empty name");
    if (!seen.insert(f->features[i]).second) {
      r.Fail(key, "'" + f->features[i] + "' appears twice (feature names must be unique)");
    }
  }
}

// Every constant is used by exactly one constant node: the search numbers them in leaf order,
// so an unused ("extra") or shared constant means the file was not written by it.
void CheckConstantsMatchNodes(const Expression& e, const JsonReader& m) {
  std::vector<int> uses(e.constants.size(), 0);
  for (const Node& n : e.nodes) {
    if (n.op == Op::kConstant) ++uses[static_cast<std::size_t>(n.index)];
  }
  for (std::size_t k = 0; k < uses.size(); ++k) {
    if (uses[k] != 1) {
      m.Fail("constants", "constant " + std::to_string(k) + " is used by " +
                              std::to_string(uses[k]) +
                              " nodes (each constant belongs to exactly one node)");
    }
  }
}

// A front is a Pareto front: complexity strictly increasing and loss strictly decreasing from
// member to member (a member no better than a simpler one is dominated). Unmeasured (null)
// losses are not compared.
void CheckParetoOrder(const std::vector<FrontMember>& members, const JsonReader& list) {
  for (std::size_t i = 1; i < members.size(); ++i) {
    const FrontMember &a = members[i - 1], &b = members[i];
    const JsonReader m = list[i];
    if (b.complexity <= a.complexity) {
      m.Fail("complexity", std::to_string(b.complexity) + " after " + std::to_string(a.complexity) +
                               ": members must be in strictly increasing complexity");
    }
    if (std::isfinite(a.loss) && std::isfinite(b.loss) && !(b.loss < a.loss)) {
      m.Fail("loss", FormatNumber(b.loss) + " is not below the simpler member's " +
                         FormatNumber(a.loss) + ": a dominated member is not on a Pareto front");
    }
  }
}

// A templated member's stored expansion must be the expansion of its stored parts.
void CheckTemplateExpansion(const TemplateSpec& spec, const FrontMember& fm, const JsonReader& m) {
  const Expression expanded = ExpandTemplate(spec, fm.parts);
  bool same =
      expanded.nodes == fm.expr.nodes && expanded.constants.size() == fm.expr.constants.size();
  for (std::size_t k = 0; same && k < expanded.constants.size(); ++k) {
    const double a = expanded.constants[k], b = fm.expr.constants[k];
    same = a == b || (std::isnan(a) && std::isnan(b));
  }
  if (!same) m.Fail("'nodes'/'constants' are not the expansion of the template's sub-expressions");
}

// The expression of member `m`: its nodes and constants, within the size limits.
Expression MemberExpression(const JsonReader& m, int num_features) {
  const JsonReader nodes = m.At("nodes"), constants = m.At("constants");
  if (nodes.IsArray() && nodes.size() > kMaxExpressionNodes) {
    nodes.Fail(std::to_string(nodes.size()) + " nodes (at most " +
               std::to_string(kMaxExpressionNodes) + ")");
  }
  if (constants.IsArray() && constants.size() > kMaxExpressionNodes) {
    constants.Fail(std::to_string(constants.size()) + " constants (at most " +
                   std::to_string(kMaxExpressionNodes) + ")");
  }
  return ExpressionFromJson(nodes.json(), constants.json(), num_features, m.Where());
}

FrontMember MemberFromJson(const JsonReader& m, const ParetoFront& f,
                           const ComplexityWeights& weights,
                           const std::optional<TemplateSpec>& spec) {
  m.RequireObject();
  FrontMember fm;
  fm.complexity = m.Int("complexity", 0, static_cast<int>(kMaxExpressionNodes) * 1000);
  fm.loss = LossOrNan(m, "loss");
  fm.validation_loss = LossOrNan(m, "validation_loss");
  fm.score = m.NumberOrNull("score");
  fm.expr = MemberExpression(m, static_cast<int>(f.features.size()));
  CheckConstantsMatchNodes(fm.expr, m);
  if (m.Has("template") && !m.At("template").json().is_null()) {
    if (!spec) m.Fail("a member with a 'template' object in a front without a template");
    fm.parts = PartsFromJson(*spec, m.At("template"));
    CheckTemplateExpansion(*spec, fm, m);
  }
  // The label must be what the search would compute (the sum of the sub-expressions' for a
  // templated member), or a selection by complexity would pick a different model.
  const int computed =
      fm.parts.empty() ? Complexity(fm.expr, weights) : TemplateComplexity(fm.parts, weights);
  if (computed != fm.complexity) {
    m.Fail("complexity",
           "label " + std::to_string(fm.complexity) + " but the " +
               (fm.parts.empty() ? "nodes give " : "template's sub-expressions give ") +
               std::to_string(computed) + " (with the front's complexity weights)");
  }
  return fm;
}

}  // namespace

TemplateSpec ParetoFront::Template() const {
  if (template_expression.empty()) throw srmpc::Error("the front has no template");
  return ParseTemplate(template_expression, features);
}

void ComputeScores(std::vector<FrontMember>* members, double loss_floor) {
  const double floor = std::max(loss_floor, std::numeric_limits<double>::min());
  for (std::size_t i = 0; i < members->size(); ++i) {
    FrontMember& m = (*members)[i];
    if (i == 0) {
      m.score = 0;
      continue;
    }
    const FrontMember& prev = (*members)[i - 1];
    const double dc = m.complexity - prev.complexity;
    const double l = std::max(m.loss, floor), lp = std::max(prev.loss, floor);
    m.score = dc > 0 ? -std::log(l / lp) / dc : 0.0;
  }
}

int SelectMember(const ParetoFront& front, const std::string& rule) {
  const auto& ms = front.members;
  if (rule != "best" && rule != "accuracy" && rule != "score") {
    throw srmpc::Error("unknown selection rule '" + rule + "' (use best, accuracy or score)");
  }
  if (ms.empty()) return -1;
  int best_loss = 0;
  for (int i = 1; i < static_cast<int>(ms.size()); ++i) {
    if (ms[i].loss < ms[best_loss].loss) best_loss = i;
  }
  if (rule == "accuracy") return best_loss;
  // Below the round-off floor losses are all "exact": without it, a larger member whose loss
  // is 1e-33 instead of the exact law's 1e-31 would push the law out of the 1.5x window.
  // search.baseline_loss is optional (hand-made and imported fronts lack it; null = unknown);
  // ReadFront checked its type, an in-memory front is the caller's.
  const JsonReader search(front.search, "front", "search");
  const double baseline = search.IsObject() && search.Has("baseline_loss")
                              ? search.NumberOrNull("baseline_loss")
                              : std::numeric_limits<double>::quiet_NaN();
  const double floor = std::isfinite(baseline) ? kLossFloorRelative * baseline : 0.0;
  const double limit = 1.5 * std::max(ms[best_loss].loss, floor);
  int pick = -1;
  for (int i = 0; i < static_cast<int>(ms.size()); ++i) {
    if (rule == "best" && !(ms[i].loss <= limit)) continue;
    if (pick < 0 || ms[i].score > ms[pick].score) pick = i;
  }
  return pick < 0 ? best_loss : pick;
}

MemberSelection MemberSelection::Rule(const std::string& rule) {
  MemberSelection s;
  s.kind = Kind::kRule;
  s.rule = rule;
  return s;
}

MemberSelection MemberSelection::Complexity(int complexity) {
  MemberSelection s;
  s.kind = Kind::kComplexity;
  s.value = complexity;
  return s;
}

MemberSelection MemberSelection::Index(int index) {
  MemberSelection s;
  s.kind = Kind::kIndex;
  s.value = index;
  return s;
}

std::string MemberSelection::ToString() const {
  switch (kind) {
    case Kind::kRule:
      return "rule=" + rule;
    case Kind::kComplexity:
      return "complexity=" + std::to_string(value);
    case Kind::kIndex:
      return "index=" + std::to_string(value);
  }
  return "?";
}

nlohmann::json MemberSelection::ToJson() const {
  switch (kind) {
    case Kind::kRule:
      return {{"rule", rule}};
    case Kind::kComplexity:
      return {{"complexity", value}};
    case Kind::kIndex:
      return {{"index", value}};
  }
  return nlohmann::json::object();
}

MemberSelection MemberSelection::FromJson(const JsonReader& j) {
  if (!j.IsObject() || j.size() != 1) {
    j.Fail("must be an object with exactly one of \"rule\", \"complexity\" or \"index\"");
  }
  if (j.Has("rule")) {
    const std::string r = j.String("rule");
    if (r != "best" && r != "accuracy" && r != "score") {
      j.Fail("rule", "unknown selection rule '" + r + "' (use best, accuracy or score)");
    }
    return Rule(r);
  }
  if (j.Has("complexity")) return Complexity(j.Int("complexity"));
  if (j.Has("index")) return Index(j.Int("index"));
  j.Fail("unknown key '" + j.Members().front().first + "' (use rule, complexity or index)");
}

int SelectMember(const ParetoFront& front, const MemberSelection& selection,
                 const std::string& source) {
  const int n = static_cast<int>(front.members.size());
  if (n == 0) throw srmpc::Error(source + ": the front has no members");
  switch (selection.kind) {
    case MemberSelection::Kind::kRule:
      try {
        return SelectMember(front, selection.rule);
      } catch (const srmpc::Error& e) {
        throw srmpc::Error(source + ": " + e.what());
      }
    case MemberSelection::Kind::kComplexity:
      for (int i = 0; i < n; ++i) {
        if (front.members[i].complexity == selection.value) return i;
      }
      {
        std::string have;
        for (const auto& m : front.members)
          have += (have.empty() ? "" : ", ") + std::to_string(m.complexity);
        throw srmpc::Error(source + ": no member has complexity " +
                           std::to_string(selection.value) + " (the front has " + have + ")");
      }
    case MemberSelection::Kind::kIndex:
      if (selection.value < 0 || selection.value >= n) {
        throw srmpc::Error(source + ": member index " + std::to_string(selection.value) +
                           " is out of range (0.." + std::to_string(n - 1) + ")");
      }
      return selection.value;
  }
  return -1;
}

ParetoFront MakeFront(const SearchResult& result, const SearchOptions& options,
                      const DatasetBundle& data) {
  ParetoFront f;
  f.producer = kProducer;
  f.target = data.train.target_name;
  f.features = data.train.feature_names;
  f.seed = options.seed;
  f.options = ToJson(options);
  f.dataset = data.metadata;
  f.model_selection = options.model_selection;
  f.template_expression = options.template_expression;
  f.search = {{"status", ToString(result.summary.status)},
              {"message", result.summary.message},
              {"iterations", result.summary.iterations},
              {"resumed", result.summary.resumed},
              {"evaluations", result.summary.evaluations},
              {"baseline_loss", Num(result.summary.baseline_loss)},
              {"loss", options.loss_horizon > 1 ? "free_run_mse" : "mse"}};
  if (options.loss_horizon > 1) f.search["loss_horizon"] = options.loss_horizon;
  BatchScratch<double> scratch;
  std::vector<double> buf;
  for (const Member& m : result.front) {
    FrontMember fm;
    fm.complexity = m.complexity;
    fm.loss = m.loss;
    fm.expr = m.expr;
    fm.parts = m.parts;
    fm.validation_loss = std::numeric_limits<double>::quiet_NaN();
    if (data.validation) {
      if (options.loss_horizon > 1) {
        FreeRunScratch fr;
        const auto lags =
            NarxFeedbackFeatures(data.validation->feature_names, data.validation->target_name);
        fm.validation_loss = FreeRunMse(m.expr, data.validation->view(), data.validation->y.data(),
                                        lags, options.loss_horizon, nullptr, 0, &fr);
      } else {
        fm.validation_loss = MeanSquaredError(m.expr, data.validation->view(),
                                              data.validation->y.data(), &scratch, &buf);
      }
    }
    f.members.push_back(std::move(fm));
  }
  ComputeScores(&f.members, kLossFloorRelative * result.summary.baseline_loss);
  return f;
}

nlohmann::json FrontToJson(const ParetoFront& front) {
  nlohmann::json members = nlohmann::json::array();
  std::optional<TemplateSpec> spec;
  if (!front.template_expression.empty()) spec = front.Template();
  for (const FrontMember& m : front.members) {
    nlohmann::json e = ExpressionToJson(m.expr);
    nlohmann::json jm = {{"complexity", m.complexity},
                         {"loss", Num(m.loss)},
                         {"validation_loss", Num(m.validation_loss)},
                         {"score", Num(m.score)},
                         {"infix", ToInfix(m.expr, front.features)},
                         {"latex", ToLatex(m.expr, front.features)},
                         {"nodes", e["nodes"]},
                         {"constants", e["constants"]}};
    if (spec && !m.parts.empty()) {
      nlohmann::json t = PartsToJson(*spec, m.parts);
      t["definitions"] = PartsToString(*spec, m.parts);
      jm["template"] = t;
    }
    members.push_back(std::move(jm));
  }
  nlohmann::json selection = nlohmann::json::object();
  for (const char* rule : {"best", "accuracy", "score"})
    selection[rule] = SelectMember(front, rule);
  return {
      {"schema", kParetoSchema},
      {"schema_version", kParetoSchemaVersion},
      {"producer", front.producer},
      {"target", front.target},
      {"features", front.features},
      {"seed", front.seed},
      {"model_selection", front.model_selection},
      {"selection", selection},
      {"options", front.options},
      {"dataset", front.dataset},
      {"search", front.search},
      {"template", front.template_expression.empty() ? nlohmann::json()
                                                     : nlohmann::json(front.template_expression)},
      {"front", members}};
}

ParetoFront FrontFromJson(const nlohmann::json& j, const std::string& source) {
  CheckSchema(j, kParetoSchema, kParetoSchemaVersion, source);
  const JsonReader r(j, source);
  ParetoFront f;
  ReadFrontHeader(r, &f);
  const JsonReader members = r.Array("front");
  if (members.size() > kMaxFrontMembers) {
    members.Fail(std::to_string(members.size()) + " members (at most " +
                 std::to_string(kMaxFrontMembers) + ")");
  }
  const ComplexityWeights weights = FrontWeights(JsonReader(f.options, source, "options"));
  std::optional<TemplateSpec> spec;
  if (!f.template_expression.empty()) {
    try {
      spec = f.Template();
    } catch (const srmpc::Error& e) {
      throw srmpc::Error(source + ": " + e.what());
    }
  }
  for (const JsonReader& m : members.Elements()) {
    f.members.push_back(MemberFromJson(m, f, weights, spec));
  }
  CheckParetoOrder(f.members, members);
  return f;
}

void WriteFront(const std::filesystem::path& path, const ParetoFront& front) {
  WriteJsonFile(path, FrontToJson(front));
}

ParetoFront ReadFront(const std::filesystem::path& path) {
  return FrontFromJson(ReadJsonFile(path), path.string());
}

std::string FrontCsv(const ParetoFront& front) {
  std::ostringstream out;
  out << "complexity,loss,validation_loss,score,equation\n";
  auto num = [](double v) { return std::isfinite(v) ? FormatNumber(v) : std::string(); };
  for (const FrontMember& m : front.members) {
    std::string eq = ToInfix(m.expr, front.features);
    std::string quoted = "\"";
    for (char ch : eq) quoted += ch == '"' ? std::string("\"\"") : std::string(1, ch);
    quoted += "\"";
    out << m.complexity << "," << num(m.loss) << "," << num(m.validation_loss) << ","
        << num(m.score) << "," << quoted << "\n";
  }
  return out.str();
}

std::string FrontTable(const ParetoFront& front, const std::string& rule) {
  const int pick = SelectMember(front, rule);
  std::ostringstream out;
  char line[256];
  std::snprintf(line, sizeof line, "   %-10s %-13s %-13s %-10s %s\n", "complexity", "loss",
                "valid_loss", "score", "equation");
  out << line;
  for (int i = 0; i < static_cast<int>(front.members.size()); ++i) {
    const FrontMember& m = front.members[i];
    char vl[32];
    if (std::isfinite(m.validation_loss))
      std::snprintf(vl, sizeof vl, "%.6g", m.validation_loss);
    else
      std::snprintf(vl, sizeof vl, "-");
    std::snprintf(line, sizeof line, "%-2s %-10d %-13.6g %-13s %-10.4g ", i == pick ? ">>" : "",
                  m.complexity, m.loss, vl, m.score);
    out << line << ToInfix(m.expr, front.features) << "\n";
  }
  if (!front.template_expression.empty()) {
    const TemplateSpec spec = front.Template();
    out << "template: " << front.template_expression << "\n";
    for (const FrontMember& m : front.members) {
      if (!m.parts.empty())
        out << "   " << m.complexity << ": " << PartsToString(spec, m.parts) << "\n";
    }
  }
  out << "target: " << front.target << "; selection rule: " << rule;
  if (pick >= 0) out << " -> complexity " << front.members[pick].complexity;
  out << "\n";
  return out.str();
}

}  // namespace srmpc::sr
