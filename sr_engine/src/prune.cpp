#include "prune.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "srmpc/sr_engine/free_run.h"
#include "srmpc/sr_engine/simplify.h"

namespace srmpc::sr::internal {

double PruneLoss(const PruneContext& c, const Expression& e, BatchScratch<double>* scratch,
                 std::vector<double>* buf) {
  if (c.horizon > 1) {
    FreeRunScratch fr;
    return FreeRunMse(e, c.x, c.y, *c.lags, c.horizon, nullptr, 0, &fr);
  }
  return MeanSquaredError(e, c.x, c.y, scratch, buf);
}

namespace {

// Mean of the subtree's values (a good start for the constant that replaces it), 1 when it
// cannot be evaluated.
double SubtreeMean(const Expression& e, int i, const DataView& x) {
  std::vector<double> v;
  if (!Evaluate(Subtree(e, i), x, &v) || v.empty()) return 1.0;
  double s = 0;
  for (double a : v) s += a;
  const double mean = s / static_cast<double>(v.size());
  return std::isfinite(mean) ? mean : 1.0;
}

// The buffers the loss evaluations of one pruning run reuse, and the best candidate of the
// current greedy step.
struct PruneStep {
  BatchScratch<double> scratch;
  std::vector<double> buf;
  Member best;
  bool found = false;
};

// Scores one pruned candidate of `m` (its expression and complexity set by the caller) and keeps
// it as step->best when it is the smallest candidate that keeps the loss (among equals, the
// lowest loss); every finite candidate joins out->candidates.
void ScoreCandidate(const PruneContext& c, const Member& m, Member cm, PruneStep* step,
                    PruneResult* out) {
  cm.loss = PruneLoss(c, cm.expr, &step->scratch, &step->buf);
  ++out->evaluations;
  if (!std::isfinite(cm.loss)) return;
  cm.cost = cm.loss;
  cm.birth = m.birth;
  const Member& best = step->best;
  if (LossHolds(c, cm.loss, m.loss) &&
      (!step->found || cm.complexity < best.complexity ||
       (cm.complexity == best.complexity && cm.loss < best.loss))) {
    step->best = cm;
    step->found = true;
  }
  out->candidates.push_back(std::move(cm));
}

bool PastDeadline(const PruneContext& c) {
  return c.has_deadline && std::chrono::steady_clock::now() >= c.deadline;
}

// The candidates of one template step for sub-expression `sub` of `parts`: each operator node
// replaced by each child and by each argument, each non-constant subtree by a constant started
// at the subtree's mean over the sub-expression's first call (`first_call_args`, dereferenced
// only for such a subtree).
void AddTemplateSubCandidates(const PruneContext& c, const TemplateParts& parts, std::size_t sub,
                              const std::vector<Expression>* first_call_args,
                              std::vector<TemplateParts>* cands) {
  const Expression& e = parts.subs[sub];
  const int nargs = c.tmpl->subs[sub].arity;
  auto add_with_sub = [&](Expression replacement) {
    TemplateParts p = parts;
    p.subs[sub] = std::move(replacement);
    cands->push_back(std::move(p));
  };
  for (int i = 0; i < e.size(); ++i) {
    const Node& n = e.nodes[i];
    for (int a = 0; a < n.arity; ++a) {
      const int child = e.Child(i, a);
      add_with_sub(Rebuild(e, i, [&](ExpressionBuilder& b) { b.CopySubtree(e, child); }));
    }
    if (n.op != Op::kConstant && !(n.arity == 0 && e.size() == 1)) {
      const Expression over_features = SubstituteArguments(Subtree(e, i), *first_call_args);
      const double v = SubtreeMean(over_features, over_features.size() - 1, c.fit_x);
      add_with_sub(Rebuild(e, i, [&](ExpressionBuilder& b) { b.Constant(v); }));
    }
    if (n.arity == 0) continue;
    for (int f = 0; f < nargs; ++f)
      add_with_sub(Rebuild(e, i, [&](ExpressionBuilder& b) { b.Variable(f); }));
  }
}

// Simplifies, validates, refits and scores each template candidate against `current`.
void ScoreTemplateCandidates(const PruneContext& c, const Member& m, const Member& current,
                             std::vector<TemplateParts>* cands, Rng* rng, PruneStep* step,
                             PruneResult* out) {
  const ComplexityWeights& w = c.grammar->weights;
  for (TemplateParts& cand : *cands) {
    TemplateParts simplified = cand;
    for (Expression& e : simplified.subs) e = Simplify(e);
    if (TemplateComplexity(simplified, w) < TemplateComplexity(cand, w))
      cand = std::move(simplified);
    int cx = 0;
    if (!ValidTemplate(*c.sub_grammars, cand, c.maxsize, &cx) || cx >= current.complexity) continue;
    if (NumFreeConstants(cand) > 0) {
      const FitSummary f =
          FitTemplateConstants(*c.tmpl, c.fit_x, c.fit_y, c.fit_options, rng, &cand);
      out->evaluations += f.evaluations;
    }
    Member cm;
    cm.expr = ExpandTemplate(*c.tmpl, cand);
    cm.parts = std::move(cand);
    cm.complexity = cx;
    ScoreCandidate(c, m, std::move(cm), step, out);
  }
}

PruneResult PruneTemplateMember(const PruneContext& c, const Member& m, Rng* rng) {
  PruneResult out;
  const TemplateSpec& t = *c.tmpl;
  // The arguments of each sub-expression's first call: where a replaced subtree's mean is taken.
  std::vector<const std::vector<Expression>*> first_args(t.subs.size(), nullptr);
  for (const auto& call : t.calls) {
    if (!first_args[call.sub]) first_args[call.sub] = &call.args;
  }
  PruneStep step;
  Member current = m;
  for (int iteration = 0; iteration < c.max_steps; ++iteration) {
    if (PastDeadline(c)) break;
    std::vector<TemplateParts> cands;
    for (std::size_t k = 0; k < current.parts.subs.size(); ++k)
      AddTemplateSubCandidates(c, current.parts, k, first_args[k], &cands);
    step.best = Member();
    step.found = false;
    ScoreTemplateCandidates(c, m, current, &cands, rng, &step, &out);
    if (!step.found) break;
    current = std::move(step.best);
  }
  return out;
}

// The candidates of one step: each operator node replaced by each child and by each feature,
// each non-constant subtree by a constant started at the subtree's mean.
std::vector<Expression> PruneCandidates(const PruneContext& c, const Expression& e) {
  std::vector<Expression> cands;
  for (int i = 0; i < e.size(); ++i) {
    const Node& n = e.nodes[i];
    for (int k = 0; k < n.arity; ++k) {
      const int child = e.Child(i, k);
      cands.push_back(Rebuild(e, i, [&](ExpressionBuilder& b) { b.CopySubtree(e, child); }));
    }
    if (n.op != Op::kConstant && !(n.arity == 0 && e.size() == 1)) {
      const double v = SubtreeMean(e, i, c.fit_x);
      cands.push_back(Rebuild(e, i, [&](ExpressionBuilder& b) { b.Constant(v); }));
    }
    // An operator subtree that is one feature in disguise (e.g. square(h / sqrt(h)) = h).
    if (n.arity == 0) continue;
    for (int f = 0; f < c.grammar->num_features; ++f)
      cands.push_back(Rebuild(e, i, [&](ExpressionBuilder& b) { b.Variable(f); }));
  }
  return cands;
}

// Simplifies, validates, refits and scores each candidate against `current`.
void ScoreCandidates(const PruneContext& c, const Member& m, const Member& current,
                     std::vector<Expression>* cands, Rng* rng, PruneStep* step, PruneResult* out) {
  const ComplexityWeights& w = c.grammar->weights;
  for (Expression& cand : *cands) {
    Expression simplified = Simplify(cand);
    if (Complexity(simplified, w) < Complexity(cand, w)) cand = std::move(simplified);
    const int cx = Complexity(cand, w);
    if (cx >= current.complexity || !c.grammar->Valid(cand, c.maxsize)) continue;
    if (!cand.constants.empty()) {
      const FitSummary f = FitConstants(c.fit_x, c.fit_y, c.fit_options, rng, &cand);
      out->evaluations += f.evaluations;
    }
    Member cm;
    cm.expr = std::move(cand);
    cm.complexity = cx;
    ScoreCandidate(c, m, std::move(cm), step, out);
  }
}

}  // namespace

PruneResult PruneMember(const PruneContext& c, const Member& m, Rng* rng) {
  if (!m.parts.empty() && c.tmpl) return PruneTemplateMember(c, m, rng);
  PruneResult out;
  PruneStep step;
  Member current = m;
  for (int iteration = 0; iteration < c.max_steps; ++iteration) {
    if (PastDeadline(c)) break;
    std::vector<Expression> cands = PruneCandidates(c, current.expr);
    step.best = Member();
    step.found = false;
    ScoreCandidates(c, m, current, &cands, rng, &step, &out);
    if (!step.found) break;
    current = std::move(step.best);
  }
  return out;
}

namespace {

// The nearest integer or half-integer when v is within 1e-9 (relative) of it, else v.
double Snapped(double v) {
  for (double k : {1.0, 2.0}) {
    const double r = std::round(v * k) / k;
    if (r != v && std::abs(v - r) <= 1e-9 * std::max(1.0, std::abs(v))) return r;
  }
  return v;
}

// Snaps every value in place; true when any changed.
bool SnapAll(std::vector<double>* values) {
  bool any = false;
  for (double& v : *values) {
    const double r = Snapped(v);
    any |= r != v;
    v = r;
  }
  return any;
}

// Loss evaluations of one snapping: the member's loss before (the reference every trial must
// keep) and the reused buffers.
struct SnapTrial {
  const PruneContext& context;
  double reference;
  BatchScratch<double> scratch;
  std::vector<double> buf;

