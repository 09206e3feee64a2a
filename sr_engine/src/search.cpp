#include "srmpc/sr_engine/search.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>

#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include "mutation.h"
#include "prune.h"
#include "srmpc/common/error.h"
#include "srmpc/common/parallel.h"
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

const char* ToString(SearchStatus s) {
  switch (s) {
    case SearchStatus::kNotRun: return "not_run";
    case SearchStatus::kCompleted: return "completed";
    case SearchStatus::kTimeout: return "timeout";
    case SearchStatus::kMaxEvals: return "max_evals";
    case SearchStatus::kEarlyStop: return "early_stop";
    case SearchStatus::kInterrupted: return "interrupted";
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
  DataView fit_x;           // rows used by per-member constant fits (subsampled when large)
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
  HallOfFame best_seen;
  std::vector<int> tournament_idx;
  std::vector<std::pair<double, int>> tournament_pool;
  FreeRunScratch free_run;              // loss_horizon > 1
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
    r = std::min<std::int64_t>(nstarts - 1, static_cast<std::int64_t>(isl.rng.Uniform() * static_cast<double>(nstarts)));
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
    const std::int64_t r = static_cast<std::int64_t>(isl.rng.Uniform() * static_cast<double>(c.x.rows));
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
Member MakeTemplateMember(const Context& c, Worker& w, Island& isl, TemplateParts parts, bool full = false,
                          int complexity = -1) {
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

bool Accept(const Context& c, Worker& w, Island& isl, const Member& parent, double temperature, Member m,
            Member* baby);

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
      ConstantFitOptions fo = c.fit_options;
      const FitSummary s = FitConstants(&e, c.fit_x, c.fit_y, fo, &isl.rng);
      w.evaluations += s.evaluations;
      ok = true;
      break;
    }
    default:
      for (int attempt = 0; attempt < 10 && !ok; ++attempt) {
        ok = internal::Mutate(kind, parent.expr, *w.grammar, c.o, temperature, c.curmaxsize, isl.rng, &e) &&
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
  return Accept(c, w, isl, parent, temperature, MakeMember(c, w, isl, std::move(e), false, cx), baby);
}

// The acceptance rule of a mutated child (annealing and the frequency ratio).
bool Accept(const Context& c, Worker& w, Island& isl, const Member& parent, double temperature, Member m,
            Member* baby) {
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
  const auto kind = internal::SampleMutation(c.o.mutation_weights, sub, ck, std::max(1, room), g, isl.rng);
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
      const FitSummary s = FitTemplateConstants(*c.tmpl, &parts, c.fit_x, c.fit_y, c.fit_options, &isl.rng);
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
  return Accept(c, w, isl, parent, temperature, MakeTemplateMember(c, w, isl, std::move(parts), false, cx), baby);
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

// ncycles_per_iteration cycles of regularized evolution on one island.
void EvolveIsland(const Context& c, Worker& w, Island& isl) {
  const int ncycles = c.o.ncycles_per_iteration;
  const int n = static_cast<int>(isl.members.size());
  const int steps = (n + c.o.tournament_selection_n - 1) / c.o.tournament_selection_n;
  for (int cycle = 0; cycle < ncycles; ++cycle) {
    if (c.ShouldStop()) return;
    const double temperature =
        c.o.annealing ? std::max(0.0, 1.0 - static_cast<double>(cycle) / std::max(1, ncycles - 1)) : 1.0;
    const double t = std::max(temperature, 1e-12);
    for (int s = 0; s < steps; ++s) {
      if (isl.rng.Uniform() >= c.o.crossover_probability) {
        const int pi = Tournament(c, w, isl);
        const Member& parent = isl.members[pi];
        Member baby;
        const bool made = c.tmpl ? NextGenerationTemplate(c, w, isl, parent, t, &baby)
                                 : NextGeneration(c, w, isl, parent, t, &baby);
        if (!made) continue;
        isl.members[Oldest(isl)] = std::move(baby);
      } else {
        const int a = Tournament(c, w, isl), b = Tournament(c, w, isl);
        if (c.tmpl) {
          Member ma, mb;
          if (!CrossoverTemplate(c, w, isl, isl.members[a], isl.members[b], &ma, &mb)) continue;
          if (!c.o.batching) {
            Seen(w, ma);
            Seen(w, mb);
          }
          const int o1 = Oldest(isl);
          isl.members[o1] = std::move(ma);
          const int o2 = Oldest(isl, o1);
          isl.members[o2] = std::move(mb);
          continue;
        }
        Expression ea, eb;
        bool ok = false;
        int ca = -1, cb = -1;
        for (int attempt = 0; attempt < 10 && !ok; ++attempt) {
          internal::Crossover(isl.members[a].expr, isl.members[b].expr, isl.rng, &ea, &eb);
          ok = w.grammar->Valid(ea, c.curmaxsize, &ca) && w.grammar->Valid(eb, c.curmaxsize, &cb);
        }
        if (!ok) continue;
        Member ma = MakeMember(c, w, isl, std::move(ea), false, ca);
        Member mb = MakeMember(c, w, isl, std::move(eb), false, cb);
        if (!c.o.batching) {
          Seen(w, ma);
          Seen(w, mb);
        }
        const int o1 = Oldest(isl);
        isl.members[o1] = std::move(ma);
        const int o2 = Oldest(isl, o1);
        isl.members[o2] = std::move(mb);
      }
    }
  }
}

// PySR's optimize_and_simplify_population, plus full-data losses when batching.
void OptimizeAndSimplifyTemplate(const Context& c, Worker& w, Island& isl) {
  for (Member& m : isl.members) {
    bool changed = false;
    if (c.o.should_simplify) {
      TemplateParts s = m.parts;
      for (Expression& e : s.subs) e = Simplify(e);
      if (!(s == m.parts) && internal::ValidTemplate(*w.sub_grammars, s, std::max(c.curmaxsize, m.complexity))) {
        m.parts = std::move(s);
        changed = true;
      }
    }
    if (c.o.should_optimize_constants && isl.rng.Uniform() < c.o.optimize_probability &&
        NumFreeConstants(m.parts) > 0) {
      const FitSummary s = FitTemplateConstants(*c.tmpl, &m.parts, c.fit_x, c.fit_y, c.fit_options, &isl.rng);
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
      const FitSummary s = FitConstants(&m.expr, c.fit_x, c.fit_y, c.fit_options, &isl.rng);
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

}  // namespace

// ---------------------------------------------------------------------------------------------

SearchResult RunSearch(const Dataset& train, const SearchOptions& options,
                       const RunControl& control) {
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
  const auto t0 = Clock::now();
  const SearchOptions& o = options;

  Context c(o, train.features());
  std::optional<TemplateSpec> spec;
  if (!o.template_expression.empty()) {
    spec = ParseTemplate(o.template_expression, train.feature_names);
    if (!spec->target.empty() && !train.target_name.empty() && spec->target != train.target_name) {
      throw srmpc::Error("template '" + o.template_expression + "': the left-hand side '" + spec->target +
                         "' is not the target '" + train.target_name + "'");
    }
    c.tmpl = &*spec;
    for (const auto& sub : spec->subs) {
      c.sub_grammars.emplace_back(o, sub.arity);
      c.sub_arithmetic_grammars.emplace_back(Context::WithoutUnary(o), sub.arity);
    }
  }
  c.x = train.view();
  c.y = train.y.data();
  if (o.loss_horizon > 1) {
    c.horizon = o.loss_horizon;
    c.lags = NarxFeedbackFeatures(train.feature_names, train.target_name);
    if (c.lags.empty()) {
      throw srmpc::Error("loss_horizon " + std::to_string(o.loss_horizon) + " needs a NARX target '<y>_t0' with a feature '<y>_t1' (target '" +
                         train.target_name + "')");
    }
    if (train.rows < o.loss_horizon) throw srmpc::Error("loss_horizon is larger than the number of training rows");
  }
  c.curmaxsize = o.maxsize;
  c.fit_options.max_iterations = o.optimizer_iterations;
  c.fit_options.restarts = o.optimizer_nrestarts;
  c.user_stop = control.stop;
  // Rows for per-member constant fits: every k-th row when the data is large.
  std::vector<double> fit_x, fit_y;
  if (train.rows > o.optimizer_max_rows) {
    const std::int64_t m = o.optimizer_max_rows;
    fit_x.resize(static_cast<std::size_t>(m) * train.features());
    fit_y.resize(m);
    for (std::int64_t i = 0; i < m; ++i) {
      const std::int64_t r = i * train.rows / m;
      for (int f = 0; f < train.features(); ++f) fit_x[f * m + i] = c.x.column(f)[r];
      fit_y[i] = train.y[r];
    }
    c.fit_x = DataView{fit_x.data(), m, train.features(), m};
    c.fit_y = fit_y.data();
  } else {
    c.fit_x = c.x;
    c.fit_y = c.y;
  }
  // Baseline: the best constant predictor (mean), PySR's loss normalisation.
  double mean = 0;
  for (double v : train.y) mean += v;
  mean /= static_cast<double>(train.rows);
  double baseline = 0;
  for (double v : train.y) baseline += (v - mean) * (v - mean);
  baseline /= static_cast<double>(train.rows);
  c.baseline_norm = baseline < 0.01 ? 0.01 : baseline;

  SearchResult result;
  SearchState& st = result.state;
  const int nislands = o.populations;
  if (control.resume) {
    st = *control.resume;
    if (static_cast<int>(st.islands.size()) != nislands) {
      throw srmpc::Error("resume: checkpoint has " + std::to_string(st.islands.size()) +
                         " populations, options say " + std::to_string(nislands));
    }
    if (static_cast<int>(st.hall_of_fame.slots().size()) != o.maxsize + 1 ||
        static_cast<int>(st.frequencies.size()) != o.maxsize + 1) {
      throw srmpc::Error("resume: checkpoint maxsize does not match the options");
    }
    for (const Island& isl : st.islands) {
      for (const Member& m : isl.members) {
        std::string err;
        if (!IsWellFormed(m.expr, train.features(), &err)) {
          throw srmpc::Error("resume: checkpoint expression does not fit the data: " + err);
        }
        if (c.tmpl ? !CheckTemplateParts(*c.tmpl, m.parts, &err) : !m.parts.empty()) {
          throw srmpc::Error("resume: checkpoint member does not fit the template: " +
                             (c.tmpl ? err : std::string("the options have no template")));
        }
      }
    }
    result.summary.resumed = true;
  } else {
    st.hall_of_fame = HallOfFame(o.maxsize);
    st.frequencies.assign(o.maxsize + 1, 1.0);
    st.frequencies[0] = 0;
    st.islands.resize(nislands);
    std::vector<Worker> init_workers(nislands);
    for (int p = 0; p < nislands; ++p) {
      init_workers[p].grammar = &c.IslandGrammar(p);
      init_workers[p].sub_grammars = &c.IslandSubGrammars(p);
    }
    for (int p = 0; p < nislands; ++p) {
      Island& isl = st.islands[p];
      isl.rng.Seed(o.seed, static_cast<std::uint64_t>(p));
      for (int k = 0; k < o.population_size && c.tmpl; ++k) {
        // Templates: a random tree per sub-expression (smaller when there are several).
        const auto& gs = c.IslandSubGrammars(p);
        const int n_ops = gs.size() == 1 ? 3 : (gs.size() == 2 ? 2 : 1);
        TemplateParts parts;
        parts.params.assign(c.tmpl->params.size(), 1.0);
        for (const auto& g : gs) parts.subs.push_back(g.RandomTree(isl.rng, n_ops));
        for (int tries = 0; tries < 10 && !internal::ValidTemplate(gs, parts, o.maxsize); ++tries) {
          for (std::size_t s = 0; s < gs.size(); ++s) parts.subs[s] = gs[s].RandomTree(isl.rng, n_ops);
        }
        if (!internal::ValidTemplate(gs, parts, o.maxsize)) {
          for (std::size_t s = 0; s < gs.size(); ++s) parts.subs[s] = MakeVariable(isl.rng.Int(gs[s].num_features));
        }
        isl.members.push_back(MakeTemplateMember(c, init_workers[p], isl, std::move(parts), true));
      }
      for (int k = 0; k < o.population_size && !c.tmpl; ++k) {
        const internal::Grammar& g = c.IslandGrammar(p);
        Expression e = g.RandomTree(isl.rng, 3);
        for (int tries = 0; tries < 10 && !g.Valid(e, o.maxsize); ++tries) e = g.RandomTree(isl.rng, 3);
        if (!g.Valid(e, o.maxsize)) e = MakeVariable(isl.rng.Int(train.features()));
        isl.members.push_back(MakeMember(c, init_workers[p], isl, std::move(e), true));
      }
      st.evaluations += init_workers[p].evaluations;
    }
  }
  // Guesses (PySR's guesses): parsed, constants refitted on all rows, and put into every island
  // (guess i replaces member i) and into the hall of fame. Only at the start of a run.
  if (!control.resume && o.guesses.is_array() && !o.guesses.empty()) {
    Worker gw;
    gw.grammar = &c.grammar;
    gw.sub_grammars = &c.sub_grammars;
    Island scratch_island;
    const int refit_iterations = std::max({1, o.final_refit_iterations, o.optimizer_iterations});
    std::vector<Member> guesses;
    for (std::size_t gi = 0; gi < o.guesses.size(); ++gi) {
      const std::string where = "guesses[" + std::to_string(gi) + "]";
      const auto& gj = o.guesses[gi];
      Member m;
      try {
        if (c.tmpl) {
          TemplateParts parts = PartsFromGuess(*c.tmpl, gj, where);
          int cx = 0;
          if (!internal::ValidTemplate(c.sub_grammars, parts, o.maxsize, &cx)) {
            throw srmpc::Error(where + ": the guess exceeds maxsize or breaks a constraint");
          }
          if (o.should_optimize_constants) {
            RefitTemplateConstants(*c.tmpl, &parts, c.x, c.y, refit_iterations);
          }
          m = MakeTemplateMember(c, gw, scratch_island, std::move(parts), true, cx);
        } else {
          if (!gj.is_string()) throw srmpc::Error(where + ": expected an infix string");
          Expression e = ParseInfix(gj.get<std::string>(), train.feature_names);
          int cx = 0;
          if (!c.grammar.Valid(e, o.maxsize, &cx)) {
            throw srmpc::Error(where + ": the guess exceeds maxsize or breaks a constraint");
          }
          if (o.should_optimize_constants && !e.constants.empty()) {
            RefitConstants(&e, c.x, c.y, refit_iterations);
          }
          m = MakeMember(c, gw, scratch_island, std::move(e), true, cx);
        }
      } catch (const srmpc::Error& e) {
        const std::string msg = e.what();
        throw srmpc::Error(msg.rfind(where, 0) == 0 ? msg : where + ": " + msg);
      }
      guesses.push_back(std::move(m));
    }
    st.evaluations += gw.evaluations;
    for (Island& isl : st.islands) {
      for (std::size_t gi = 0; gi < guesses.size() && gi < isl.members.size(); ++gi) {
        isl.members[gi] = guesses[gi];
        isl.members[gi].birth = isl.next_birth++;
      }
    }
    for (const Member& m : guesses) st.hall_of_fame.Consider(m);
  }
  const long long evals_at_start = st.evaluations;
  result.summary.baseline_loss = baseline;

  // With a time limit, the evolution stops a little early (5 %, at most 2 s) so that the final
  // constant refit and the output also fit in the budget.
  Clock::time_point hard_deadline{};
  if (o.timeout_in_seconds > 0) {
    const double remaining = std::max(0.0, o.timeout_in_seconds - st.elapsed_seconds);
    const double reserve = std::min(2.0, 0.05 * o.timeout_in_seconds);
    auto after = [&](double sec) {
      return t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(std::max(0.0, sec)));
    };
    c.deadline = after(remaining - reserve);
    hard_deadline = after(remaining);
    c.has_deadline = true;
  }

  std::vector<Worker> workers(nislands);
  for (int p = 0; p < nislands; ++p) {
    workers[p].grammar = &c.IslandGrammar(p);
    workers[p].sub_grammars = &c.IslandSubGrammars(p);
  }
  const int threads = control.threads > 0 ? control.threads : tbb::this_task_arena::max_concurrency();
  tbb::task_arena arena(threads);
  auto last_checkpoint = Clock::now();
  auto last_progress = Clock::now();
  SearchStatus status = SearchStatus::kCompleted;

  auto seconds_since = [](Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  };
  auto report = [&](bool final) {
    if (!control.progress) return;
    ProgressInfo info;
    info.iteration = st.iteration;
    info.niterations = o.niterations;
    info.evaluations = st.evaluations;
    info.seconds = seconds_since(t0);
    info.evaluations_per_second =
        info.seconds > 0 ? static_cast<double>(st.evaluations - evals_at_start) / info.seconds : 0;
    info.front = st.hall_of_fame.ParetoFront();
    info.feature_names = &train.feature_names;
    info.final = final;
    control.progress(info);
  };
  auto early_stop_met = [&]() {
    if (o.early_stop_condition < 0) return false;
    for (const auto& slot : st.hall_of_fame.slots()) {
      if (slot && slot->loss <= o.early_stop_condition &&
          (o.early_stop_max_complexity <= 0 || slot->complexity <= o.early_stop_max_complexity)) {
        return true;
      }
    }
    return false;
  };

  while (true) {
    if (st.iteration >= o.niterations) {
      status = SearchStatus::kCompleted;
      break;
    }
    if (early_stop_met()) {
      status = SearchStatus::kEarlyStop;
      break;
    }
    if (o.max_evals > 0 && st.evaluations >= o.max_evals) {
      status = SearchStatus::kMaxEvals;
      break;
    }
    if (c.ShouldStop()) {
      status = c.timed_out ? SearchStatus::kTimeout : SearchStatus::kInterrupted;
      break;
    }
    // Frozen shared state for this iteration.
    NormalizeFrequencies(st.frequencies, &c.freq);
    c.parsimony_factor.resize(c.freq.size());
    for (std::size_t k = 0; k < c.freq.size(); ++k) {
      c.parsimony_factor[k] = std::exp(o.adaptive_parsimony_scaling * c.freq[k]);
    }
    if (o.warmup_maxsize_by > 0) {
      const double frac = static_cast<double>(st.iteration) / (o.niterations * o.warmup_maxsize_by);
      c.curmaxsize = std::min(o.maxsize, 3 + static_cast<int>((o.maxsize - 3) * frac));
    }
    for (Worker& w : workers) {
      w.evaluations = 0;
      w.best_seen = HallOfFame(o.maxsize);
      w.tournament_idx.clear();  // per-iteration state only, so that resumed runs match
    }
    arena.execute([&] {
      ParallelFor(0, nislands, [&](int p) {
        EvolveIsland(c, workers[p], st.islands[p]);
        OptimizeAndSimplify(c, workers[p], st.islands[p]);
      });
    });
    // Synchronisation point: merge in island order.
    for (int p = 0; p < nislands; ++p) {
      st.evaluations += workers[p].evaluations;
      for (const auto& slot : workers[p].best_seen.slots()) {
        if (slot) st.hall_of_fame.Consider(*slot);
      }
      for (const Member& m : st.islands[p].members) {
        if (m.complexity >= 1 && m.complexity <= o.maxsize) st.frequencies[m.complexity] += 1.0;
      }
    }
    // Members enter the hall of fame as they were evaluated; their simplified forms compete
    // at their (lower) complexity too, so the front holds the fewest-node version of a law.
    if (o.should_simplify) {
      std::vector<Member> simpler;
      for (const auto& slot : st.hall_of_fame.slots()) {
        if (!slot) continue;
        if (c.tmpl) {
          TemplateParts parts = slot->parts;
          for (Expression& e : parts.subs) e = Simplify(e);
          int cx = 0;
          if (!internal::ValidTemplate(c.sub_grammars, parts, o.maxsize, &cx) || cx >= slot->complexity) continue;
          Member m;
          m.expr = ExpandTemplate(*c.tmpl, parts);
          m.parts = std::move(parts);
          m.complexity = cx;
          m.loss = FullLoss(c, workers[0], m.expr);
          m.cost = Cost(c, m.loss, m.complexity);
          m.birth = slot->birth;
          ++st.evaluations;
          simpler.push_back(std::move(m));
          continue;
        }
        Expression e = Simplify(slot->expr);
        const int cx = Complexity(e, c.grammar.weights);
        if (cx >= slot->complexity || !c.grammar.Valid(e, o.maxsize)) continue;
        Member m;
        m.expr = std::move(e);
        m.complexity = cx;
        m.loss = FullLoss(c, workers[0], m.expr);
        m.cost = Cost(c, m.loss, m.complexity);
        m.birth = slot->birth;
        ++st.evaluations;
        simpler.push_back(std::move(m));
      }
      for (const Member& m : simpler) st.hall_of_fame.Consider(m);
    }
    double total = 0;
    for (double f : st.frequencies) total += f;
    if (total > kFrequencyWindow) {
      for (double& f : st.frequencies) f *= kFrequencyWindow / total;
    }
    if (o.migration || o.hof_migration) {
      std::vector<Member> donors;
      if (o.migration) {
        for (const Island& isl : st.islands) {
          auto best = BestOf(isl, o.topn);
          donors.insert(donors.end(), best.begin(), best.end());
        }
      }
      std::vector<Member> front = st.hall_of_fame.ParetoFront();
      for (Member& m : front) m.cost = Cost(c, m.loss, m.complexity);
      for (Island& isl : st.islands) {
        if (o.migration) Migrate(donors, o.fraction_replaced, isl);
        if (o.hof_migration) Migrate(front, o.fraction_replaced_hof, isl);
      }
    }
    if (c.timed_out || (control.stop && control.stop->load())) {
      // The iteration was cut short; its partial results are merged but it does not count.
      status = c.timed_out ? SearchStatus::kTimeout : SearchStatus::kInterrupted;
      break;
    }
    ++st.iteration;
    if (!control.checkpoint_path.empty() &&
        seconds_since(last_checkpoint) >= control.checkpoint_interval_seconds) {
      SearchState snapshot = st;
      snapshot.elapsed_seconds = st.elapsed_seconds + seconds_since(t0);
      WriteCheckpoint(control.checkpoint_path, o, snapshot);
      last_checkpoint = Clock::now();
    }
    if (seconds_since(last_progress) >= control.progress_interval_seconds) {
      report(false);
      last_progress = Clock::now();
    }
  }

  // The state is saved before the final refit, so that resuming it continues exactly the run
  // an uninterrupted search would have made.
  st.elapsed_seconds += seconds_since(t0);
  if (!control.checkpoint_path.empty()) WriteCheckpoint(control.checkpoint_path, o, st);

  HallOfFame final_hof = st.hall_of_fame;
  internal::PruneContext pc;
  pc.grammar = &c.grammar;
  pc.maxsize = o.maxsize;
  pc.x = c.x;
  pc.y = c.y;
  pc.fit_x = c.fit_x;
  pc.fit_y = c.fit_y;
  pc.fit_options = c.fit_options;
  pc.fit_options.max_iterations = std::max(20, o.optimizer_iterations);
  pc.loss_floor = kLossFloorRelative * baseline;
  pc.tmpl = c.tmpl;
  pc.horizon = c.horizon;
  pc.lags = &c.lags;
  pc.sub_grammars = &c.sub_grammars;
  // Final refit of the constants of every hall-of-fame entry on all training rows. It comes
  // before the pruning: a member that the refit makes exact can only be pruned afterwards
  // (before, it may not even be on the front). With a time limit it has the first half of the
  // reserve, the pruning the second.
  const Clock::time_point refit_deadline = c.deadline + (hard_deadline - c.deadline) / 2;
  if (o.final_refit_iterations > 0 && o.should_optimize_constants) {
    auto& slots = final_hof.mutable_slots();
    std::vector<int> todo;
    for (int k = 0; k < static_cast<int>(slots.size()); ++k) {
      if (slots[k] && (c.tmpl ? NumFreeConstants(slots[k]->parts) > 0 : !slots[k]->expr.constants.empty())) {
        todo.push_back(k);
      }
    }
    arena.execute([&] {
      ParallelFor(0, static_cast<int>(todo.size()), [&](int t) {
        Member& m = *slots[todo[t]];
        double budget = 0;
        if (c.has_deadline) {
          budget = std::chrono::duration<double>(refit_deadline - Clock::now()).count();
          if (budget <= 0.001) return;  // out of time: keep the search's constants
        }
        FitSummary s;
        if (c.tmpl) {
          s = RefitTemplateConstants(*c.tmpl, &m.parts, c.x, c.y, o.final_refit_iterations, budget);
          if (s.status == FitStatus::kImproved) m.expr = ExpandTemplate(*c.tmpl, m.parts);
        } else {
          s = RefitConstants(&m.expr, c.x, c.y, o.final_refit_iterations, budget);
        }
        if (s.status == FitStatus::kImproved) {
          m.loss = s.final_loss;
          if (c.horizon > 1) {  // the refit minimises the one-step error; the loss is the free run's
            FreeRunScratch fr;
            m.loss = FreeRunMse(m.expr, c.x, c.y, c.lags, c.horizon, nullptr, 0, &fr);
          }
          m.cost = Cost(c, m.loss, m.complexity);
        }
      });
    });
  }
  // Prune the front (prune.h): smaller equivalents of its members join the hall of fame.
  if (o.prune_front) {
    if (c.has_deadline) {
      pc.has_deadline = true;
      pc.deadline = hard_deadline;
    }
    const std::vector<Member> front = final_hof.ParetoFront();
    std::vector<internal::PruneResult> pruned(front.size());
    arena.execute([&] {
      ParallelFor(0, static_cast<int>(front.size()), [&](int k) {
        Rng rng(o.seed, kPruneStreamBase + static_cast<std::uint64_t>(k));
        pruned[k] = internal::PruneMember(pc, front[k], &rng);
      });
    });
    for (internal::PruneResult& r : pruned) {  // merged in front order: deterministic
      st.evaluations += r.evaluations;
      for (Member& m : r.candidates) {
        m.cost = Cost(c, m.loss, m.complexity);
        final_hof.Consider(m);
      }
    }
  }
  // Constants a hair off an integer (0.9999999999999998) are rounded where the loss holds,
  // so that exact laws read as they are written.
  // A snapped constant may make a node removable ((a + b) * 1): the simplified form joins the
  // hall of fame at its complexity when its loss holds.
  if (o.prune_front) {
    std::vector<Member> simpler;
    for (auto& slot : final_hof.mutable_slots()) {
      if (!slot || !internal::SnapConstants(pc, &*slot)) continue;
      slot->cost = Cost(c, slot->loss, slot->complexity);
      Member m;
      int cx = 0;
      if (c.tmpl) {
        m.parts = slot->parts;
        for (Expression& e : m.parts.subs) e = Simplify(e);
        if (!internal::ValidTemplate(c.sub_grammars, m.parts, o.maxsize, &cx) || cx >= slot->complexity) continue;
        m.expr = ExpandTemplate(*c.tmpl, m.parts);
      } else {
        m.expr = Simplify(slot->expr);
        if (!c.grammar.Valid(m.expr, o.maxsize, &cx) || cx >= slot->complexity) continue;
      }
      m.complexity = cx;
      m.loss = FullLoss(c, workers[0], m.expr);
      ++st.evaluations;
      if (!internal::LossHolds(pc, m.loss, slot->loss)) continue;
      m.cost = Cost(c, m.loss, m.complexity);
      m.birth = slot->birth;
      simpler.push_back(std::move(m));
    }
    for (const Member& m : simpler) final_hof.Consider(m);
  }
  result.front = final_hof.ParetoFront();
  SearchSummary& s = result.summary;
  s.status = status;
  s.iterations = st.iteration;
  s.evaluations = st.evaluations;
  s.seconds = seconds_since(t0);
  s.evaluations_per_second = s.seconds > 0 ? static_cast<double>(st.evaluations - evals_at_start) / s.seconds : 0;
  switch (status) {
    case SearchStatus::kCompleted: s.message = "completed " + std::to_string(o.niterations) + " iterations"; break;
    case SearchStatus::kTimeout: s.message = "stopped at timeout_in_seconds"; break;
    case SearchStatus::kMaxEvals: s.message = "stopped at max_evals"; break;
    case SearchStatus::kEarlyStop: s.message = "early_stop_condition met"; break;
    case SearchStatus::kInterrupted: s.message = "interrupted"; break;
    default: break;
  }
  report(true);
  return result;
}

}  // namespace srmpc::sr
