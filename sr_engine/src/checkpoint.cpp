// Checkpoints of the search state, the run fingerprints they carry, the JSON form of
// expressions, and the byte form of island updates shipped between processes.
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <type_traits>

#include "srmpc/common/error.h"
#include "srmpc/common/format.h"
#include "srmpc/common/json_io.h"
#include "srmpc/common/json_reader.h"
#include "srmpc/common/run_identity.h"
#include "srmpc/common/version.h"
#include "srmpc/sr_engine/search.h"

namespace srmpc::sr {

namespace {

nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

constexpr const char* kCheckpointSchema = "srmpc.sr_checkpoint";
// The largest state.elapsed_seconds a checkpoint may record: about 31 years of search.
constexpr double kMaxCheckpointElapsedSeconds = 1e9;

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

// A stored loss or cost; null ("not measured") reads as +inf, the search's worst value.
double CostOrInf(const JsonReader& j, const std::string& key) {
  const double v = j.NumberOrNull(key);
  return std::isnan(v) ? std::numeric_limits<double>::infinity() : v;
}

// Errors name the member by its path ("FILE: state.hall_of_fame[3].loss: ...").
Member MemberFromJson(const JsonReader& j) {
  j.RequireObject();
  Member m;
  m.expr = ExpressionFromJson(j.At("nodes").json(), j.At("constants").json(), -1, j.Where());
  m.loss = CostOrInf(j, "loss");
  m.cost = CostOrInf(j, "cost");
  m.complexity = j.Int("complexity", 0, std::numeric_limits<int>::max());
  m.birth = j.Integer("birth");
  if (const auto t = j.OptionalObject("template")) {
    for (const JsonReader& e : t->Array("subexpressions").Elements()) {
      m.parts.subs.push_back(
          ExpressionFromJson(e.At("nodes").json(), e.At("constants").json(), -1, e.Where()));
    }
    for (const JsonReader& v : t->Array("parameters").Elements()) {
      m.parts.params.push_back(v.json().is_null() ? std::numeric_limits<double>::quiet_NaN()
                                                  : v.AsNumber());
    }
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
    if (name == "const")
      node.op = Op::kConstant;
    else if (name == "var")
      node.op = Op::kVariable;
    else if (auto op = ParseOperator(name))
      node.op = *op;
    else
      throw srmpc::Error(w + ": unknown operator '" + name + "'");
    const int arity = n[1].get<int>(), length = n[2].get<int>();
    if (arity < 0 || arity > 2 || length < 1 || length > 65535) {
      throw srmpc::Error(w + ": arity or length out of range");
    }
    node.arity = static_cast<std::uint8_t>(arity);
    node.length = static_cast<std::uint16_t>(length);
    // Range-checked before the conversion: an index such as 2^32 must not wrap to feature 0.
    if (n[3].get<long long>() < std::numeric_limits<std::int32_t>::min() ||
        (n[3].is_number_unsigned() &&
         n[3].get<std::uint64_t>() >
             static_cast<std::uint64_t>(std::numeric_limits<std::int32_t>::max()))) {
      throw srmpc::Error(w + ": index " + n[3].dump() + " is out of range");
    }
    node.index = static_cast<std::int32_t>(n[3].get<long long>());
    e.nodes.push_back(node);
  }
  for (std::size_t i = 0; i < constants.size(); ++i) {
    // null is a NaN constant (nlohmann::json writes non-finite doubles as null).
    const JsonReader c(constants[i], where + ".constants[" + std::to_string(i) + "]");
    e.constants.push_back(c.json().is_null() ? std::numeric_limits<double>::quiet_NaN()
                                             : c.AsNumber());
  }
  std::string err;
  if (!IsWellFormed(e, num_features, &err)) throw srmpc::Error(where + ": " + err);
  return e;
}

// ---------------------------------------------------------------------------------------------
// Run fingerprints (srmpc::Fnv1a, srmpc/common/run_identity.h)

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
  for (const char* k : {"timeout_in_seconds", "max_evals", "early_stop_condition",
                        "early_stop_max_complexity", "guesses", "model_selection"}) {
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
// Island updates as bytes: a flat little-endian-native record (the ranks of one job run the same
// program on the same architecture), every double copied bit for bit — NaN payloads and
// infinities included, which the checkpoints' JSON numbers cannot carry. Written field by
// field, because a JSON or CBOR tree costs more than evolving the island (docs/mpi.md).

namespace {

constexpr std::uint32_t kUpdateMagic = 0x55495253;  // "SRIU"

class ByteWriter {
 public:
  template <typename T>
  void Put(T v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* b = reinterpret_cast<const char*>(&v);
    out_.append(b, sizeof v);
  }
  void Put(const Expression& e) {
    Put(static_cast<std::uint32_t>(e.nodes.size()));
    for (const Node& n : e.nodes) {
      Put(static_cast<std::uint8_t>(n.op));
      Put(n.arity);
      Put(n.length);
      Put(n.index);
    }
    Put(static_cast<std::uint32_t>(e.constants.size()));
    out_.append(reinterpret_cast<const char*>(e.constants.data()),
                e.constants.size() * sizeof(double));
  }
  void Put(const Member& m) {
    Put(m.expr);
    Put(m.loss);
    Put(m.cost);
    Put(static_cast<std::int32_t>(m.complexity));
    Put(static_cast<std::int64_t>(m.birth));
    Put(static_cast<std::uint32_t>(m.parts.subs.size()));
    for (const Expression& e : m.parts.subs) Put(e);
    Put(static_cast<std::uint32_t>(m.parts.params.size()));
    for (double v : m.parts.params) Put(v);
  }
  std::string& str() { return out_; }

 private:
  std::string out_;
};

class ByteReader {
 public:
  explicit ByteReader(const std::string& s) : s_(s) {}
  template <typename T>
  T Get() {
    if (s_.size() - at_ < sizeof(T)) throw srmpc::Error("island update: truncated");
    T v;
    std::memcpy(&v, s_.data() + at_, sizeof v);
    at_ += sizeof v;
    return v;
  }
  // A count of items of at least `item_bytes` each, checked against what is left.
  std::uint32_t Count(std::size_t item_bytes) {
    const auto n = Get<std::uint32_t>();
    if (static_cast<std::size_t>(n) * item_bytes > s_.size() - at_)
      throw srmpc::Error("island update: truncated");
    return n;
  }
  Expression GetExpression(int num_features) {
    Expression e;
    e.nodes.resize(Count(8));
    for (Node& n : e.nodes) {
      const auto op = Get<std::uint8_t>();
      if (op >= kNumOps) throw srmpc::Error("island update: operator code out of range");
      n.op = static_cast<Op>(op);
      n.arity = Get<std::uint8_t>();
      n.length = Get<std::uint16_t>();
      n.index = Get<std::int32_t>();
    }
    e.constants.resize(Count(sizeof(double)));
    for (double& c : e.constants) c = Get<double>();
    std::string err;
    if (!IsWellFormed(e, num_features, &err)) throw srmpc::Error("island update: " + err);
    return e;
  }
  Member GetMember(int num_features) {
    Member m;
    m.expr = GetExpression(num_features);
    m.loss = Get<double>();
    m.cost = Get<double>();
    m.complexity = Get<std::int32_t>();
    m.birth = Get<std::int64_t>();
    // Sub-expressions read template arguments, not the data's features: no feature bound.
    m.parts.subs.resize(Count(8));
    for (Expression& e : m.parts.subs) e = GetExpression(-1);
    m.parts.params.resize(Count(sizeof(double)));
    for (double& v : m.parts.params) v = Get<double>();
    return m;
  }
  bool done() const { return at_ == s_.size(); }

 private:
  const std::string& s_;
  std::size_t at_ = 0;
};

}  // namespace

std::string EncodeIslandUpdates(const std::vector<IslandUpdate>& updates,
                                const std::vector<int>& owned) {
  ByteWriter w;
  w.Put(kUpdateMagic);
  w.Put(static_cast<std::uint32_t>(owned.size()));
  for (int p : owned) {
    const IslandUpdate& u = updates.at(p);
    w.Put(static_cast<std::int32_t>(p));
    for (std::uint64_t r : u.island.rng.state()) w.Put(r);
    w.Put(static_cast<std::int64_t>(u.island.next_birth));
    w.Put(static_cast<std::int64_t>(u.evaluations));
    w.Put(static_cast<std::uint32_t>(u.island.members.size()));
    for (const Member& m : u.island.members) w.Put(m);
    w.Put(static_cast<std::uint32_t>(u.best_seen.size()));
    for (const Member& m : u.best_seen) w.Put(m);
  }
  return std::move(w.str());
}

std::vector<int> DecodeIslandUpdates(const std::string& bytes, int num_features,
                                     std::vector<IslandUpdate>* updates) {
  ByteReader r(bytes);
  if (r.Get<std::uint32_t>() != kUpdateMagic)
    throw srmpc::Error("island update: not an island update");
  std::vector<int> filled;
  const std::uint32_t count = r.Count(4);
  for (std::uint32_t k = 0; k < count; ++k) {
    const int p = r.Get<std::int32_t>();
    if (p < 0 || p >= static_cast<int>(updates->size()))
      throw srmpc::Error("island update: island index out of range");
    IslandUpdate& u = (*updates)[p];
    u = IslandUpdate();
    std::array<std::uint64_t, 4> state;
    for (std::uint64_t& v : state) v = r.Get<std::uint64_t>();
    u.island.rng.set_state(state);
    u.island.next_birth = r.Get<std::int64_t>();
    u.evaluations = r.Get<std::int64_t>();
    u.island.members.resize(r.Count(8));
    for (Member& m : u.island.members) m = r.GetMember(num_features);
    u.best_seen.resize(r.Count(8));
    for (Member& m : u.best_seen) m = r.GetMember(num_features);
    filled.push_back(p);
  }
  if (!r.done()) throw srmpc::Error("island update: trailing bytes");
  return filled;
}

// ---------------------------------------------------------------------------------------------

void WriteCheckpoint(const std::string& path, const SearchOptions& options, const SearchState& s) {
  nlohmann::json islands = nlohmann::json::array();
  for (const Island& isl : s.islands) {
    nlohmann::json members = nlohmann::json::array();
    for (const Member& m : isl.members) members.push_back(MemberToJson(m));
    const auto& r = isl.rng.state();
    islands.push_back(
        {{"rng", {r[0], r[1], r[2], r[3]}}, {"next_birth", isl.next_birth}, {"members", members}});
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
  return CheckpointFromJson(ReadJsonFile(path), path, options);
}

SearchState CheckpointFromJson(const nlohmann::json& j, const std::string& path,
                               SearchOptions* options) {
  CheckSchema(j, kCheckpointSchema, 1, path);
  try {
    const SearchOptions stored = OptionsFromJson(j.at("options"), path + ": options");
    if (options) *options = stored;
    const JsonReader in(j, path), state = in.Object("state");
    SearchState s;
    // "run" is absent in checkpoints written before fingerprints existed.
    if (const auto r = in.OptionalObject("run")) {
      s.run = RunFingerprint{r->String("data_hash"), r->String("options_hash"),
                             ResultShapingOptions(stored)};
    }
    s.iteration = state.Int("iteration", 0, std::numeric_limits<int>::max());
    s.evaluations = state.Integer("evaluations", 0, std::numeric_limits<std::int64_t>::max());
    // The time already spent counts against timeout_in_seconds on resume: a negative or absurd
    // value would give the continued run a wrong budget (docs/formats.md).
    s.elapsed_seconds = state.FiniteNumber("elapsed_seconds");
    if (!(s.elapsed_seconds >= 0 && s.elapsed_seconds <= kMaxCheckpointElapsedSeconds)) {
      state.Fail("elapsed_seconds", "must be in [0, " + FormatNumber(kMaxCheckpointElapsedSeconds) +
                                        "] s (got " + FormatNumber(s.elapsed_seconds) + ")");
    }
    s.frequencies = state.FiniteNumberArray("frequencies");
    const JsonReader hof = state.Array("hall_of_fame");
    if (hof.size() == 0) hof.Fail("must hold at least one slot");
    s.hall_of_fame = HallOfFame(static_cast<int>(hof.size()) - 1);
    for (std::size_t k = 0; k < hof.size(); ++k) {
      if (!hof[k].json().is_null()) s.hall_of_fame.mutable_slots()[k] = MemberFromJson(hof[k]);
    }
    for (const JsonReader& isl : state.Array("islands").Elements()) {
      Island island;
      const JsonReader rng = isl.Array("rng");
      if (rng.size() != 4) rng.Fail("must hold the 4 words of the generator's state");
      island.rng.set_state(
          {rng[0].AsUnsigned(), rng[1].AsUnsigned(), rng[2].AsUnsigned(), rng[3].AsUnsigned()});
      island.next_birth = isl.Integer("next_birth", 0, std::numeric_limits<std::int64_t>::max());
      for (const JsonReader& m : isl.Array("members").Elements()) {
        island.members.push_back(MemberFromJson(m));
      }
      s.islands.push_back(std::move(island));
    }
    return s;
  } catch (const nlohmann::json::exception& e) {
    throw srmpc::Error(path + ": malformed checkpoint: " + e.what());
  }
}

}  // namespace srmpc::sr