  // Sets *loss to e's loss; true when it is finite and keeps the reference.
  bool Holds(const Expression& e, double* loss) {
    *loss = PruneLoss(context, e, &scratch, &buf);
    return std::isfinite(*loss) && LossHolds(context, *loss, reference);
  }
};

// Templates: the free constants (sub-expressions' and parameters), all at once, else one by one.
bool SnapTemplateConstants(const PruneContext& c, Member* m) {
  const std::vector<double> free = FreeConstants(m->parts);
  if (free.empty()) return false;
  SnapTrial trial{c, m->loss, {}, {}};
  auto try_values = [&](const std::vector<double>& values) {
    TemplateParts p = m->parts;
    SetFreeConstants(values, &p);
    Expression e = ExpandTemplate(*c.tmpl, p);
    double loss = 0;
    if (!trial.Holds(e, &loss)) return false;
    m->parts = std::move(p);
    m->expr = std::move(e);
    m->loss = loss;
    return true;
  };
  std::vector<double> all = free;
  if (!SnapAll(&all)) return false;
  if (try_values(all)) return true;
  bool changed = false;
  for (std::size_t k = 0; k < free.size(); ++k) {
    std::vector<double> one = FreeConstants(m->parts);
    const double r = Snapped(one[k]);
    if (r == one[k]) continue;
    one[k] = r;
    changed |= try_values(one);
  }
  return changed;
}

bool SnapExpressionConstants(const PruneContext& c, Member* m) {
  if (m->expr.constants.empty()) return false;
  SnapTrial trial{c, m->loss, {}, {}};
  Expression all = m->expr;
  if (!SnapAll(&all.constants)) return false;
  double loss = 0;
  if (trial.Holds(all, &loss)) {
    m->expr = std::move(all);
    m->loss = loss;
    return true;
  }
  bool changed = false;
  for (std::size_t k = 0; k < m->expr.constants.size(); ++k) {
    const double r = Snapped(m->expr.constants[k]);
    if (r == m->expr.constants[k]) continue;
    Expression one = m->expr;
    one.constants[k] = r;
    if (trial.Holds(one, &loss)) {
      m->expr = std::move(one);
      m->loss = loss;
      changed = true;
    }
  }
  return changed;
}

}  // namespace

bool SnapConstants(const PruneContext& c, Member* m) {
  if (!m->parts.empty() && c.tmpl) return SnapTemplateConstants(c, m);
  return SnapExpressionConstants(c, m);
}

}  // namespace srmpc::sr::internal
