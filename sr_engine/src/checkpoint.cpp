// Checkpoints of the search state and the JSON form of expressions.
#include <cmath>
#include <limits>

#include "srmpc/common/error.h"
#include "srmpc/common/json_io.h"
#include "srmpc/common/version.h"
#include "srmpc/sr_engine/search.h"

namespace srmpc::sr {

namespace {

nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }
double NumFrom(const nlohmann::json& j, const std::string& where) {
  if (j.is_null()) return std::numeric_limits<double>::quiet_NaN();
  if (!j.is_number()) throw srmpc::Error(where + ": expected a number or null, got " + j.dump());
  return j.get<double>();
}

constexpr const char* kCheckpointSchema = "srmpc.sr_checkpoint";

nlohmann::json MemberToJson(const Member& m) {
  nlohmann::json j = ExpressionToJson(m.expr);
  j["loss"] = Num(m.loss);
  j["cost"] = Num(m.cost);
  j["complexity"] = m.complexity;
  j["birth"] = m.birth;
  if (!m.parts.empty()) {  // a templated member: its sub-expressions and parameters
    nlohmann::json subs = nlohmann::json::array();
    for (const Expression& e : m.parts.subs) subs.push_back(ExpressionToJson(e));
    nlohmann::json params = nlohmann::json::array();
    for (double v : m.parts.params) params.push_back(Num(v));
    j["template"] = {{"subexpressions", subs}, {"parameters", params}};
  }
  return j;
}

Member MemberFromJson(const nlohmann::json& j, const std::string& where) {
  Member m;
  m.expr = ExpressionFromJson(j.at("nodes"), j.at("constants"), -1, where);
  m.loss = NumFrom(j.at("loss"), where + ".loss");
  if (std::isnan(m.loss)) m.loss = std::numeric_limits<double>::infinity();
  m.cost = NumFrom(j.at("cost"), where + ".cost");
  if (std::isnan(m.cost)) m.cost = std::numeric_limits<double>::infinity();
  m.complexity = j.at("complexity").get<int>();
  m.birth = j.at("birth").get<long long>();
  if (j.contains("template")) {
    const auto& t = j.at("template");
    for (const auto& e : t.at("subexpressions")) {
      m.parts.subs.push_back(ExpressionFromJson(e.at("nodes"), e.at("constants"), -1, where + ".template"));
    }
    for (const auto& v : t.at("parameters")) m.parts.params.push_back(NumFrom(v, where + ".template.parameters"));
  }
  return m;
}

}  // namespace

nlohmann::json ExpressionToJson(const Expression& e) {
  nlohmann::json nodes = nlohmann::json::array();
  for (const Node& n : e.nodes) {
    nodes.push_back(nlohmann::json::array({Name(n.op), n.arity, n.length, n.index}));
  }
  nlohmann::json constants = nlohmann::json::array();
  for (double c : e.constants) constants.push_back(Num(c));
  return {{"nodes", nodes}, {"constants", constants}};
}

Expression ExpressionFromJson(const nlohmann::json& nodes, const nlohmann::json& constants,
                              int num_features, const std::string& where) {
  if (!nodes.is_array()) throw srmpc::Error(where + ": 'nodes' must be an array");
  if (!constants.is_array()) throw srmpc::Error(where + ": 'constants' must be an array");
  Expression e;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const auto& n = nodes[i];
    const std::string w = where + ".nodes[" + std::to_string(i) + "]";
    if (!n.is_array() || n.size() != 4 || !n[0].is_string() || !n[1].is_number_integer() ||
        !n[2].is_number_integer() || !n[3].is_number_integer()) {
      throw srmpc::Error(w + ": expected [op, arity, length, index], got " + n.dump());
    }
    const std::string name = n[0].get<std::string>();
    Node node;
    if (name == "const") node.op = Op::kConstant;
    else if (name == "var") node.op = Op::kVariable;
    else if (auto op = ParseOperator(name)) node.op = *op;
    else throw srmpc::Error(w + ": unknown operator '" + name + "'");
    const int arity = n[1].get<int>(), length = n[2].get<int>();
    if (arity < 0 || arity > 2 || length < 1 || length > 65535) {
      throw srmpc::Error(w + ": arity or length out of range");
    }
    node.arity = static_cast<std::uint8_t>(arity);
    node.length = static_cast<std::uint16_t>(length);
    // Range-checked before the conversion: an index such as 2^32 must not wrap to feature 0.
    if (n[3].get<long long>() < std::numeric_limits<std::int32_t>::min() ||
        (n[3].is_number_unsigned() && n[3].get<std::uint64_t>() >
                                          static_cast<std::uint64_t>(std::numeric_limits<std::int32_t>::max()))) {
      throw srmpc::Error(w + ": index " + n[3].dump() + " is out of range");
    }
    node.index = static_cast<std::int32_t>(n[3].get<long long>());
    e.nodes.push_back(node);
  }
  for (std::size_t i = 0; i < constants.size(); ++i) {
    e.constants.push_back(NumFrom(constants[i], where + ".constants[" + std::to_string(i) + "]"));
  }
  std::string err;
  if (!IsWellFormed(e, num_features, &err)) throw srmpc::Error(where + ": " + err);
  return e;
}

