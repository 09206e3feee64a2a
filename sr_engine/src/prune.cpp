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

// Scores one pruned candidate of `m` (its expression and complexity set by the caller) and keeps
// it as `best` when it is the smallest candidate that keeps the loss (among equals, the lowest
// loss); every finite candidate joins out->candidates.
void ScoreCandidate(const PruneContext& c, const Member& m, Member cm,
                    BatchScratch<double>* scratch, std::vector<double>* buf, Member* best,
                    bool* found, PruneResult* out) {
  cm.loss = PruneLoss(c, cm.expr, scratch, buf);
  ++out->evaluations;
  if (!std::isfinite(cm.loss)) return;
  cm.cost = cm.loss;
  cm.birth = m.birth;
  if (LossHolds(c, cm.loss, m.loss) &&
      (!*found || cm.complexity < best->complexity ||
       (cm.complexity == best->complexity && cm.loss < best->loss))) {
    *best = cm;
    *found = true;
  }
  out->candidates.push_back(std::move(cm));
}

PruneResult PruneTemplateMember(const PruneContext& c, const Member& m, Rng* rng) {
  PruneResult out;
  const TemplateSpec& t = *c.tmpl;
  const ComplexityWeights& w = c.grammar->weights;
  BatchScratch<double> scratch;
  std::vector<double> buf;
  // The arguments of each sub-expression's first call: where a replaced subtree's mean is taken.
  std::vector<const std::vector<Expression>*> first_args(t.subs.size(), nullptr);
  for (const auto& call : t.calls) {
    if (!first_args[call.sub]) first_args[call.sub] = &call.args;
  }
  Member current = m;
  for (int step = 0; step < c.max_steps; ++step) {
    if (c.has_deadline && std::chrono::steady_clock::now() >= c.deadline) break;
    std::vector<TemplateParts> cands;
    for (std::size_t k = 0; k < current.parts.subs.size(); ++k) {
      const Expression& e = current.parts.subs[k];
      const int nargs = t.subs[k].arity;
      auto with = [&](Expression sub) {
        TemplateParts p = current.parts;
        p.subs[k] = std::move(sub);
        cands.push_back(std::move(p));
      };
      for (int i = 0; i < e.size(); ++i) {
        const Node& n = e.nodes[i];
        for (int a = 0; a < n.arity; ++a) {
          const int child = e.Child(i, a);
          with(Rebuild(e, i, [&](ExpressionBuilder& b) { b.CopySubtree(e, child); }));
        }
        if (n.op != Op::kConstant && !(n.arity == 0 && e.size() == 1)) {
          const Expression over_features = SubstituteArguments(Subtree(e, i), *first_args[k]);
          const double v = SubtreeMean(over_features, over_features.size() - 1, c.fit_x);
          with(Rebuild(e, i, [&](ExpressionBuilder& b) { b.Constant(v); }));
        }
        if (n.arity > 0) {
          for (int f = 0; f < nargs; ++f)
            with(Rebuild(e, i, [&](ExpressionBuilder& b) { b.Variable(f); }));
        }
      }
    }
    Member best;
    bool found = false;
    for (TemplateParts& cand : cands) {
      TemplateParts s = cand;
      for (Expression& e : s.subs) e = Simplify(e);
      if (TemplateComplexity(s, w) < TemplateComplexity(cand, w)) cand = std::move(s);
      int cx = 0;
      if (!ValidTemplate(*c.sub_grammars, cand, c.maxsize, &cx) || cx >= current.complexity)
        continue;
      if (NumFreeConstants(cand) > 0) {
        const FitSummary f = FitTemplateConstants(t, &cand, c.fit_x, c.fit_y, c.fit_options, rng);
        out.evaluations += f.evaluations;
      }
      Member cm;
      cm.expr = ExpandTemplate(t, cand);
      cm.parts = std::move(cand);
      cm.complexity = cx;
      ScoreCandidate(c, m, std::move(cm), &scratch, &buf, &best, &found, &out);
    }
    if (!found) break;
    current = std::move(best);
  }
  return out;
}

}  // namespace

PruneResult PruneMember(const PruneContext& c, const Member& m, Rng* rng) {
  if (!m.parts.empty() && c.tmpl) return PruneTemplateMember(c, m, rng);
  PruneResult out;
  const ComplexityWeights& w = c.grammar->weights;
  BatchScratch<double> scratch;
  std::vector<double> buf;
  Member current = m;
  for (int step = 0; step < c.max_steps; ++step) {
    if (c.has_deadline && std::chrono::steady_clock::now() >= c.deadline) break;
    const Expression& e = current.expr;
    // Candidates: each operator node replaced by each child and by each feature, each
    // non-constant subtree by a constant started at the subtree's mean.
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
      if (n.arity > 0) {
        for (int f = 0; f < c.grammar->num_features; ++f) {
          cands.push_back(Rebuild(e, i, [&](ExpressionBuilder& b) { b.Variable(f); }));
        }
      }
    }
    Member best;
    bool found = false;
    for (Expression& cand : cands) {
      Expression s = Simplify(cand);
      if (Complexity(s, w) < Complexity(cand, w)) cand = std::move(s);
      const int cx = Complexity(cand, w);
      if (cx >= current.complexity || !c.grammar->Valid(cand, c.maxsize)) continue;
      if (!cand.constants.empty()) {
        const FitSummary f = FitConstants(&cand, c.fit_x, c.fit_y, c.fit_options, rng);
        out.evaluations += f.evaluations;
      }
      Member cm;
      cm.expr = std::move(cand);
      cm.complexity = cx;
      ScoreCandidate(c, m, std::move(cm), &scratch, &buf, &best, &found, &out);
    }
    if (!found) break;
    current = std::move(best);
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

}  // namespace

bool SnapConstants(const PruneContext& c, Member* m) {
  if (!m->parts.empty() && c.tmpl) {
    // Templates: the free constants (sub-expressions' and parameters), all at once, else one by
    // one.
    const std::vector<double> free = FreeConstants(m->parts);
    if (free.empty()) return false;
    const double reference = m->loss;
    BatchScratch<double> scratch;
    std::vector<double> buf;
    auto try_values = [&](const std::vector<double>& v) {
      TemplateParts p = m->parts;
      SetFreeConstants(v, &p);
      Expression e = ExpandTemplate(*c.tmpl, p);
      const double loss = PruneLoss(c, e, &scratch, &buf);
      if (!std::isfinite(loss) || !LossHolds(c, loss, reference)) return false;
      m->parts = std::move(p);
      m->expr = std::move(e);
      m->loss = loss;
      return true;
    };
    std::vector<double> all = free;
    bool any = false;
    for (double& v : all) {
      const double r = Snapped(v);
      any |= r != v;
      v = r;
    }
    if (!any) return false;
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
  if (m->expr.constants.empty()) return false;
  const double reference = m->loss;
  BatchScratch<double> scratch;
  std::vector<double> buf;
  auto holds = [&](const Expression& e, double* loss) {
    *loss = PruneLoss(c, e, &scratch, &buf);
    return std::isfinite(*loss) && LossHolds(c, *loss, reference);
  };
  Expression all = m->expr;
  bool any = false;
  for (double& v : all.constants) {
    const double r = Snapped(v);
    any |= r != v;
    v = r;
  }
  if (!any) return false;
  double loss = 0;
  if (holds(all, &loss)) {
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
    if (holds(one, &loss)) {
      m->expr = std::move(one);
      m->loss = loss;
      changed = true;
    }
  }
  return changed;
}

}  // namespace srmpc::sr::internal
