// Checkpoints of the search state, the run fingerprints they carry, the JSON form of
// expressions, and the byte form of island updates shipped between processes.
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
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

// ---------------------------------------------------------------------------------------------
// Run fingerprints

namespace {

// FNV-1a, 64 bits: a stable hash (the same on every platform and version), not a secure one.
class Fnv1a {
 public:
  void Add(const void* data, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) h_ = (h_ ^ b[i]) * 0x100000001b3ULL;
  }
  void Add(const std::string& s) {
    const std::uint64_t n = s.size();
    Add(&n, sizeof n);  // the length first, so that ("ab","c") and ("a","bc") differ
    Add(s.data(), s.size());
  }
  std::string Hex() const {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h_));
    return buf;
  }

 private:
  std::uint64_t h_ = 0xcbf29ce484222325ULL;
};

}  // namespace

std::string DataFingerprint(const Dataset& train) {
  Fnv1a h;
  for (const std::string& n : train.feature_names) h.Add(n);
  h.Add(train.target_name);
  const std::int64_t rows = train.rows;
  h.Add(&rows, sizeof rows);
  h.Add(train.x.data(), train.x.size() * sizeof(double));
  h.Add(train.y.data(), train.y.size() * sizeof(double));
  return h.Hex();
}

nlohmann::json ResultShapingOptions(const SearchOptions& options) {
  nlohmann::json j = ToJson(options);
  for (const char* k : {"timeout_in_seconds", "max_evals", "early_stop_condition", "early_stop_max_complexity",
                        "guesses", "model_selection"}) {
    j.erase(k);
  }
  if (options.warmup_maxsize_by <= 0) j.erase("niterations");
  return j;
}

std::string OptionsFingerprint(const SearchOptions& options) {
  Fnv1a h;
  h.Add(ResultShapingOptions(options).dump());  // keys sorted: a canonical text
  return h.Hex();
}

RunFingerprint MakeRunFingerprint(const Dataset& train, const SearchOptions& options) {
  return {DataFingerprint(train), OptionsFingerprint(options), ResultShapingOptions(options)};
}

// ---------------------------------------------------------------------------------------------
// Island updates as bytes: CBOR of arrays, every double as its 64-bit pattern (bit-exact, NaN
// payloads and infinities included, which the checkpoints' JSON numbers cannot carry).

namespace {

std::uint64_t Bits(double v) { return std::bit_cast<std::uint64_t>(v); }
double FromBits(const nlohmann::json& j) { return std::bit_cast<double>(j.get<std::uint64_t>()); }

nlohmann::json RawExpression(const Expression& e) {
  nlohmann::json nodes = nlohmann::json::array();
  for (const Node& n : e.nodes) nodes.push_back({static_cast<int>(n.op), n.arity, n.length, n.index});
  nlohmann::json constants = nlohmann::json::array();
  for (double c : e.constants) constants.push_back(Bits(c));
  return {nodes, constants};
}

Expression ExpressionFromRaw(const nlohmann::json& j, int num_features) {
  Expression e;
  for (const auto& n : j.at(0)) {
    const int op = n.at(0).get<int>();
    if (op < 0 || op >= kNumOps) throw srmpc::Error("island update: operator code out of range");
    Node node;
    node.op = static_cast<Op>(op);
    node.arity = n.at(1).get<std::uint8_t>();
    node.length = n.at(2).get<std::uint16_t>();
    node.index = n.at(3).get<std::int32_t>();
    e.nodes.push_back(node);
  }
  for (const auto& c : j.at(1)) e.constants.push_back(FromBits(c));
  std::string err;
  if (!IsWellFormed(e, num_features, &err)) throw srmpc::Error("island update: " + err);
  return e;
}

nlohmann::json RawMember(const Member& m) {
  nlohmann::json subs = nlohmann::json::array();
  for (const Expression& e : m.parts.subs) subs.push_back(RawExpression(e));
  nlohmann::json params = nlohmann::json::array();
  for (double v : m.parts.params) params.push_back(Bits(v));
  return {RawExpression(m.expr), Bits(m.loss), Bits(m.cost), m.complexity, m.birth, subs, params};
}

Member MemberFromRaw(const nlohmann::json& j, int num_features) {
  Member m;
  m.expr = ExpressionFromRaw(j.at(0), num_features);
  m.loss = FromBits(j.at(1));
  m.cost = FromBits(j.at(2));
  m.complexity = j.at(3).get<int>();
  m.birth = j.at(4).get<long long>();
  // Sub-expressions read template arguments, not the data's features: no feature bound.
  for (const auto& e : j.at(5)) m.parts.subs.push_back(ExpressionFromRaw(e, -1));
  for (const auto& v : j.at(6)) m.parts.params.push_back(FromBits(v));
  return m;
}

}  // namespace