void WriteCheckpoint(const std::string& path, const SearchOptions& options, const SearchState& s) {
  nlohmann::json islands = nlohmann::json::array();
  for (const Island& isl : s.islands) {
    nlohmann::json members = nlohmann::json::array();
    for (const Member& m : isl.members) members.push_back(MemberToJson(m));
    const auto& r = isl.rng.state();
    islands.push_back({{"rng", {r[0], r[1], r[2], r[3]}},
                       {"next_birth", isl.next_birth},
                       {"members", members}});
  }
  nlohmann::json hof = nlohmann::json::array();
  for (const auto& slot : s.hall_of_fame.slots()) {
    hof.push_back(slot ? MemberToJson(*slot) : nlohmann::json());
  }
  nlohmann::json j = {{"schema", kCheckpointSchema},
                      {"schema_version", 1},
                      {"producer", kProducer},
                      {"options", ToJson(options)},
                      {"state",
                       {{"iteration", s.iteration},
                        {"evaluations", s.evaluations},
                        {"elapsed_seconds", s.elapsed_seconds},
                        {"frequencies", s.frequencies},
                        {"hall_of_fame", hof},
                        {"islands", islands}}}};
  WriteJsonFile(path, j);
}

SearchState ReadCheckpoint(const std::string& path, SearchOptions* options) {
  const nlohmann::json j = ReadJsonFile(path);
  CheckSchema(j, kCheckpointSchema, 1, path);
  try {
    if (options) *options = OptionsFromJson(j.at("options"), path + ": options");
    const auto& st = j.at("state");
    SearchState s;
    s.iteration = st.at("iteration").get<int>();
    s.evaluations = st.at("evaluations").get<long long>();
    s.elapsed_seconds = st.at("elapsed_seconds").get<double>();
    s.frequencies = st.at("frequencies").get<std::vector<double>>();
    const auto& hof = st.at("hall_of_fame");
    s.hall_of_fame = HallOfFame(static_cast<int>(hof.size()) - 1);
    for (std::size_t k = 0; k < hof.size(); ++k) {
      if (!hof[k].is_null()) {
        s.hall_of_fame.mutable_slots()[k] = MemberFromJson(hof[k], path + ": hall_of_fame[" + std::to_string(k) + "]");
      }
    }
    for (const auto& isl : st.at("islands")) {
      Island island;
      const auto r = isl.at("rng").get<std::vector<std::uint64_t>>();
      if (r.size() != 4) throw srmpc::Error(path + ": bad rng state");
      island.rng.set_state({r[0], r[1], r[2], r[3]});
      island.next_birth = isl.at("next_birth").get<long long>();
      for (const auto& m : isl.at("members")) island.members.push_back(MemberFromJson(m, path + ": member"));
      s.islands.push_back(std::move(island));
    }
    return s;
  } catch (const nlohmann::json::exception& e) {
    throw srmpc::Error(path + ": malformed checkpoint: " + e.what());
  }
}

}  // namespace srmpc::sr
