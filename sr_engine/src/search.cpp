#include "srmpc/sr_engine/search.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <set>

#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include "mutation.h"
#include "prune.h"
#include "srmpc/common/error.h"
#include "srmpc/common/parallel.h"
#include "srmpc/common/summary.h"
#include "srmpc/sr_engine/constant_fitter.h"
#include "srmpc/sr_engine/free_run.h"
#include "srmpc/sr_engine/interpreter.h"
#include "srmpc/sr_engine/pareto.h"
#include "srmpc/sr_engine/parser.h"
#include "srmpc/sr_engine/simplify.h"
#include "srmpc/sr_engine/template.h"

namespace srmpc::sr {

using Clock = std::chrono::steady_clock;
constexpr double kInf = std::numeric_limits<double>::infinity();

std::string SearchSummary::BriefReport() const {
  return BriefReportLine(ToString(status), message,
                         {{"iterations", double(iterations)},
                          {"evaluations", double(evaluations)},
                          {"seconds", seconds}});
}

const char* ToString(SearchStatus s) {
  switch (s) {
    case SearchStatus::kNotRun:
      return "not_run";
    case SearchStatus::kCompleted:
      return "completed";
    case SearchStatus::kTimeout:
      return "timeout";
    case SearchStatus::kMaxEvals:
      return "max_evals";
    case SearchStatus::kEarlyStop:
      return "early_stop";
    case SearchStatus::kInterrupted:
      return "interrupted";
  }
  return "unknown";
}

// ---------------------------------------------------------------------------------------------
// Hall of fame

bool HallOfFame::Consider(const Member& m) {
  if (m.complexity < 1 || m.complexity >= static_cast<int>(slots_.size())) return false;
  if (!std::isfinite(m.loss)) return false;
  auto& slot = slots_[m.complexity];
  if (slot && !(m.loss < slot->loss)) return false;
  slot = m;
  return true;
}

std::vector<Member> HallOfFame::ParetoFront() const {
  std::vector<Member> out;
  double best = kInf;
  for (const auto& slot : slots_) {
    if (slot && slot->loss < best) {
      out.push_back(*slot);
      best = slot->loss;
    }
  }
  return out;
}

namespace {

// ---------------------------------------------------------------------------------------------
// Context shared (read-only) by the islands during an iteration.

struct Context {
  const SearchOptions& o;
  internal::Grammar grammar;
  DataView x;
  const double* y;
  DataView fit_x;  // rows used by per-member constant fits (subsampled when large)
  const double* fit_y;
  double baseline_norm = 1;
  std::vector<double> freq;  // normalized complexity frequencies (snapshot), index = complexity
  int curmaxsize = 30;
  ConstantFitOptions fit_options;
  Clock::time_point deadline;
  bool has_deadline = false;
  const std::atomic<bool>* user_stop = nullptr;
  mutable std::atomic<bool> timed_out{false};

  // Islands p >= populations - ArithmeticIslands() draw new operators from the binary ones only.
  internal::Grammar arithmetic_grammar;

  Context(const SearchOptions& opts, int nf)
      : o(opts), grammar(opts, nf), arithmetic_grammar(WithoutUnary(opts), nf) {}
  static SearchOptions WithoutUnary(SearchOptions opts) {
    opts.unary_operators.clear();
    return opts;
  }
  const internal::Grammar& IslandGrammar(int p) const {
    return p >= o.populations - o.ArithmeticIslands() ? arithmetic_grammar : grammar;
  }

  // Template expressions (template.h): the template and one grammar per sub-expression, over
  // its formal arguments (and the binary-only variants of the arithmetic islands).
  const TemplateSpec* tmpl = nullptr;
  std::vector<internal::Grammar> sub_grammars, sub_arithmetic_grammars;
  // loss_horizon > 1: free-run loss (free_run.h) with these feedback features.
  int horizon = 1;
  std::vector<int> lags;
  const std::vector<internal::Grammar>& IslandSubGrammars(int p) const {
    return p >= o.populations - o.ArithmeticIslands() ? sub_arithmetic_grammars : sub_grammars;
  }

