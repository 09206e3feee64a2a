// The evolutionary search (PySR / SymbolicRegression.jl style).
//
// `populations` islands evolve independently with regularized evolution: each step picks a
// parent by tournament (adaptive-parsimony adjusted cost), mutates it (or crosses two parents)
// and replaces the oldest member. After `ncycles_per_iteration` cycles each island simplifies
// its members and fits constants of a random 14 % with Levenberg-Marquardt. Then, at one
// synchronisation point per iteration, the hall of fame (best expression per complexity) and
// the complexity frequencies are updated, and members migrate between islands and from the
// hall of fame.
//
// Determinism: island p draws from its own random stream Rng(seed, p); islands read only state
// frozen at the last synchronisation point, and everything shared is merged in island order.
// The result therefore depends on the seed but not on the thread count or scheduling — unless
// the run stops on `timeout_in_seconds` (wall-clock) before `niterations`.
#pragma once

#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "srmpc/common/random.h"
#include "srmpc/sr_engine/dataset.h"
#include "srmpc/sr_engine/expression.h"
#include "srmpc/sr_engine/options.h"
#include "srmpc/sr_engine/template.h"

namespace srmpc::sr {

struct Member {
  Expression expr;      // the plain expression (a templated member: its expansion)
  TemplateParts parts;  // a templated member's sub-expressions and parameters, else empty
  double loss = 0;      // mean squared error on the training data (or batch)
  double cost = 0;      // loss / baseline + parsimony * complexity (selection objective)
  int complexity = 0;
  long long birth = 0;  // per-island counter; the oldest member is replaced
};

// Best member per complexity. Consider() keeps a member if it is strictly better than the
// incumbent of its complexity.
class HallOfFame {
 public:
  explicit HallOfFame(int maxsize = 30) : slots_(maxsize + 1) {}
  bool Consider(const Member& m);
  // Members whose loss is strictly lower than that of every simpler member, by complexity.
  std::vector<Member> ParetoFront() const;
  const std::vector<std::optional<Member>>& slots() const { return slots_; }
  std::vector<std::optional<Member>>& mutable_slots() { return slots_; }

 private:
  std::vector<std::optional<Member>> slots_;
};

struct Island {
  std::vector<Member> members;
  Rng rng;
  long long next_birth = 0;
};

// What a run was started with, recorded in its checkpoints so that a resume with other data or
// other options is refused (docs/sr_engine.md, "Checkpoints").
struct RunFingerprint {
  std::string data_hash;     // DataFingerprint of the training data (16 hex digits)
  std::string options_hash;  // OptionsFingerprint of the options (16 hex digits)
  nlohmann::json options;    // ResultShapingOptions of those options, to name what differs
};

// FNV-1a 64 of the training data: feature and target names, shape, and the exact bits of every
// value. Two data sets hash alike only if they hold the same numbers under the same names.
std::string DataFingerprint(const Dataset& train);
// The options that shape the search and its front: ToJson(options) without the stop criteria
// (niterations, timeout_in_seconds, max_evals, early_stop_condition, early_stop_max_complexity),
// the guesses (used only at the start of a run) and model_selection (a reading rule). niterations
// stays in when warmup_maxsize_by > 0, because then it sets how fast maxsize grows.
nlohmann::json ResultShapingOptions(const SearchOptions& options);
std::string OptionsFingerprint(const SearchOptions& options);
RunFingerprint MakeRunFingerprint(const Dataset& train, const SearchOptions& options);

// Everything needed to continue a run (checkpoints).
struct SearchState {
  int iteration = 0;  // completed iterations
  long long evaluations = 0;
  double elapsed_seconds = 0;  // wall time of all previous sessions
  std::vector<Island> islands;
  HallOfFame hall_of_fame;
  std::vector<double> frequencies;  // complexity histogram (adaptive parsimony), index = complexity
  std::optional<RunFingerprint> run;  // absent in checkpoints written before fingerprints existed
};

enum class SearchStatus {
  kNotRun,
  kCompleted,    // niterations done
  kTimeout,      // timeout_in_seconds reached
  kMaxEvals,     // max_evals reached
  kEarlyStop,    // early_stop_condition met
  kInterrupted,  // RunControl::stop was set
};
const char* ToString(SearchStatus s);

struct SearchSummary {
  SearchStatus status = SearchStatus::kNotRun;
  std::string message = "RunSearch was not called.";
  int iterations = 0;                 // completed iterations (including resumed ones)
  long long evaluations = 0;          // expression evaluations (search + constant fitting)
  double seconds = 0;                 // wall time of this session
  double evaluations_per_second = 0;  // this session
  double baseline_loss = 0;           // loss of the best constant (the mean of y)
  bool resumed = false;