std::string EncodeIslandUpdates(const std::vector<IslandUpdate>& updates, const std::vector<int>& owned) {
  nlohmann::json all = nlohmann::json::array();
  for (int p : owned) {
    const IslandUpdate& u = updates.at(p);
    nlohmann::json members = nlohmann::json::array();
    for (const Member& m : u.island.members) members.push_back(RawMember(m));
    nlohmann::json seen = nlohmann::json::array();
    for (const Member& m : u.best_seen) seen.push_back(RawMember(m));
    const auto& r = u.island.rng.state();
    all.push_back({p, {r[0], r[1], r[2], r[3]}, u.island.next_birth, u.evaluations, members, seen});
  }
  const std::vector<std::uint8_t> bytes = nlohmann::json::to_cbor(all);
  return std::string(bytes.begin(), bytes.end());
}

std::vector<int> DecodeIslandUpdates(const std::string& bytes, int num_features, std::vector<IslandUpdate>* updates) {
  std::vector<int> filled;
  try {
    const nlohmann::json all = nlohmann::json::from_cbor(bytes);
    for (const auto& j : all) {
      const int p = j.at(0).get<int>();
      if (p < 0 || p >= static_cast<int>(updates->size())) throw srmpc::Error("island update: island index out of range");
      IslandUpdate& u = (*updates)[p];
      u = IslandUpdate();
      const auto r = j.at(1).get<std::vector<std::uint64_t>>();
      if (r.size() != 4) throw srmpc::Error("island update: bad rng state");
      u.island.rng.set_state({r[0], r[1], r[2], r[3]});
      u.island.next_birth = j.at(2).get<long long>();
      u.evaluations = j.at(3).get<long long>();
      for (const auto& m : j.at(4)) u.island.members.push_back(MemberFromRaw(m, num_features));
      for (const auto& m : j.at(5)) u.best_seen.push_back(MemberFromRaw(m, num_features));
      filled.push_back(p);
    }
  } catch (const nlohmann::json::exception& e) {
    throw srmpc::Error(std::string("island update: malformed: ") + e.what());
  }
  return filled;
}

// ---------------------------------------------------------------------------------------------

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
  if (s.run) j["run"] = {{"data_hash", s.run->data_hash}, {"options_hash", s.run->options_hash}};
  WriteJsonFile(path, j);
}

SearchState ReadCheckpoint(const std::string& path, SearchOptions* options) {
  const nlohmann::json j = ReadJsonFile(path);
  CheckSchema(j, kCheckpointSchema, 1, path);
  try {
    const SearchOptions stored = OptionsFromJson(j.at("options"), path + ": options");
    if (options) *options = stored;
    const auto& st = j.at("state");
    SearchState s;
    if (j.contains("run")) {  // absent in checkpoints written before fingerprints existed
      const auto& r = j.at("run");
      s.run = RunFingerprint{r.at("data_hash").get<std::string>(), r.at("options_hash").get<std::string>(),
                             ResultShapingOptions(stored)};
    }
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