  bool ShouldStop() const {
    if (user_stop && user_stop->load(std::memory_order_relaxed)) return true;
    if (timed_out.load(std::memory_order_relaxed)) return true;
    if (has_deadline && Clock::now() >= deadline) {
      timed_out.store(true);
      return true;
    }
    return false;
  }
  double Freq(int c) const { return c >= 0 && c < static_cast<int>(freq.size()) ? freq[c] : 0.0; }
  // exp(adaptive_parsimony_scaling * freq[c]), tabulated once per iteration.
  std::vector<double> parsimony_factor;
  double Factor(int c) const {
    return c >= 0 && c < static_cast<int>(parsimony_factor.size()) ? parsimony_factor[c] : 1.0;
  }
};

// Per-island scratch state.
struct Worker {
  const internal::Grammar* grammar = nullptr;  // the island's grammar (Context::IslandGrammar)
  const std::vector<internal::Grammar>* sub_grammars = nullptr;  // templates: IslandSubGrammars
  BatchScratch<double> scratch;
  std::vector<double> pred;
  std::vector<double> batch_x, batch_y;
  long long evaluations = 0;
  HallOfFame best_seen{-1};  // sized at each iteration (FreezeSharedState); none before
  std::vector<int> tournament_idx;
  std::vector<std::pair<double, int>> tournament_pool;
  FreeRunScratch free_run;  // loss_horizon > 1
  std::vector<std::int64_t> starts;
};

// The loss on all training rows (one-step MSE, or the free-run MSE when loss_horizon > 1).
double FullLoss(const Context& c, Worker& w, const Expression& e) {
  if (c.horizon > 1) return FreeRunMse(e, c.x, c.y, c.lags, c.horizon, nullptr, 0, &w.free_run);
  return MeanSquaredError(e, c.x, c.y, &w.scratch, &w.pred);
}

// loss_horizon > 1: free runs from every row, or (batching) from batch_size random rows.
double FreeRunLoss(const Context& c, Worker& w, Island& isl, const Expression& e, bool full) {
  const std::int64_t nstarts = c.x.rows - c.horizon + 1;
  if (!c.o.batching || full || nstarts <= c.o.batch_size) return FullLoss(c, w, e);
  w.starts.resize(c.o.batch_size);
  for (std::int64_t& r : w.starts) {
    r = std::min<std::int64_t>(
        nstarts - 1, static_cast<std::int64_t>(isl.rng.Uniform() * static_cast<double>(nstarts)));
  }
  return FreeRunMse(e, c.x, c.y, c.lags, c.horizon, w.starts.data(), c.o.batch_size, &w.free_run);
}

double Loss(const Context& c, Worker& w, Island& isl, const Expression& e, bool full) {
  ++w.evaluations;
  if (c.horizon > 1) return FreeRunLoss(c, w, isl, e, full);
  if (!c.o.batching || full || c.x.rows <= c.o.batch_size) {
    return MeanSquaredError(e, c.x, c.y, &w.scratch, &w.pred);
  }
  const int b = c.o.batch_size;
  w.batch_x.resize(static_cast<std::size_t>(b) * c.x.features);
  w.batch_y.resize(b);
  for (int i = 0; i < b; ++i) {
    const std::int64_t r =
        static_cast<std::int64_t>(isl.rng.Uniform() * static_cast<double>(c.x.rows));
    for (int f = 0; f < c.x.features; ++f) w.batch_x[f * b + i] = c.x.column(f)[r];
    w.batch_y[i] = c.y[r];
  }
  const DataView v{w.batch_x.data(), b, c.x.features, b};
  return MeanSquaredError(e, v, w.batch_y.data(), &w.scratch, &w.pred);
}

double Cost(const Context& c, double loss, int complexity) {
  return loss / c.baseline_norm + c.o.parsimony * complexity;
}

// `complexity` < 0: computed here (callers that validated the expression pass it along).
Member MakeMember(const Context& c, Worker& w, Island& isl, Expression e, bool full = false,
                  int complexity = -1) {
  Member m;
  m.complexity = complexity >= 0 ? complexity : Complexity(e, c.grammar.weights);
  m.loss = Loss(c, w, isl, e, full);
  m.cost = Cost(c, m.loss, m.complexity);
  m.expr = std::move(e);
  m.birth = isl.next_birth++;
  return m;
}

// A templated member from its parts: expansion, complexity (the sum of the sub-expressions'),
// loss of the expansion.
Member MakeTemplateMember(const Context& c, Worker& w, Island& isl, TemplateParts parts,
                          bool full = false, int complexity = -1) {
  Member m;
  m.complexity = complexity >= 0 ? complexity : TemplateComplexity(parts, c.grammar.weights);
  m.expr = ExpandTemplate(*c.tmpl, parts);
  m.parts = std::move(parts);
  m.loss = Loss(c, w, isl, m.expr, full);
  m.cost = Cost(c, m.loss, m.complexity);
  m.birth = isl.next_birth++;
  return m;
}

double Adjusted(const Context& c, const Member& m) {
  if (!c.o.use_frequency_in_tournament) return m.cost;
  return m.cost * c.Factor(m.complexity);
}

int Tournament(const Context& c, Worker& w, Island& isl) {
  const int n = static_cast<int>(isl.members.size());
  const int k = std::min(c.o.tournament_selection_n, n);
  // A partial Fisher-Yates shuffle of a persistent permutation: the first k entries are a
  // uniform sample without replacement, and the array stays a permutation for the next call.
  auto& idx = w.tournament_idx;
  if (static_cast<int>(idx.size()) != n) {
    idx.resize(n);
    std::iota(idx.begin(), idx.end(), 0);
  }
  for (int i = 0; i < k; ++i) std::swap(idx[i], idx[i + isl.rng.Int(n - i)]);
  auto& pool = w.tournament_pool;
  pool.resize(k);
  for (int i = 0; i < k; ++i) {
    double a = Adjusted(c, isl.members[idx[i]]);
    if (std::isnan(a)) a = kInf;
    pool[i] = {a, idx[i]};
  }
  // The winner is the rank-th best of the sample, rank ~ Geometric(p) truncated at k - 1
  // (PySR's rule). Drawing the rank first (the same random numbers as walking a sorted pool)
  // needs only a minimum scan for rank 0, which is 98 % of the calls with p = 0.982, instead
  // of sorting the pool every time. Ties are broken by index, as a sort of the pairs would.
  int rank = k - 1;
  for (int i = 0; i < k - 1; ++i) {
    if (isl.rng.Uniform() < c.o.tournament_selection_p) {
      rank = i;
      break;
    }
  }
  if (rank == 0) return std::min_element(pool.begin(), pool.end())->second;
  std::nth_element(pool.begin(), pool.begin() + rank, pool.end());
  return pool[rank].second;
}

int Oldest(const Island& isl, int exclude = -1) {
  int best = -1;
  for (int i = 0; i < static_cast<int>(isl.members.size()); ++i) {
    if (i == exclude) continue;
    if (best < 0 || isl.members[i].birth < isl.members[best].birth) best = i;
  }
  return best;
}

void Seen(Worker& w, const Member& m) { w.best_seen.Consider(m); }

bool Accept(const Context& c, Worker& w, Island& isl, const Member& parent, double temperature,
            Member m, Member* baby);

// One mutation step (PySR's next_generation). Returns false when the step produced nothing.
bool NextGeneration(const Context& c, Worker& w, Island& isl, const Member& parent,
                    double temperature, Member* baby) {
  using internal::MutationKind;
  const auto kind = internal::SampleMutation(c.o.mutation_weights, parent.expr, parent.complexity,
                                             c.curmaxsize, *w.grammar, isl.rng);
  Expression e;
  bool ok = false;
  int cx = -1;
  switch (kind) {
    case MutationKind::kDoNothing:
      *baby = parent;
      baby->birth = isl.next_birth++;
      return true;
    case MutationKind::kSimplify:
      e = Simplify(parent.expr);
      ok = w.grammar->Valid(e, c.curmaxsize);
      break;
    case MutationKind::kOptimize: {
      e = parent.expr;
      const FitSummary s = FitConstants(c.fit_x, c.fit_y, c.fit_options, &isl.rng, &e);
      w.evaluations += s.evaluations;
      ok = true;
      break;
    }
    default:
      for (int attempt = 0; attempt < 10 && !ok; ++attempt) {
        ok = internal::Mutate(kind, parent.expr, *w.grammar, c.o, temperature, c.curmaxsize,
                              isl.rng, &e) &&
             w.grammar->Valid(e, c.curmaxsize, &cx);
      }
      break;
  }
  if (!ok) {
    if (c.o.skip_mutation_failures) return false;
    *baby = parent;
    baby->birth = isl.next_birth++;
    return true;
  }
  return Accept(c, w, isl, parent, temperature, MakeMember(c, w, isl, std::move(e), false, cx),
                baby);
}

// The acceptance rule of a mutated child (annealing and the frequency ratio).
bool Accept(const Context& c, Worker& w, Island& isl, const Member& parent, double temperature,
            Member m, Member* baby) {
  if (!c.o.batching) Seen(w, m);
  double accept = 1.0;
  if (c.o.annealing) {
    const double delta = m.cost - parent.cost;
    accept *= std::exp(-delta / (temperature * c.o.alpha));
  }
  if (c.o.use_frequency) {
    const double old_f = c.Freq(parent.complexity), new_f = c.Freq(m.complexity);
    if (new_f > 0) accept *= old_f / new_f;
  }
  if (accept < isl.rng.Uniform()) return false;  // rejected (PySR skips such steps)
  *baby = std::move(m);
  return true;
}

// The mutation step of a templated member: one sub-expression, chosen at random, is mutated
// with its own grammar and the room maxsize leaves beside the others; simplify acts on all of
// them and optimize fits the constants of all sub-expressions and the parameters together.
bool NextGenerationTemplate(const Context& c, Worker& w, Island& isl, const Member& parent,
                            double temperature, Member* baby) {
  using internal::MutationKind;
  const int nsub = static_cast<int>(parent.parts.subs.size());
  const int k = isl.rng.Int(nsub);
  const internal::Grammar& g = (*w.sub_grammars)[k];
  const Expression& sub = parent.parts.subs[k];
  const int ck = Complexity(sub, g.weights);
  const int room = c.curmaxsize - (parent.complexity - ck);
  const auto kind =
      internal::SampleMutation(c.o.mutation_weights, sub, ck, std::max(1, room), g, isl.rng);
  TemplateParts parts;
  bool ok = false;
  int cx = -1;
  switch (kind) {
    case MutationKind::kDoNothing:
      *baby = parent;
      baby->birth = isl.next_birth++;
      return true;
    case MutationKind::kSimplify:
      parts = parent.parts;
      for (Expression& e : parts.subs) e = Simplify(e);
      ok = internal::ValidTemplate(*w.sub_grammars, parts, c.curmaxsize, &cx);
      break;
    case MutationKind::kOptimize: {
      parts = parent.parts;
      const FitSummary s =
          FitTemplateConstants(*c.tmpl, c.fit_x, c.fit_y, c.fit_options, &isl.rng, &parts);
      w.evaluations += s.evaluations;
      cx = parent.complexity;
      ok = true;
      break;
    }
    default:
      for (int attempt = 0; attempt < 10 && !ok; ++attempt) {
        Expression e;
        int ce = 0;
        ok = room >= 1 && internal::Mutate(kind, sub, g, c.o, temperature, room, isl.rng, &e) &&
             g.Valid(e, room, &ce);
        if (ok) {
          parts = parent.parts;
          parts.subs[k] = std::move(e);
          cx = parent.complexity - ck + ce;
        }
      }
      break;
  }
  if (!ok) {
    if (c.o.skip_mutation_failures) return false;
    *baby = parent;
    baby->birth = isl.next_birth++;
    return true;
  }
  return Accept(c, w, isl, parent, temperature,
                MakeTemplateMember(c, w, isl, std::move(parts), false, cx), baby);
}

// Crossover of two templated members: the same sub-expression of both is crossed.
bool CrossoverTemplate(const Context& c, Worker& w, Island& isl, const Member& a, const Member& b,
                       Member* ma, Member* mb) {
  const int k = isl.rng.Int(static_cast<int>(a.parts.subs.size()));
  TemplateParts pa = a.parts, pb = b.parts;
  bool ok = false;
  int ca = -1, cb = -1;
  for (int attempt = 0; attempt < 10 && !ok; ++attempt) {
    internal::Crossover(a.parts.subs[k], b.parts.subs[k], isl.rng, &pa.subs[k], &pb.subs[k]);
    ok = internal::ValidTemplate(*w.sub_grammars, pa, c.curmaxsize, &ca) &&
         internal::ValidTemplate(*w.sub_grammars, pb, c.curmaxsize, &cb);
  }
  if (!ok) return false;
  *ma = MakeTemplateMember(c, w, isl, std::move(pa), false, ca);
  *mb = MakeTemplateMember(c, w, isl, std::move(pb), false, cb);
  return true;
}

// Crossover of two plain members: up to 10 attempts at a pair of children that both fit the
// grammar and the current maxsize.
bool CrossoverPlain(const Context& c, Worker& w, Island& isl, const Member& a, const Member& b,
                    Member* ma, Member* mb) {
  Expression ea, eb;
  bool ok = false;
  int ca = -1, cb = -1;
  for (int attempt = 0; attempt < 10 && !ok; ++attempt) {
    internal::Crossover(a.expr, b.expr, isl.rng, &ea, &eb);
    ok = w.grammar->Valid(ea, c.curmaxsize, &ca) && w.grammar->Valid(eb, c.curmaxsize, &cb);
  }
  if (!ok) return false;
  *ma = MakeMember(c, w, isl, std::move(ea), false, ca);
  *mb = MakeMember(c, w, isl, std::move(eb), false, cb);
  return true;
}

// One mutation step: a tournament winner's child replaces the oldest member.
void MutationStep(const Context& c, Worker& w, Island& isl, double temperature) {
  const int pi = Tournament(c, w, isl);
  const Member& parent = isl.members[pi];
  Member baby;
  const bool made = c.tmpl ? NextGenerationTemplate(c, w, isl, parent, temperature, &baby)
                           : NextGeneration(c, w, isl, parent, temperature, &baby);
  if (made) isl.members[Oldest(isl)] = std::move(baby);
}

// One crossover step: the children of two tournament winners replace the two oldest members.
void CrossoverStep(const Context& c, Worker& w, Island& isl) {
  const int a = Tournament(c, w, isl);
  const int b = Tournament(c, w, isl);
  Member ma, mb;
  const bool made = c.tmpl ? CrossoverTemplate(c, w, isl, isl.members[a], isl.members[b], &ma, &mb)
                           : CrossoverPlain(c, w, isl, isl.members[a], isl.members[b], &ma, &mb);
  if (!made) return;
  if (!c.o.batching) {
    Seen(w, ma);
    Seen(w, mb);
  }
  const int o1 = Oldest(isl);
  isl.members[o1] = std::move(ma);
  const int o2 = Oldest(isl, o1);
  isl.members[o2] = std::move(mb);
}

// ncycles_per_iteration cycles of regularized evolution on one island.
void EvolveIsland(const Context& c, Worker& w, Island& isl) {
  const int ncycles = c.o.ncycles_per_iteration;
  const int n = static_cast<int>(isl.members.size());
  const int steps = (n + c.o.tournament_selection_n - 1) / c.o.tournament_selection_n;
  for (int cycle = 0; cycle < ncycles; ++cycle) {
    if (c.ShouldStop()) return;
    const double temperature =
        c.o.annealing ? std::max(0.0, 1.0 - static_cast<double>(cycle) / std::max(1, ncycles - 1))
                      : 1.0;
    const double t = std::max(temperature, 1e-12);
    for (int s = 0; s < steps; ++s) {
      if (isl.rng.Uniform() >= c.o.crossover_probability) {
        MutationStep(c, w, isl, t);
      } else {
        CrossoverStep(c, w, isl);
      }
    }
  }
}

// PySR's optimize_and_simplify_population, plus full-data losses when batching.
void OptimizeAndSimplifyTemplate(const Context& c, Worker& w, Island& isl) {
  for (Member& m : isl.members) {
    if (c.ShouldStop()) return;  // the iteration is cut short and does not count
    bool changed = false;
    if (c.o.should_simplify) {
      TemplateParts s = m.parts;
      for (Expression& e : s.subs) e = Simplify(e);
      if (!(s == m.parts) &&
          internal::ValidTemplate(*w.sub_grammars, s, std::max(c.curmaxsize, m.complexity))) {
        m.parts = std::move(s);
        changed = true;
      }
    }
    if (c.o.should_optimize_constants && isl.rng.Uniform() < c.o.optimize_probability &&
        NumFreeConstants(m.parts) > 0) {
      const FitSummary s =
          FitTemplateConstants(*c.tmpl, c.fit_x, c.fit_y, c.fit_options, &isl.rng, &m.parts);
      w.evaluations += s.evaluations;
      changed |= s.status == FitStatus::kImproved;
    }
    if (changed || c.o.batching) {
      m.complexity = TemplateComplexity(m.parts, c.grammar.weights);
      m.expr = ExpandTemplate(*c.tmpl, m.parts);
      m.loss = Loss(c, w, isl, m.expr, /*full=*/true);
      m.cost = Cost(c, m.loss, m.complexity);
    }
    Seen(w, m);
  }
}

void OptimizeAndSimplify(const Context& c, Worker& w, Island& isl) {
  if (c.tmpl) {
    OptimizeAndSimplifyTemplate(c, w, isl);
    return;
  }
  for (Member& m : isl.members) {
    if (c.ShouldStop()) return;  // the iteration is cut short and does not count
    bool changed = false;
    if (c.o.should_simplify) {
      Expression s = Simplify(m.expr);
      if (!(s == m.expr) && w.grammar->Valid(s, std::max(c.curmaxsize, m.complexity))) {
        m.expr = std::move(s);
        changed = true;
      }
    }
    if (c.o.should_optimize_constants && isl.rng.Uniform() < c.o.optimize_probability &&
        !m.expr.constants.empty()) {
      const FitSummary s = FitConstants(c.fit_x, c.fit_y, c.fit_options, &isl.rng, &m.expr);
      w.evaluations += s.evaluations;
      changed |= s.status == FitStatus::kImproved;
    }
    if (changed || c.o.batching) {
      m.complexity = Complexity(m.expr, c.grammar.weights);
      m.loss = Loss(c, w, isl, m.expr, /*full=*/true);
      m.cost = Cost(c, m.loss, m.complexity);
    }
    Seen(w, m);
  }
}

// Replaces members with probability `fraction` each by copies of random `donors`.
void Migrate(const std::vector<Member>& donors, double fraction, Island& isl) {
  if (donors.empty() || fraction <= 0) return;
  for (Member& m : isl.members) {
    if (isl.rng.Uniform() < fraction) {
      m = donors[isl.rng.Int(static_cast<int>(donors.size()))];
      m.birth = isl.next_birth++;
    }
  }
}

std::vector<Member> BestOf(const Island& isl, int topn) {
  std::vector<int> idx(isl.members.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::stable_sort(idx.begin(), idx.end(), [&](int a, int b) {
    const double ca = std::isnan(isl.members[a].cost) ? kInf : isl.members[a].cost;
    const double cb = std::isnan(isl.members[b].cost) ? kInf : isl.members[b].cost;
    return ca < cb;
  });
  std::vector<Member> out;
  for (int i = 0; i < std::min<int>(topn, static_cast<int>(idx.size())); ++i) {
    if (std::isfinite(isl.members[idx[i]].loss)) out.push_back(isl.members[idx[i]]);
  }
  return out;
}

void NormalizeFrequencies(const std::vector<double>& raw, std::vector<double>* out) {
  double total = 0;
  for (std::size_t i = 1; i < raw.size(); ++i) total += raw[i];
  out->assign(raw.size(), 0.0);
  for (std::size_t i = 1; i < raw.size(); ++i) (*out)[i] = total > 0 ? raw[i] / total : 0.0;
}

constexpr double kFrequencyWindow = 100000.0;  // PySR's RunningSearchStatistics window
// Random streams of the front pruning (one per front member), apart from the islands' 0..P-1.
constexpr std::uint64_t kPruneStreamBase = 1u << 20;

// ---------------------------------------------------------------------------------------------
// One call of RunSearch, in named parts: PrepareRun (context, constant-fit rows, baseline),
// InitializeState or ResumeState (then the guesses), IterateSearch (the synchronisation rounds)
// and Finalize (final refit, pruning and snapping of the front, summary).

struct Run {
  Run(const Dataset& d, const SearchOptions& opts, const RunControl& rc)
      : train(d), o(opts), control(rc), ctx(opts, d.features()) {}
  const Dataset& train;
  const SearchOptions& o;
  const RunControl& control;
  const Clock::time_point t0 = Clock::now();
  Context ctx;
  std::optional<TemplateSpec> spec;
  std::vector<double> fit_x, fit_y;  // the subsampled rows of per-member constant fits
  double baseline = 0;               // loss of the best constant predictor (the mean of y)
  SearchResult result;
  long long evals_at_start = 0;
  Clock::time_point hard_deadline{};   // timeout_in_seconds: the end of the final refit and pruning
  std::vector<Worker> workers;         // one per island
  std::size_t checkpoint_skipped = 0;  // > 0: the final checkpoint of a stopped run (nodes)
  std::vector<int> owned;              // the islands this process evolves (all without an exchange)
  std::vector<char> fresh;             // per island: its update of this iteration is here to merge
  std::optional<tbb::task_arena> arena;
  bool initialized = true;  // false: a stop cut the creation of the first populations
  Clock::time_point last_checkpoint = Clock::now(), last_progress = Clock::now();

  SearchState& state() { return result.state; }
  int nislands() const { return o.populations; }
  // Async mode: an island changes only in its owner; elsewhere it is the last copy heard of.
  bool Changes(int p) const {
    const IslandExchange* ex = control.exchange;
    return !ex || ex->synchronous() || p % ex->size() == ex->rank();
  }
};

double SecondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

void ValidateInputs(const Dataset& train, const SearchOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw srmpc::Error("invalid search options: " + error);
  if (train.rows < 1) throw srmpc::Error("training data has no rows");
  if (train.features() < 1) throw srmpc::Error("training data has no features");
  for (double v : train.y) {
    if (!std::isfinite(v)) throw srmpc::Error(train.source + ": non-finite target value");
  }
  for (double v : train.x) {
    if (!std::isfinite(v)) throw srmpc::Error(train.source + ": non-finite feature value");
  }
}

void PrepareTemplateAndHorizon(Run& run) {
  const SearchOptions& o = run.o;
  const Dataset& train = run.train;
  Context& c = run.ctx;
  if (!o.template_expression.empty()) {
    run.spec = ParseTemplate(o.template_expression, train.feature_names);
    const TemplateSpec& spec = *run.spec;
    if (!spec.target.empty() && !train.target_name.empty() && spec.target != train.target_name) {
      throw srmpc::Error("template '" + o.template_expression + "': the left-hand side '" +
                         spec.target + "' is not the target '" + train.target_name + "'");
    }
    c.tmpl = &spec;
    for (const auto& sub : spec.subs) {
      c.sub_grammars.emplace_back(o, sub.arity);
      c.sub_arithmetic_grammars.emplace_back(Context::WithoutUnary(o), sub.arity);
    }
  }
  if (o.loss_horizon > 1) {
    c.horizon = o.loss_horizon;
    c.lags = NarxFeedbackFeatures(train.feature_names, train.target_name);
    if (c.lags.empty()) {
      throw srmpc::Error("loss_horizon " + std::to_string(o.loss_horizon) +
                         " needs a NARX target '<y>_t0' with a feature '<y>_t1' (target '" +
                         train.target_name + "')");
    }
    if (train.rows < o.loss_horizon)
      throw srmpc::Error("loss_horizon is larger than the number of training rows");
  }
}

// Rows for per-member constant fits: every k-th row when the data is large.
void PrepareFitRows(Run& run) {
  const Dataset& train = run.train;
  Context& c = run.ctx;
  if (train.rows <= run.o.optimizer_max_rows) {
    c.fit_x = c.x;
    c.fit_y = c.y;
    return;
  }
  const std::int64_t m = run.o.optimizer_max_rows;
  run.fit_x.resize(static_cast<std::size_t>(m) * train.features());
  run.fit_y.resize(m);
  for (std::int64_t i = 0; i < m; ++i) {
    const std::int64_t r = i * train.rows / m;
    for (int f = 0; f < train.features(); ++f) run.fit_x[f * m + i] = c.x.column(f)[r];
    run.fit_y[i] = train.y[r];
  }
  c.fit_x = DataView{run.fit_x.data(), m, train.features(), m};
  c.fit_y = run.fit_y.data();
}

void PrepareRun(Run& run) {
  const SearchOptions& o = run.o;
  Context& c = run.ctx;
  PrepareTemplateAndHorizon(run);
  c.x = run.train.view();
  c.y = run.train.y.data();
  c.curmaxsize = o.maxsize;
  c.fit_options.max_iterations = o.optimizer_iterations;
  c.fit_options.restarts = o.optimizer_nrestarts;
  c.user_stop = run.control.stop;
  PrepareFitRows(run);
  // Baseline: the best constant predictor (mean), PySR's loss normalisation.
  double mean = 0;
  for (double v : run.train.y) mean += v;
  mean /= static_cast<double>(run.train.rows);
  for (double v : run.train.y) run.baseline += (v - mean) * (v - mean);
  run.baseline /= static_cast<double>(run.train.rows);
  c.baseline_norm = run.baseline < 0.01 ? 0.01 : run.baseline;

  run.workers.resize(run.nislands());
  for (int p = 0; p < run.nislands(); ++p) {
    run.workers[p].grammar = &c.IslandGrammar(p);
    run.workers[p].sub_grammars = &c.IslandSubGrammars(p);
  }
  const IslandExchange* ex = run.control.exchange;
  for (int p = 0; p < run.nislands(); ++p) {
    if (!ex || p % ex->size() == ex->rank()) run.owned.push_back(p);
  }
  run.fresh.assign(run.nislands(), 1);
  const int threads =
      run.control.threads > 0 ? run.control.threads : tbb::this_task_arena::max_concurrency();
  run.arena.emplace(threads);
}

// The options of `now` that differ from those of the checkpoint's run, "key (checkpoint a, now b)".
std::string OptionDifferences(const nlohmann::json& then, const nlohmann::json& now) {
  auto shown = [](const nlohmann::json& j, const std::string& k) {
    if (!j.contains(k)) return std::string("unset");
    std::string s = j[k].dump();
    return s.size() > 40 ? s.substr(0, 37) + "..." : s;
  };
  std::string out;
  std::set<std::string> keys;
  for (const auto& [k, v] : then.items()) keys.insert(k);
  for (const auto& [k, v] : now.items()) keys.insert(k);
  for (const std::string& k : keys) {
    if (then.contains(k) && now.contains(k) && then[k] == now[k]) continue;
    out += (out.empty() ? "" : ", ") + k + " (checkpoint " + shown(then, k) + ", now " +
           shown(now, k) + ")";
  }
  return out;
}

// Checkpoints know their run: resuming with other data or other options is refused. Checkpoints
// of earlier versions carry no fingerprint and are resumed unchecked (docs/sr_engine.md).
void CheckResumeFingerprint(const SearchState& resume, const RunFingerprint& now) {
  if (!resume.run) return;
  const RunFingerprint& then = *resume.run;
  if (then.data_hash != now.data_hash) {
    throw srmpc::Error(
        "resume: the training data differs from the data the checkpoint's run was started with "
        "(data hash " +
        then.data_hash + " in the checkpoint, " + now.data_hash +
        " now); resume with the same --train/--dataset, --target and --features");
  }
  if (then.options_hash != now.options_hash) {
    std::string diff = OptionDifferences(then.options, now.options);
    if (diff.empty())
      diff =
          "options hash " + then.options_hash + " in the checkpoint, " + now.options_hash + " now";
    throw srmpc::Error(
        "resume: the search options differ from those of the checkpoint's run: " + diff +
        " (only niterations, timeout_in_seconds, max_evals and the early stop may change)");
  }
}

void ResumeState(Run& run) {
  SearchState& st = run.state();
  const SearchOptions& o = run.o;
  st = *run.control.resume;
  if (static_cast<int>(st.islands.size()) != run.nislands()) {
    throw srmpc::Error("resume: checkpoint has " + std::to_string(st.islands.size()) +
                       " populations, options say " + std::to_string(run.nislands()));
  }
  if (static_cast<int>(st.hall_of_fame.slots().size()) != o.maxsize + 1 ||
      static_cast<int>(st.frequencies.size()) != o.maxsize + 1) {
    throw srmpc::Error("resume: checkpoint maxsize does not match the options");
  }
  const TemplateSpec* tmpl = run.ctx.tmpl;
  for (const Island& isl : st.islands) {
    for (const Member& m : isl.members) {
      std::string err;
      if (!IsWellFormed(m.expr, run.train.features(), &err)) {
        throw srmpc::Error("resume: checkpoint expression does not fit the data: " + err);
      }
      if (tmpl ? !CheckTemplateParts(*tmpl, m.parts, &err) : !m.parts.empty()) {
        throw srmpc::Error("resume: checkpoint member does not fit the template: " +
                           (tmpl ? err : std::string("the options have no template")));
      }
    }
  }
  run.result.summary.resumed = true;
}

// A random first member of island p (a random tree per sub-expression for templates, smaller
// when there are several).
Member RandomMember(Run& run, int p, Island& isl) {
  const Context& c = run.ctx;
  const int maxsize = run.o.maxsize;
  if (c.tmpl) {
    const auto& gs = c.IslandSubGrammars(p);
    const int n_ops = gs.size() == 1 ? 3 : (gs.size() == 2 ? 2 : 1);
    TemplateParts parts;
    parts.params.assign(c.tmpl->params.size(), 1.0);
    for (const auto& g : gs) parts.subs.push_back(g.RandomTree(isl.rng, n_ops));
    for (int tries = 0; tries < 10 && !internal::ValidTemplate(gs, parts, maxsize); ++tries) {
      for (std::size_t s = 0; s < gs.size(); ++s) parts.subs[s] = gs[s].RandomTree(isl.rng, n_ops);
    }
    if (!internal::ValidTemplate(gs, parts, maxsize)) {
      for (std::size_t s = 0; s < gs.size(); ++s)
        parts.subs[s] = MakeVariable(isl.rng.Int(gs[s].num_features));
    }
    return MakeTemplateMember(c, run.workers[p], isl, std::move(parts), true);
  }
  const internal::Grammar& g = c.IslandGrammar(p);
  Expression e = g.RandomTree(isl.rng, 3);
  for (int tries = 0; tries < 10 && !g.Valid(e, maxsize); ++tries) e = g.RandomTree(isl.rng, 3);
  if (!g.Valid(e, maxsize)) e = MakeVariable(isl.rng.Int(run.train.features()));
  return MakeMember(c, run.workers[p], isl, std::move(e), true);
}

void ShareIslands(Run& run, bool last = false);

// The first populations, made in parallel (each island draws from its own stream). A stop
// request ends the creation; the members made so far then enter the hall of fame, so that the
// interrupted run still has a front.
void InitializeState(Run& run) {
  SearchState& st = run.state();
  const SearchOptions& o = run.o;
  st.hall_of_fame = HallOfFame(o.maxsize);
  st.frequencies.assign(o.maxsize + 1, 1.0);
  st.frequencies[0] = 0;
  st.islands.resize(run.nislands());
  for (int p = 0; p < run.nislands(); ++p)
    st.islands[p].rng.Seed(o.seed, static_cast<std::uint64_t>(p));
  run.arena->execute([&] {
    ParallelFor(0, static_cast<int>(run.owned.size()), [&](int k) {
      const int p = run.owned[k];
      Island& isl = st.islands[p];
      for (int i = 0; i < o.population_size && !run.ctx.ShouldStop(); ++i) {
        isl.members.push_back(RandomMember(run, p, isl));
      }
    });
  });
  ShareIslands(run);
  for (int p = 0; p < run.nislands(); ++p) st.evaluations += run.workers[p].evaluations;
  for (int p = 0; p < run.nislands(); ++p) {
    const bool complete = static_cast<int>(st.islands[p].members.size()) == o.population_size;
    if (run.Changes(p) && !complete) run.initialized = false;  // async: the own islands decide
  }
  if (run.initialized) return;
  for (const Island& isl : st.islands) {
    for (const Member& m : isl.members) st.hall_of_fame.Consider(m);
  }
}

// One guess (PySR's guesses) as a member: parsed, checked, constants refitted on all rows.
Member GuessMember(Run& run, const nlohmann::json& gj, const std::string& where, Worker& gw,
                   Island& scratch) {
  const Context& c = run.ctx;
  const SearchOptions& o = run.o;
  ConstantRefitOptions refit;
  refit.max_iterations = std::max({1, o.final_refit_iterations, o.optimizer_iterations});
  if (c.tmpl) {
    TemplateParts parts = PartsFromGuess(*c.tmpl, gj, where);
    int cx = 0;
    if (!internal::ValidTemplate(c.sub_grammars, parts, o.maxsize, &cx)) {
      throw srmpc::Error(where + ": the guess exceeds maxsize or breaks a constraint");
    }
    if (o.should_optimize_constants) RefitTemplateConstants(*c.tmpl, c.x, c.y, refit, &parts);
    return MakeTemplateMember(c, gw, scratch, std::move(parts), true, cx);
  }
  if (!gj.is_string()) throw srmpc::Error(where + ": expected an infix string");
  Expression e = ParseInfix(gj.get<std::string>(), run.train.feature_names);
  int cx = 0;
  if (!c.grammar.Valid(e, o.maxsize, &cx)) {
    throw srmpc::Error(where + ": the guess exceeds maxsize or breaks a constraint");
  }
  if (o.should_optimize_constants && !e.constants.empty()) RefitConstants(c.x, c.y, refit, &e);
  return MakeMember(c, gw, scratch, std::move(e), true, cx);
}

// The guesses are put into every island (guess i replaces member i) and into the hall of
// fame. Only at the start of a run.
void InsertGuesses(Run& run) {
  const SearchOptions& o = run.o;
  if (!o.guesses.is_array() || o.guesses.empty()) return;
  Worker gw;
  gw.grammar = &run.ctx.grammar;
  gw.sub_grammars = &run.ctx.sub_grammars;
  Island scratch_island;
  std::vector<Member> guesses;
  for (std::size_t gi = 0; gi < o.guesses.size(); ++gi) {
    const std::string where = "guesses[" + std::to_string(gi) + "]";
    try {
      guesses.push_back(GuessMember(run, o.guesses[gi], where, gw, scratch_island));
    } catch (const srmpc::Error& e) {
      const std::string msg = e.what();
      throw srmpc::Error(msg.rfind(where, 0) == 0 ? msg : where + ": " + msg);
    }
  }
  SearchState& st = run.state();
  st.evaluations += gw.evaluations;
  for (Island& isl : st.islands) {
    for (std::size_t gi = 0; gi < guesses.size() && gi < isl.members.size(); ++gi) {
      isl.members[gi] = guesses[gi];
      isl.members[gi].birth = isl.next_birth++;
    }
  }
  for (const Member& m : guesses) st.hall_of_fame.Consider(m);
}

// With a time limit, the evolution stops a little early (5 %, at most 2 s) so that the final
// constant refit and the output also fit in the budget.
void SetDeadlines(Run& run) {
  const SearchOptions& o = run.o;
  if (o.timeout_in_seconds <= 0) return;
  const double remaining = std::max(0.0, o.timeout_in_seconds - run.state().elapsed_seconds);
  const double reserve = std::min(2.0, 0.05 * o.timeout_in_seconds);
  auto after = [&](double sec) {
    return run.t0 + std::chrono::duration_cast<Clock::duration>(
                        std::chrono::duration<double>(std::max(0.0, sec)));
  };
  run.ctx.deadline = after(remaining - reserve);
  run.hard_deadline = after(remaining);
  run.ctx.has_deadline = true;
}

void Report(Run& run, bool final) {
  if (!run.control.progress) return;
  const SearchState& st = run.result.state;
  ProgressInfo info;
  info.iteration = st.iteration;
  info.niterations = run.o.niterations;
  info.evaluations = st.evaluations;
  info.seconds = SecondsSince(run.t0);
  info.evaluations_per_second =
      info.seconds > 0 ? static_cast<double>(st.evaluations - run.evals_at_start) / info.seconds
                       : 0;
  info.front = st.hall_of_fame.ParetoFront();
  info.feature_names = &run.train.feature_names;
  info.final = final;
  run.control.progress(info);
}

bool EarlyStopMet(const Run& run) {
  const SearchOptions& o = run.o;
  if (o.early_stop_condition < 0) return false;
  for (const auto& slot : run.result.state.hall_of_fame.slots()) {
    if (slot && slot->loss <= o.early_stop_condition &&
        (o.early_stop_max_complexity <= 0 || slot->complexity <= o.early_stop_max_complexity)) {
      return true;
    }
  }
  return false;
}

constexpr unsigned kUserStopFlag = 1, kTimeoutFlag = 2;

// The stop requests of this process (of every process with an exchange, so that all stop at
// the same point). `check_clock`: also look at the deadline now.
unsigned StopFlags(Run& run, bool check_clock) {
  if (check_clock) run.ctx.ShouldStop();  // sets timed_out when the deadline has passed
  unsigned flags = 0;
  if (run.control.stop && run.control.stop->load()) flags |= kUserStopFlag;
  if (run.ctx.timed_out) flags |= kTimeoutFlag;
  if (run.control.exchange) flags = run.control.exchange->AnyOf(flags);
  if (flags & kTimeoutFlag) run.ctx.timed_out = true;
  return flags;
}

SearchStatus StatusOfStop(unsigned flags) {
  return (flags & kTimeoutFlag) ? SearchStatus::kTimeout : SearchStatus::kInterrupted;
}

// The reason to end the run before the next iteration, if any.
std::optional<SearchStatus> StopBeforeIteration(Run& run) {
  const SearchState& st = run.result.state;
  if (st.iteration >= run.o.niterations) return SearchStatus::kCompleted;
  if (EarlyStopMet(run)) return SearchStatus::kEarlyStop;
  if (run.o.max_evals > 0 && st.evaluations >= run.o.max_evals) return SearchStatus::kMaxEvals;
  if (!run.initialized) return SearchStatus::kInterrupted;
  if (const unsigned flags = StopFlags(run, true)) return StatusOfStop(flags);
  return std::nullopt;
}

// Frozen shared state for this iteration.
void FreezeSharedState(Run& run) {
  Context& c = run.ctx;
  const SearchOptions& o = run.o;
  NormalizeFrequencies(run.state().frequencies, &c.freq);
  c.parsimony_factor.resize(c.freq.size());
  for (std::size_t k = 0; k < c.freq.size(); ++k) {
    c.parsimony_factor[k] = std::exp(o.adaptive_parsimony_scaling * c.freq[k]);
  }
  if (o.warmup_maxsize_by > 0) {
    const double frac =
        static_cast<double>(run.state().iteration) / (o.niterations * o.warmup_maxsize_by);
    c.curmaxsize = std::min(o.maxsize, 3 + static_cast<int>((o.maxsize - 3) * frac));
  }
  for (Worker& w : run.workers) {
    w.evaluations = 0;
    w.best_seen = HallOfFame(o.maxsize);
    w.tournament_idx.clear();  // per-iteration state only, so that resumed runs match
  }
}

void EvolveIslands(Run& run) {
  SearchState& st = run.state();
  run.arena->execute([&] {
    ParallelFor(0, static_cast<int>(run.owned.size()), [&](int k) {
      const int p = run.owned[k];
      EvolveIsland(run.ctx, run.workers[p], st.islands[p]);
      OptimizeAndSimplify(run.ctx, run.workers[p], st.islands[p]);
    });
  });
}

// With an exchange: the islands' updates from their owners (sync: all of them, async: those
// that arrived), with the owner's evaluation count and hall-of-fame candidates; run.fresh marks
// what the merge takes. `last`: the final exchange after the last iteration.
void ShareIslands(Run& run, bool last) {
  IslandExchange* ex = run.control.exchange;
  if (!ex) return;
  SearchState& st = run.state();
  std::vector<IslandUpdate> updates(run.nislands());
  for (int p : run.owned) {
    updates[p].island = std::move(st.islands[p]);
    updates[p].evaluations = run.workers[p].evaluations;
    for (const auto& slot : run.workers[p].best_seen.slots()) {
      if (slot) updates[p].best_seen.push_back(*slot);
    }
  }
  run.fresh.assign(run.nislands(), 0);
  if (last) {
    ex->Finish(&updates, &run.fresh);
  } else {
    ex->Exchange(&updates, &run.fresh);
  }
  for (int p = 0; p < run.nislands(); ++p) {
    Worker& w = run.workers[p];
    w.evaluations = 0;
    w.best_seen = HallOfFame(run.o.maxsize);
    if (!run.fresh[p]) continue;
    st.islands[p] = std::move(updates[p].island);
    w.evaluations = updates[p].evaluations;
    for (Member& m : updates[p].best_seen) w.best_seen.Consider(m);
  }
}

// Synchronisation point: merge in island order.
void MergeIslands(Run& run) {
  SearchState& st = run.state();
  for (int p = 0; p < run.nislands(); ++p) {
    if (!run.fresh[p]) continue;
    st.evaluations += run.workers[p].evaluations;
    for (const auto& slot : run.workers[p].best_seen.slots()) {
      if (slot) st.hall_of_fame.Consider(*slot);
    }
    for (const Member& m : st.islands[p].members) {
      if (m.complexity >= 1 && m.complexity <= run.o.maxsize) st.frequencies[m.complexity] += 1.0;
    }
  }
  double total = 0;
  for (double f : st.frequencies) total += f;
  if (total > kFrequencyWindow) {
    for (double& f : st.frequencies) f *= kFrequencyWindow / total;
  }
}

// The simplified form of a hall-of-fame member when it is valid and simpler, with its loss.
std::optional<Member> SimplerMember(Run& run, const Member& slot) {
  const Context& c = run.ctx;
  Member m;
  if (c.tmpl) {
    m.parts = slot.parts;
    for (Expression& e : m.parts.subs) e = Simplify(e);
    if (!internal::ValidTemplate(c.sub_grammars, m.parts, run.o.maxsize, &m.complexity) ||
        m.complexity >= slot.complexity) {
      return std::nullopt;
    }
    m.expr = ExpandTemplate(*c.tmpl, m.parts);
  } else {
    m.expr = Simplify(slot.expr);
    m.complexity = Complexity(m.expr, c.grammar.weights);
    if (m.complexity >= slot.complexity || !c.grammar.Valid(m.expr, run.o.maxsize))
      return std::nullopt;
  }
  m.loss = FullLoss(c, run.workers[0], m.expr);
  m.cost = Cost(c, m.loss, m.complexity);
  m.birth = slot.birth;
  ++run.state().evaluations;
  return m;
}

// Members enter the hall of fame as they were evaluated; their simplified forms compete at
// their (lower) complexity too, so the front holds the fewest-node version of a law.
void SimplifyHallOfFame(Run& run) {
  if (!run.o.should_simplify) return;
  SearchState& st = run.state();
  std::vector<Member> simpler;
  for (const auto& slot : st.hall_of_fame.slots()) {
    if (!slot) continue;
    if (auto m = SimplerMember(run, *slot)) simpler.push_back(std::move(*m));
  }
  for (const Member& m : simpler) st.hall_of_fame.Consider(m);
}

void MigrateMembers(Run& run) {
  const SearchOptions& o = run.o;
  if (!o.migration && !o.hof_migration) return;
  SearchState& st = run.state();
  std::vector<Member> donors;
  if (o.migration) {
    for (const Island& isl : st.islands) {
      auto best = BestOf(isl, o.topn);
      donors.insert(donors.end(), best.begin(), best.end());
    }
  }
  std::vector<Member> front = st.hall_of_fame.ParetoFront();
  for (Member& m : front) m.cost = Cost(run.ctx, m.loss, m.complexity);
  for (int p = 0; p < run.nislands(); ++p) {
    if (!run.Changes(p)) continue;
    if (o.migration) Migrate(donors, o.fraction_replaced, st.islands[p]);
    if (o.hof_migration) Migrate(front, o.fraction_replaced_hof, st.islands[p]);
  }
}

// Async mode: an island not heard of yet is empty here, and a state with it cannot be resumed.
bool AllIslandsKnown(const Run& run) {
  for (const Island& isl : run.result.state.islands) {
    if (isl.members.empty()) return false;
  }
  return true;
}

void MaybeCheckpointAndReport(Run& run) {
  const RunControl& control = run.control;
  if (!control.checkpoint_path.empty() &&
      SecondsSince(run.last_checkpoint) >= control.checkpoint_interval_seconds &&
      AllIslandsKnown(run)) {
    SearchState snapshot = run.state();
    snapshot.elapsed_seconds = run.state().elapsed_seconds + SecondsSince(run.t0);
    WriteCheckpoint(control.checkpoint_path, run.o, snapshot);
    run.last_checkpoint = Clock::now();
  }
  if (SecondsSince(run.last_progress) >= control.progress_interval_seconds) {
    Report(run, false);
    run.last_progress = Clock::now();
  }
}

SearchStatus IterateSearch(Run& run) {
  while (true) {
    if (const auto status = StopBeforeIteration(run)) return *status;
    FreezeSharedState(run);
    EvolveIslands(run);
    ShareIslands(run);
    MergeIslands(run);
    SimplifyHallOfFame(run);
    MigrateMembers(run);
    // A stop during the iteration cut it short; its partial results are merged but it does
    // not count.
    if (const unsigned flags = StopFlags(run, false)) return StatusOfStop(flags);
    ++run.state().iteration;
    MaybeCheckpointAndReport(run);
  }
}

// Async mode: the updates still under way, so that rank 0 ends with every island's last state
// and every hall-of-fame candidate (sync mode: nothing is under way).
void FinishExchange(Run& run) {
  IslandExchange* ex = run.control.exchange;
  if (!ex || ex->synchronous()) return;
  for (Worker& w : run.workers) {
    w.evaluations = 0;
    w.best_seen = HallOfFame(run.o.maxsize);
  }
  ShareIslands(run, /*last=*/true);
  for (int p : run.owned) run.fresh[p] = 0;  // merged at their last iteration already
  MergeIslands(run);
  SimplifyHallOfFame(run);
}

// When the final refit and the pruning must end: with a time limit, the refit has the first
// half of the reserve and the pruning the second; an interrupted run gives both together at
// most kStopGraceSeconds from now.
struct FinalDeadlines {
  bool limited = false;
  Clock::time_point refit{}, prune{};
};

FinalDeadlines FinalizeDeadlines(const Run& run, SearchStatus status) {
  FinalDeadlines d;
  if (run.ctx.has_deadline) {
    d.limited = true;
    d.refit = run.ctx.deadline + (run.hard_deadline - run.ctx.deadline) / 2;
    d.prune = run.hard_deadline;
  }
  if (status == SearchStatus::kInterrupted) {
    const auto grace = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(kStopGraceSeconds));
    const Clock::time_point now = Clock::now();
    d.refit = d.limited ? std::min(d.refit, now + grace / 2) : now + grace / 2;
    d.prune = d.limited ? std::min(d.prune, now + grace) : now + grace;
    d.limited = true;
  }
  return d;
}

internal::PruneContext MakePruneContext(const Run& run) {
  const Context& c = run.ctx;
  internal::PruneContext pc;
  pc.grammar = &c.grammar;
  pc.maxsize = run.o.maxsize;
  pc.x = c.x;
  pc.y = c.y;
  pc.fit_x = c.fit_x;
  pc.fit_y = c.fit_y;
  pc.fit_options = c.fit_options;
  pc.fit_options.max_iterations = std::max(20, run.o.optimizer_iterations);
  pc.loss_floor = kLossFloorRelative * run.baseline;
  pc.tmpl = c.tmpl;
  pc.horizon = c.horizon;
  pc.lags = &c.lags;
  pc.sub_grammars = &c.sub_grammars;
  return pc;
}

// Final refit of the constants of one hall-of-fame entry on all training rows.
void RefitMember(const Run& run, const FinalDeadlines& d, Member* m) {
  const Context& c = run.ctx;
  double budget = 0;
  if (d.limited) {
    budget = std::chrono::duration<double>(d.refit - Clock::now()).count();
    if (budget <= 0.001) return;  // out of time: keep the search's constants
  }
  ConstantRefitOptions refit;
  refit.max_iterations = run.o.final_refit_iterations;
  refit.max_seconds = budget;
  FitSummary s;
  if (c.tmpl) {
    s = RefitTemplateConstants(*c.tmpl, c.x, c.y, refit, &m->parts);
    if (s.status == FitStatus::kImproved) m->expr = ExpandTemplate(*c.tmpl, m->parts);
  } else {
    s = RefitConstants(c.x, c.y, refit, &m->expr);
  }
  if (s.status != FitStatus::kImproved) return;
  m->loss = s.final_loss;
  if (c.horizon > 1) {  // the refit minimises the one-step error; the loss is the free run's
    FreeRunScratch fr;
    m->loss = FreeRunMse(m->expr, c.x, c.y, c.lags, c.horizon, nullptr, 0, &fr);
  }
  m->cost = Cost(c, m->loss, m->complexity);
}

// The refit comes before the pruning: a member that the refit makes exact can only be pruned
// afterwards (before, it may not even be on the front).
void RefitHallOfFame(Run& run, const FinalDeadlines& d, HallOfFame* hof) {
  if (run.o.final_refit_iterations <= 0 || !run.o.should_optimize_constants) return;
  auto& slots = hof->mutable_slots();
  std::vector<int> todo;
  for (int k = 0; k < static_cast<int>(slots.size()); ++k) {
    if (slots[k] && (run.ctx.tmpl ? NumFreeConstants(slots[k]->parts) > 0
                                  : !slots[k]->expr.constants.empty())) {
      todo.push_back(k);
    }
  }
  run.arena->execute([&] {
    ParallelFor(0, static_cast<int>(todo.size()),
                [&](int t) { RefitMember(run, d, &*slots[todo[t]]); });
  });
}

// Prune the front (prune.h): smaller equivalents of its members join the hall of fame.
void PruneHallOfFame(Run& run, internal::PruneContext pc, const FinalDeadlines& d,
                     HallOfFame* hof) {
  if (d.limited) {
    pc.has_deadline = true;
    pc.deadline = d.prune;
  }
  const std::vector<Member> front = hof->ParetoFront();
  std::vector<internal::PruneResult> pruned(front.size());
  run.arena->execute([&] {
    ParallelFor(0, static_cast<int>(front.size()), [&](int k) {
      Rng rng(run.o.seed, kPruneStreamBase + static_cast<std::uint64_t>(k));
      pruned[k] = internal::PruneMember(pc, front[k], &rng);
    });
  });
  for (internal::PruneResult& r : pruned) {  // merged in front order: deterministic
    run.state().evaluations += r.evaluations;
    for (Member& m : r.candidates) {
      m.cost = Cost(run.ctx, m.loss, m.complexity);
      hof->Consider(m);
    }
  }
}

// Constants a hair off an integer (0.9999999999999998) are rounded where the loss holds, so
// that exact laws read as they are written. A snapped constant may make a node removable
// ((a + b) * 1): the simplified form joins the hall of fame at its complexity when its loss
// holds.
void SnapHallOfFame(Run& run, const internal::PruneContext& pc, HallOfFame* hof) {
  std::vector<Member> simpler;
  for (auto& slot : hof->mutable_slots()) {
    if (!slot || !internal::SnapConstants(pc, &*slot)) continue;
    slot->cost = Cost(run.ctx, slot->loss, slot->complexity);
    std::optional<Member> m = SimplerMember(run, *slot);
    if (m && internal::LossHolds(pc, m->loss, slot->loss)) simpler.push_back(std::move(*m));
  }
  for (const Member& m : simpler) hof->Consider(m);
}

void FillSummary(Run& run, SearchStatus status) {
  SearchSummary& s = run.result.summary;
  const SearchState& st = run.result.state;
  s.status = status;
  s.iterations = st.iteration;
  s.evaluations = st.evaluations;
  s.seconds = SecondsSince(run.t0);
  s.evaluations_per_second =
      s.seconds > 0 ? static_cast<double>(st.evaluations - run.evals_at_start) / s.seconds : 0;
  switch (status) {
    case SearchStatus::kCompleted:
      s.message = "completed " + std::to_string(run.o.niterations) + " iterations";
      break;
    case SearchStatus::kTimeout:
      s.message = "stopped at timeout_in_seconds";
      break;
    case SearchStatus::kMaxEvals:
      s.message = "stopped at max_evals";
      break;
    case SearchStatus::kEarlyStop:
      s.message = "early_stop_condition met";
      break;
    case SearchStatus::kInterrupted:
      s.message = "interrupted";
      if (run.checkpoint_skipped > 0) {
        s.message += "; the checkpoint was not rewritten (" +
                     std::to_string(run.checkpoint_skipped) + " nodes, more than " +
                     std::to_string(kMaxCheckpointNodesOnStop) +
                     " take too long to save after a stop; the last periodic checkpoint stays)";
      }
      break;
    default:
      break;
  }
}

// The expression nodes of every member of every island: what a checkpoint's size goes with.
std::size_t StateNodes(const SearchState& st) {
  std::size_t n = 0;
  for (const Island& isl : st.islands) {
    for (const Member& m : isl.members) n += m.expr.nodes.size();
  }
  return n;
}

// Saves the state at the end. After a stop request a state larger than
// kMaxCheckpointNodesOnStop is not written (it would take longer than the stop promise of
// RunControl::stop): the last periodic checkpoint, if any, stays as it is.
void WriteFinalCheckpoint(Run& run, SearchStatus status) {
  const SearchState& st = run.state();
  if (run.control.checkpoint_path.empty() || !run.initialized || !AllIslandsKnown(run)) return;
  const std::size_t nodes = StateNodes(st);
  if (status == SearchStatus::kInterrupted && nodes > kMaxCheckpointNodesOnStop) {
    run.checkpoint_skipped = nodes;
    return;
  }
  WriteCheckpoint(run.control.checkpoint_path, run.o, st);
}

void Finalize(Run& run, SearchStatus status) {
  SearchState& st = run.state();
  // The state is saved before the final refit, so that resuming it continues exactly the run
  // an uninterrupted search would have made. A state whose first populations are incomplete
  // cannot be continued and is not saved.
  st.elapsed_seconds += SecondsSince(run.t0);
  WriteFinalCheckpoint(run, status);
  HallOfFame final_hof = st.hall_of_fame;
  // Spread over processes, only rank 0's front is used (it writes the outputs): the others skip
  // the refit and the pruning, which would only repeat rank 0's work.
  const bool polish = !run.control.exchange || run.control.exchange->rank() == 0;
  const FinalDeadlines d = FinalizeDeadlines(run, status);
  if (polish) RefitHallOfFame(run, d, &final_hof);
  const internal::PruneContext pc = MakePruneContext(run);
  if (run.o.prune_front && polish) {
    PruneHallOfFame(run, pc, d, &final_hof);
    SnapHallOfFame(run, pc, &final_hof);
  }
  run.result.front = final_hof.ParetoFront();
  FillSummary(run, status);
  Report(run, true);
}

}  // namespace

// ---------------------------------------------------------------------------------------------

SearchResult RunSearch(const Dataset& train, const SearchOptions& options,
                       const RunControl& control) {
  ValidateInputs(train, options);
  Run run(train, options, control);
  PrepareRun(run);
  RunFingerprint fingerprint = MakeRunFingerprint(train, options);
  if (control.resume) {
    CheckResumeFingerprint(*control.resume, fingerprint);
    ResumeState(run);
  } else {
    InitializeState(run);
    if (run.initialized) InsertGuesses(run);
  }
  run.state().run = std::move(fingerprint);
  run.evals_at_start = run.state().evaluations;
  run.result.summary.baseline_loss = run.baseline;
  SetDeadlines(run);
  run.last_checkpoint = run.last_progress = Clock::now();
  const SearchStatus status = IterateSearch(run);
  FinishExchange(run);
  Finalize(run, status);
  return std::move(run.result);
}

}  // namespace srmpc::sr