  // The front comes from completed iterations (every status but kNotRun: a time-out, an early
  // stop or an interruption still returns the front found so far).
  bool IsSolutionUsable() const { return status != SearchStatus::kNotRun; }
  // One line for logs: status, message and the main counts.
  std::string BriefReport() const;
};

struct ProgressInfo {
  int iteration = 0;
  int niterations = 0;
  long long evaluations = 0;
  double seconds = 0;  // this session
  double evaluations_per_second = 0;
  std::vector<Member> front;
  const std::vector<std::string>* feature_names = nullptr;
  bool final = false;
};

// What the owner of one island contributes at a synchronisation point.
struct IslandUpdate {
  Island island;                  // the island after this iteration's evolution
  long long evaluations = 0;      // evaluations spent on it this iteration
  std::vector<Member> best_seen;  // its hall-of-fame candidates of this iteration
};

// Spreads the islands of one search over several processes (docs/mpi.md). The process of rank r
// evolves the islands p with p % size() == r. At every synchronisation point the search hands
// its own islands' updates to Exchange and merges, in island order, every update it gets back.
//
// synchronous() == true (sync mode): Exchange returns every island's update on every process,
// so that all of them merge the same state and the result does not depend on size().
// synchronous() == false (async mode): Exchange returns the own updates and whatever other
// processes have sent since the last call, without waiting; an island last heard of earlier
// keeps its last copy here (a migration source), and only the owner changes an island.
// Finish, called once after the last iteration, waits until every process has finished and
// hands over the updates still under way, so that rank 0 ends with all of them.
//
// The search calls the methods from the thread that called RunSearch, in the same order on
// every process (sync mode), or as each process's own iterations go (async mode).
class IslandExchange {
 public:
  virtual ~IslandExchange() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  virtual bool synchronous() const = 0;
  // `updates` has one entry per island, `fresh` one flag per island (all false on entry); on
  // entry the entries this process owns are filled. On return fresh[p] marks each entry that
  // holds an update (the own ones always); the others are empty.
  virtual void Exchange(std::vector<IslandUpdate>* updates, std::vector<char>* fresh) = 0;
  virtual void Finish(std::vector<IslandUpdate>* updates, std::vector<char>* fresh) = 0;
  // The stop requests and time-outs (bit flags) of this process joined with those of the
  // others: all of them (a collective) in sync mode, those received so far in async mode.
  virtual unsigned AnyOf(unsigned flags) = 0;
};

struct RunControl {
  int threads = 0;                          // 0 = all hardware threads
  std::string checkpoint_path;              // empty = no checkpoints
  double checkpoint_interval_seconds = 60;  // at the first synchronisation point after this
  const SearchState* resume = nullptr;      // continue from this state
  std::function<void(const ProgressInfo&)> progress;  // called at synchronisation points
  double progress_interval_seconds = 1.0;
  // Set to end the run soon: the islands stop within one evolution cycle or constant fit, and
  // the final refit and pruning of an interrupted run get at most kStopGraceSeconds.
  const std::atomic<bool>* stop = nullptr;
  IslandExchange* exchange = nullptr;  // null: all islands in this process
};

// Wall time the final refit and pruning of an interrupted run may take (RunControl::stop).
inline constexpr double kStopGraceSeconds = 0.25;
// The largest state (expression nodes over all members of all islands) an interrupted run still
// saves in its final checkpoint. Writing one takes about 5 us per node (measured: 6000 members of
// maxsize 20, 14 MB, 0.5 s; 300 000 members, 10 s), so a larger state would break the promise
// that a stop ends the run within a second. A larger interrupted run keeps its last periodic
// checkpoint, and says so in its message.
inline constexpr std::size_t kMaxCheckpointNodesOnStop = 30000;

struct SearchResult {
  // Pareto front by complexity (after the final constant refit and pruning; with an exchange,
  // on rank 0 only — the other ranks return the hall of fame's front as it is)
  std::vector<Member> front;
  SearchSummary summary;
  SearchState state;  // final state (for a later resume)
};

// Runs the search. Throws srmpc::Error for invalid options, an empty dataset, or a resume
// state that does not match the options.
SearchResult RunSearch(const Dataset& train, const SearchOptions& options,
                       const RunControl& control = {});

// Checkpoint files: {"schema": "srmpc.sr_checkpoint", "schema_version": 1, "options", "run",
// "state"} (docs/formats.md); "run" is missing in checkpoints of earlier versions.
void WriteCheckpoint(const std::string& path, const SearchOptions& options, const SearchState& s);
// SearchState::run (when set) is written as "run": {"data_hash", "options_hash"}.
// Returns the options stored in the checkpoint in *options (if not null).
// Every field is checked for its type and range (docs/formats.md, "SR checkpoint"), among them
// state.elapsed_seconds in [0, 1e9] s and non-negative counts; errors name the file and field.
SearchState ReadCheckpoint(const std::string& path, SearchOptions* options);
// The same on a document already parsed; `source` names it in messages.
SearchState CheckpointFromJson(const nlohmann::json& j, const std::string& source,
                               SearchOptions* options);

// A byte string holding updates[p] for the islands p in `owned` (all values bit-exact, NaN and
// infinities included; native byte order, for processes of one program on one architecture),
// and its inverse, which fills the entries it names and throws srmpc::Error for bytes that are
// not such a string. Used to ship IslandUpdates between processes; `num_features` checks the
// expressions on decoding.
std::string EncodeIslandUpdates(const std::vector<IslandUpdate>& updates,
                                const std::vector<int>& owned);
// Returns the islands it filled, in the order of the bytes.
std::vector<int> DecodeIslandUpdates(const std::string& bytes, int num_features,
                                     std::vector<IslandUpdate>* updates);

// Expression (de)serialisation used by checkpoints and the Pareto JSON: nodes as
// [op, arity, length, index] arrays, constants with non-finite values as null.
nlohmann::json ExpressionToJson(const Expression& e);
Expression ExpressionFromJson(const nlohmann::json& nodes, const nlohmann::json& constants,
                              int num_features, const std::string& where);

}  // namespace srmpc::sr
