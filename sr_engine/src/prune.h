// Front pruning: after the search, each Pareto-front member is shrunk greedily while its loss
// stays as good — a subtree is replaced by one of its children or by a fresh constant, the
// constants are refitted, and the smallest candidate that keeps the loss is taken as the next
// starting point. Every candidate is offered to the hall of fame at its own complexity.
//
// Why: evolution often reaches an exact law in a bloated form, e.g.
// log((x + x + 2) * (0.25 * (2 + x * (x + x)))) for log((x + 1) * (x * x + 1)), and an early stop
// (or the time limit) ends the run before mutations find the compact form. Algebraic
// simplification cannot see these (they need the constants to change together); a refit can.
// The work is bounded (at most `max_steps` greedy steps per member), so a run without a time
// limit stays deterministic.
#pragma once

#include <algorithm>
#include <chrono>
#include <vector>

#include "srmpc/common/random.h"
#include "srmpc/sr_engine/constant_fitter.h"
#include "srmpc/sr_engine/interpreter.h"
#include "srmpc/sr_engine/search.h"

#include "mutation.h"

namespace srmpc::sr::internal {

struct PruneContext {
  const Grammar* grammar = nullptr;
  int maxsize = 30;
  DataView x;  // all training rows: candidates are judged on the full loss
  const double* y = nullptr;
  DataView fit_x;  // rows for the constant fits (subsampled when large)
  const double* fit_y = nullptr;
  ConstantFitOptions fit_options;
  double loss_floor = 0;    // losses below this count as exact (equal)
  double tolerance = 1e-9;  // a candidate "keeps" the loss within this relative tolerance
  int max_steps = 30;       // greedy steps per member
  bool has_deadline = false;
  std::chrono::steady_clock::time_point deadline;
  // Templates: members with parts are pruned sub-expression by sub-expression (each node of
  // each sub-expression, with that sub-expression's grammar); the constants of all of them and
  // the parameters are refitted together.
  const TemplateSpec* tmpl = nullptr;
  const std::vector<Grammar>* sub_grammars = nullptr;
  // loss_horizon > 1: losses are free-run MSEs with these feedback features (free_run.h).
  int horizon = 1;
  const std::vector<int>* lags = nullptr;
};

// The loss on all rows of the context (one-step MSE, or the free-run MSE).
double PruneLoss(const PruneContext& c, const Expression& e, BatchScratch<double>* scratch,
                 std::vector<double>* buf);

// True when `loss` is as good as `reference` in the pruning's sense: within c.tolerance
// (relative), losses below c.loss_floor counting as equal. NaN is never as good.
inline bool LossHolds(const PruneContext& c, double loss, double reference) {
  return std::max(loss, c.loss_floor) <= std::max(reference, c.loss_floor) * (1 + c.tolerance);
}

struct PruneResult {
  std::vector<Member> candidates;  // every finite candidate evaluated, to offer to the HOF
  long long evaluations = 0;
};

// Prunes one member. `rng` drives the constant fits' restarts.
PruneResult PruneMember(const PruneContext& c, const Member& m, Rng* rng);

// Rounds constants that are within 1e-9 (relative) of an integer or a half-integer, e.g. the
// 0.9999999999999998 a least-squares fit leaves where the law has 1, when the loss on all rows
// holds (as in PruneMember: within c.tolerance, losses below c.loss_floor equal). All constants
// at once first, else one at a time. Returns true when m->expr (and m->loss) changed; the
// complexity does not change.
bool SnapConstants(const PruneContext& c, Member* m);

}  // namespace srmpc::sr::internal
