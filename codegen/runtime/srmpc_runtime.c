/* The controller of the embedded RNMPC (docs/codegen.md), written against the library it
 * mirrors: the NARX predictor with exact sensitivities (narx/src/predictor.cpp), the offset-free
 * filter (rnmpc/src/offset_free_filter.cpp), the controller NLP (rnmpc/src/nmpc_problem.cpp),
 * the SQP as the controller sets it up (nlp/src/sqp_solver.cpp with MultiModelNmpc's options)
 * and the controller sample (rnmpc/src/nmpc.cpp). Each piece keeps the library's operations and
 * decisions in the library's order, so that the generated controller commands the same moves. */
#include <math.h>

#include "srmpc_qp.h"

#if defined(__SSE2__) && !defined(SRMPC_NO_SIMD)
#include <emmintrin.h>
#define SRMPC_SSE2 1
#endif

#define NM SRMPC_NUM_MODELS
#define NP SRMPC_NP
#define NC SRMPC_NC
#define NZ SRMPC_NZ

static double dmax(double a, double b) { return a > b ? a : b; }
static double dmin(double a, double b) { return a < b ? a : b; }

/* ---- the NARX predictor (physical units; the model works on scaled regressors) ---- */

/* Regressor i of model `m` scaled for its expression. */
static double scaled(const srmpc_regressor* r, double raw) { return (raw - r->offset) / r->scale; }

/* NarxModel::Evaluate */
static double model_value(const srmpc_model* m, const double* x) {
  double xs[SRMPC_MAX_REGRESSORS];
  int i;
  for (i = 0; i < m->num_regressors; ++i) xs[i] = scaled(&m->regressors[i], x[i]);
  return m->offset + m->scale * m->value(xs);
}

/* NarxModel::ValueAndGradient (gradient in physical units) */
static double model_value_grad(const srmpc_model* m, const double* x, double* g) {
  double xs[SRMPC_MAX_REGRESSORS], gs[SRMPC_MAX_REGRESSORS], v;
  int i;
  for (i = 0; i < m->num_regressors; ++i) xs[i] = scaled(&m->regressors[i], x[i]);
  v = m->grad(xs, gs);
  for (i = 0; i < m->num_regressors; ++i) g[i] = m->scale * gs[i] / m->regressors[i].scale;
  return m->offset + m->scale * v;
}

/* NarxPredictor::PredictOneStep for the applied input u (no state change). */
static int predict_one_step(const srmpc_ctrl* c, int p, const double u[2], double y[2]) {
  int o, ok = 1;
  for (o = 0; o < 2; ++o) {
    const srmpc_model* m = &srmpc_pairs[p].out[o];
    double x[SRMPC_MAX_REGRESSORS];
    int r;
    for (r = 0; r < m->num_regressors; ++r) {
      const srmpc_regressor* g = &m->regressors[r];
      x[r] = g->is_output ? c->y_hist[p][g->lag - 1][g->var]
                          : (g->lag == 0 ? u[g->var] : c->u_hist[p][g->lag - 1][g->var]);
    }
    y[o] = model_value(m, x);
    ok = ok && isfinite(y[o]);
  }
  return ok;
}

/* NarxPredictor::Push (the whole buffer shifts: rows beyond a pair's lags are never read) */
static void push_history(srmpc_ctrl* c, int p, const double u[2], const double y[2]) {
  int l, i;
  for (l = SRMPC_MAX_LAG - 1; l > 0; --l) {
    for (i = 0; i < 2; ++i) {
      c->y_hist[p][l][i] = c->y_hist[p][l - 1][i];
      c->u_hist[p][l][i] = c->u_hist[p][l - 1][i];
    }
  }
  for (i = 0; i < 2; ++i) {
    c->y_hist[p][0][i] = y[i];
    c->u_hist[p][0][i] = u[i];
  }
}

/* The regressors of model (p, o) at horizon step j from the inputs U and the predictions Y. */
static void horizon_regressors(const srmpc_ctrl* c, int p, const srmpc_model* m, int j, double* x) {
  int r;
  for (r = 0; r < m->num_regressors; ++r) {
    const srmpc_regressor* g = &m->regressors[r];
    if (g->is_output) {
      const int k = j + 1 - g->lag;
      x[r] = k >= 1 ? c->Y[p][k - 1][g->var] : c->y_hist[p][-k][g->var];
    } else {
      const int k = j - g->lag;
      x[r] = k >= 0 ? c->U[k][g->var] : c->u_hist[p][-k - 1][g->var];
    }
  }
}

/* NarxPredictor::Predict over the horizon for c->U: c->Y[p] and, with derivatives, the exact
 * dY/dU by forward sensitivities (row 2j + output, column 2i + input). */
static int predict(srmpc_ctrl* c, int p, int with_derivatives) {
  int j, o, r, col, ok = 1;
  if (with_derivatives) {
    for (j = 0; j < 2 * NP; ++j) {
      for (col = 0; col < 2 * NP; ++col) c->dYdU[p][j][col] = 0.0;
    }
  }
  for (j = 0; j < NP; ++j) {
    for (o = 0; o < 2; ++o) {
      const srmpc_model* m = &srmpc_pairs[p].out[o];
      double x[SRMPC_MAX_REGRESSORS], g[SRMPC_MAX_REGRESSORS], v;
      const int row = 2 * j + o;
      horizon_regressors(c, p, m, j, x);
      if (!with_derivatives) {
        v = model_value(m, x);
        c->Y[p][j][o] = v;
        ok = ok && isfinite(v);
        continue;
      }
      v = model_value_grad(m, x, g);
      c->Y[p][j][o] = v;
      ok = ok && isfinite(v);
      for (r = 0; r < m->num_regressors; ++r) {
        const srmpc_regressor* q = &m->regressors[r];
        if (q->is_output) {
          const int k = j + 1 - q->lag;
          int src, live;
          if (k < 1) continue;
          src = 2 * (k - 1) + q->var;
          live = 2 * k; /* row src depends on inputs 0..k-1 only */
          for (col = 0; col < live; ++col) c->dYdU[p][row][col] += g[r] * c->dYdU[p][src][col];
        } else {
          const int k = j - q->lag;
          if (k < 0) continue;
          c->dYdU[p][row][2 * k + q->var] += g[r];
        }
      }
    }
  }
  return ok;
}

/* ---- the controller NLP (NmpcProblem) ---- */

static int env_row(const srmpc_ctrl* c, int p, int j, int k) {
  return NZ + (p * NP + j) * c->rows_per_step + k;
}

static void constraint_offset(const srmpc_ctrl* c, int p, double e[2]) {
  const int src = srmpc_cfg.correction == 1 ? p : c->nominal;
  e[0] = srmpc_cfg.correction == 0 ? 0.0 : c->eta[src][0];
  e[1] = srmpc_cfg.correction == 0 ? 0.0 : c->eta[src][1];
}

/* U = u_base + bias + M z (inputs held after Nc); c(x) head = the commanded moves' sums. */
static void inputs_of(srmpc_ctrl* c, const double* z, double* flat) {
  int j, i, k;
  for (j = 0; j < NP; ++j) {
    for (i = 0; i < 2; ++i) {
      double acc = 0.0;
      for (k = 0; k <= (j < NC - 1 ? j : NC - 1); ++k) acc += z[2 * k + i];
      flat[2 * j + i] = acc;
      c->U[j][i] = c->u_base[i] + acc + c->bias[i];
    }
  }
}

/* G = dY/dU M: move i acts on every input from step i on (held after Nc). */
static void blocked_sensitivity(srmpc_ctrl* c, int p) {
  int row, i, in, j;
  for (row = 0; row < 2 * NP; ++row) {
    for (i = 0; i < NC; ++i) {
      for (in = 0; in < 2; ++in) {
        double acc = 0.0;
        for (j = i; j < NP; ++j) acc += c->dYdU[p][row][2 * j + in];
        c->G[p][row][2 * i + in] = acc;
      }
    }
  }
}

/* The envelope rows of model p (values, and Jacobian rows when asked). */
static void envelope_rows(srmpc_ctrl* c, int p, int with_derivatives, srmpc_eval* ev) {
  double* jac = ev->A + NZ * NZ;
  double e[2];
  int j, k, i;
  const int constrained = srmpc_cfg.constrained[p];
  constraint_offset(c, p, e);
  for (j = 0; j < NP; ++j) {
    const double H = c->Y[p][j][0] + e[0], qc = c->Y[p][j][1] + e[1];
    const double g[3] = {H - c->k_ut * qc * qc - c->backoff, c->k_dt * qc * qc - H - c->backoff,
                         c->H_max - H - c->backoff};
    for (k = 0; k < c->rows_per_step; ++k) ev->c[env_row(c, p, j, k)] = g[k];
    if (!with_derivatives || !constrained) continue;
    for (i = 0; i < NZ; ++i) {
      const double gH = c->G[p][2 * j][i], gq = c->G[p][2 * j + 1][i];
      jac[env_row(c, p, j, 0) * NZ + i] = gH - 2 * c->k_ut * qc * gq;
      jac[env_row(c, p, j, 1) * NZ + i] = 2 * c->k_dt * qc * gq - gH;
      if (c->rows_per_step == 3) jac[env_row(c, p, j, 2) * NZ + i] = -gH;
    }
  }
}

/* NmpcProblem::Evaluate plus the SQP's sanity check of the evaluation. */
static int evaluate(srmpc_ctrl* c, const double* z, int with_derivatives, srmpc_eval* ev) {
  const int m = NZ + c->m_env;
  double flat[2 * NP], res[2 * NP], wr[2 * NP];
  int p, j, i;
  inputs_of(c, z, flat);
  for (i = 0; i < NZ; ++i) ev->c[i] = flat[i];
  if (with_derivatives) { /* the QP's bound rows (identity), then the Jacobian */
    double* jac = ev->A + NZ * NZ;
    for (i = 0; i < NZ * NZ; ++i) ev->A[i] = (i / NZ) == (i % NZ) ? 1.0 : 0.0;
    for (i = 0; i < m * NZ; ++i) jac[i] = 0.0;
    for (j = 0; j < NZ; ++j) {
      for (i = 0; i <= j; ++i) jac[j * NZ + i] = (i % 2) == (j % 2) ? 1.0 : 0.0;
    }
  }
  for (p = 0; p < NM; ++p) {
    if (!srmpc_cfg.constrained[p] && p != c->nominal) {
      for (j = 0; j < NP * c->rows_per_step; ++j) ev->c[env_row(c, p, 0, 0) + j] = 0.0;
      continue;
    }
    if (!predict(c, p, with_derivatives) || !srmpc_all_finite(&c->Y[p][0][0], 2 * NP)) return 0;
    if (with_derivatives && !srmpc_all_finite(&c->dYdU[p][0][0], 4 * NP * NP)) return 0;
    if (with_derivatives) blocked_sensitivity(c, p);
    envelope_rows(c, p, with_derivatives, ev);
  }
  for (j = 0; j < NP; ++j) {
    for (i = 0; i < 2; ++i) {
      res[2 * j + i] = c->Y[c->nominal][j][i] + c->eta[c->nominal][i] - c->r[i];
      wr[2 * j + i] = srmpc_cfg.wy[i] * res[2 * j + i];
    }
  }
  ev->f = 0.0;
  for (i = 0; i < 2 * NP; ++i) ev->f += res[i] * wr[i];
  {
    double fz = 0.0;
    for (i = 0; i < NZ; ++i) fz += z[i] * (srmpc_cfg.wu[i % 2] * z[i]);
    ev->f += fz;
  }
  if (with_derivatives) {
    for (i = 0; i < NZ; ++i) {
      double acc = 0.0;
      for (j = 0; j < 2 * NP; ++j) acc += c->G[c->nominal][j][i] * wr[j];
      ev->grad[i] = 2 * (acc + srmpc_cfg.wu[i % 2] * z[i]);
    }
  }
  if (!isfinite(ev->f) || !srmpc_all_finite(ev->c, m)) return 0;
  return !with_derivatives ||
         (srmpc_all_finite(ev->grad, NZ) && srmpc_all_finite(ev->A + NZ * NZ, m * NZ));
}

/* The Gauss-Newton Hessian 2 (G'Wy G + Wu) of the nominal, times the QP's objective scale. */
static void qp_hessian(srmpc_ctrl* c) {
  double(*G)[NZ] = c->G[c->nominal];
  int a, b, j;
  for (a = 0; a < NZ; ++a) {
    for (b = 0; b < NZ; ++b) {
      double acc = 0.0;
      for (j = 0; j < 2 * NP; ++j) acc += G[j][a] * srmpc_cfg.wy[j % 2] * G[j][b];
      if (a == b) acc += srmpc_cfg.wu[a % 2];
      c->qP[a * NZ + b] = srmpc_cfg.objective_scale * (2 * acc);
    }
  }
}

/* ---- the SQP (SqpSolver with the controller's options) ---- */

#define INF_BOUND 1e20

static double row_violation(double a, double l, double u) {
  double v = 0.0;
  if (fabs(l) < INF_BOUND) v = dmax(v, l - a);
  if (fabs(u) < INF_BOUND) v = dmax(v, a - u);
  return v;
}

static double violation(const srmpc_ctrl* c, const double* x, const srmpc_eval* ev) {
  const int m = NZ + c->m_env;
  double v = 0.0;
  int i;
  for (i = 0; i < m; ++i) v = dmax(v, row_violation(ev->c[i], c->cl[i], c->cu[i]));
  for (i = 0; i < NZ; ++i) v = dmax(v, row_violation(x[i], c->xl[i], c->xu[i]));
  return v;
}

static double elastic_violation(const srmpc_ctrl* c, const srmpc_eval* ev) {
  double v = 0.0;
  int i;
  for (i = NZ; i < NZ + c->m_env; ++i) v += row_violation(ev->c[i], c->cl[i], c->cu[i]);
  return v;
}

static void set_bounds(srmpc_ctrl* c) {
  int j, i, p;
  for (j = 0; j < NC; ++j) {
    for (i = 0; i < 2; ++i) {
      c->xl[2 * j + i] = -srmpc_cfg.du_max[i];
      c->xu[2 * j + i] = srmpc_cfg.du_max[i];
      c->cl[2 * j + i] = srmpc_cfg.u_min[i] - c->u_base[i];
      c->cu[2 * j + i] = srmpc_cfg.u_max[i] - c->u_base[i];
    }
  }
  for (i = NZ; i < NZ + c->m_env; ++i) {
    c->cl[i] = 0.0;
    c->cu[i] = INFINITY;
  }
  for (p = 0; p < NM; ++p) {
    if (srmpc_cfg.constrained[p]) continue;
    for (j = 0; j < NP * c->rows_per_step; ++j) c->cl[env_row(c, p, 0, 0) + j] = -INFINITY;
  }
}

typedef struct {
  int status, iterations, qp_iterations, have_best, best_feasible, has_derivs;
  double mu, best_f, best_violation;
  srmpc_qp* solver; /* the QP that solved the last subproblem */
  int elastic;
} sqp_run;

/* The SQP statuses (SqpSolver::Status). */
enum {
  SQP_CONVERGED,
  SQP_ITERATION_LIMIT,
  SQP_INFEASIBLE,
  SQP_LINE_SEARCH_FAILED,
  SQP_QP_FAILED,
  SQP_EVALUATION_FAILED
};

static void remember_if_best(srmpc_ctrl* c, sqp_run* run) {
  const srmpc_eval* ev = &c->ev[c->ev_cur];
  const double v = violation(c, c->x, ev);
  const int feasible = v <= srmpc_cfg.feasibility_tolerance;
  int better = 1, i;
  if (run->have_best && feasible != run->best_feasible) {
    better = feasible;
  } else if (run->have_best) {
    better = feasible ? ev->f < run->best_f : v < run->best_violation;
  }
  if (!better) return;
  run->have_best = 1;
  for (i = 0; i < NZ; ++i) c->best_x[i] = c->x[i];
  run->best_f = ev->f;
  run->best_violation = v;
  run->best_feasible = feasible;
}

/* The QP subproblem at x, hot-started; in elastic mode when the linearization is infeasible.
 * Returns the solver that solved it, or 0. */
static srmpc_qp* solve_subproblem(srmpc_ctrl* c, sqp_run* run) {
  const srmpc_eval* ev = &c->ev[c->ev_cur];
  const int m = NZ + c->m_env, rows = NZ + m;
  const double sc = srmpc_cfg.objective_scale;
  int i, st, soft[SRMPC_ENV_ROWS_MAX];
  qp_hessian(c);
  for (i = 0; i < NZ; ++i) c->qq[i] = sc * ev->grad[i];
  for (i = 0; i < NZ; ++i) {
    c->ql[i] = c->xl[i] - c->x[i];
    c->qu[i] = c->xu[i] - c->x[i];
  }
  for (i = 0; i < m; ++i) {
    c->ql[NZ + i] = c->cl[i] - ev->c[i];
    c->qu[NZ + i] = c->cu[i] - ev->c[i];
  }
  run->elastic = 0;
  if (c->hard_m != m) {
    srmpc_qp_setup(&c->hard, NZ, rows, c->qP, c->qq, ev->A, c->ql, c->qu, 1e5, 0, 0);
    c->hard_m = m;
  } else {
    srmpc_qp_update_matrices(&c->hard, c->qP, ev->A);
    srmpc_qp_update_vectors(&c->hard, c->qq, c->ql, c->qu);
  }
  st = srmpc_qp_solve(&c->hard);
  run->qp_iterations += c->hard.iterations;
  if (st != SRMPC_QP_PRIMAL_INFEASIBLE || c->m_env == 0) {
    return SRMPC_QP_USABLE(st) ? &c->hard : 0;
  }
  for (i = 0; i < c->m_env; ++i) soft[i] = 2 * NZ + i;
  if (c->elastic_m != m) {
    srmpc_qp_setup(&c->elastic, NZ, rows, c->qP, c->qq, ev->A, c->ql, c->qu,
                   srmpc_cfg.elastic_weight * sc, soft, c->m_env);
    c->elastic_m = m;
  } else {
    srmpc_qp_update_matrices(&c->elastic, c->qP, ev->A);
    srmpc_qp_update_vectors(&c->elastic, c->qq, c->ql, c->qu);
  }
  st = srmpc_qp_solve(&c->elastic);
  run->qp_iterations += c->elastic.iterations;
  run->elastic = 1;
  ++c->elastic_qps;
  return SRMPC_QP_USABLE(st) ? &c->elastic : 0;
}

/* Armijo backtracking on the l1 merit along d; the accepted point is in x_try and the other
 * evaluation slot. Returns 1 when a step was accepted, with its length and merits. */
static int line_search(srmpc_ctrl* c, sqp_run* run, double* alpha_out, double* merit0,
                       double* merit, int* with_derivs) {
  const srmpc_eval* ev = &c->ev[c->ev_cur];
  srmpc_eval* trial = &c->ev[1 - c->ev_cur];
  const srmpc_qp* qp = run->solver;
  const double sum0 = elastic_violation(c, ev);
  double lin_sum = 0.0, D = 0.0, alpha = 1.0;
  int i, ls;
  *merit0 = ev->f + run->mu * sum0;
  if (run->elastic) {
    for (i = 0; i < qp->m; ++i) lin_sum += qp->sol_slack[i];
  }
  for (i = 0; i < NZ; ++i) D += ev->grad[i] * c->d[i];
  D += run->mu * (lin_sum - sum0);
  if (!(D < 0)) {
    double dPd = 0.0;
    int j;
    for (i = 0; i < NZ; ++i) {
      double acc = 0.0;
      for (j = 0; j < NZ; ++j) acc += c->qP[i * NZ + j] * c->d[j];
      dPd += c->d[i] * acc;
    }
    D = -fabs(dPd);
  }
  for (ls = 0; ls < srmpc_cfg.max_line_search; ++ls, alpha *= srmpc_cfg.backtrack) {
    const int want = ls == 0;
    int ok;
    for (i = 0; i < NZ; ++i) c->x_try[i] = c->x[i] + alpha * c->d[i];
    ok = evaluate(c, c->x_try, want, trial);
    if (ok && trial->f + run->mu * elastic_violation(c, trial) <=
                  *merit0 + srmpc_cfg.armijo * alpha * D) {
      *alpha_out = alpha;
      *merit = trial->f + run->mu * elastic_violation(c, trial);
      *with_derivs = want;
      return 1;
    }
    ++c->backtracks;
  }
  return 0;
}

/* One SQP iteration; 0 = stop (run->status set). */
static int sqp_iterate(srmpc_ctrl* c, sqp_run* run) {
  const double sc = srmpc_cfg.objective_scale;
  double step_norm = 0.0, alpha = 0.0, merit0 = 0.0, merit = 0.0;
  int i, with_derivs = 0;
  if (!run->has_derivs) {
    if (!evaluate(c, c->x, 1, &c->ev[c->ev_cur])) {
      run->status = SQP_EVALUATION_FAILED;
      return 0;
    }
    run->has_derivs = 1;
  }
  run->solver = solve_subproblem(c, run);
  ++run->iterations;
  if (!run->solver) {
    run->status = SQP_QP_FAILED;
    return 0;
  }
  for (i = 0; i < NZ; ++i) {
    c->d[i] = run->solver->sol_x[i];
    step_norm = dmax(step_norm, fabs(c->d[i] / srmpc_cfg.u_scale[i % 2]));
  }
  if (step_norm <= srmpc_cfg.step_tolerance) {
    run->status = violation(c, c->x, &c->ev[c->ev_cur]) <= srmpc_cfg.feasibility_tolerance
                      ? SQP_CONVERGED
                      : SQP_INFEASIBLE;
    return 0;
  }
  /* mu above the envelope rows' multipliers makes the QP step a descent direction */
  for (i = 0; i < c->m_env; ++i) {
    const double y = run->solver->sol_y[2 * NZ + i] / sc;
    run->mu = dmax(run->mu, srmpc_cfg.penalty_margin * fabs(y));
  }
  if (!line_search(c, run, &alpha, &merit0, &merit, &with_derivs)) {
    run->status = SQP_LINE_SEARCH_FAILED;
    return 0;
  }
  for (i = 0; i < NZ; ++i) c->x[i] = c->x_try[i];
  c->ev_cur = 1 - c->ev_cur;
  run->has_derivs = with_derivs;
  remember_if_best(c, run);
  if (alpha * step_norm <= srmpc_cfg.step_tolerance ||
      fabs(merit0 - merit) <= srmpc_cfg.merit_tolerance * dmax(1.0, fabs(merit0))) {
    run->status = SQP_CONVERGED;
    return 0;
  }
  return 1;
}

/* SqpSolver::Solve from c->x; the returned iterate (the best one) is left in c->x. */
static void sqp_solve(srmpc_ctrl* c, sqp_run* run) {
  int it, i, same = 1;
  run->status = SQP_ITERATION_LIMIT;
  run->iterations = run->qp_iterations = run->have_best = 0;
  set_bounds(c);
  if (!evaluate(c, c->x, 1, &c->ev[c->ev_cur])) {
    run->status = SQP_EVALUATION_FAILED;
    return;
  }
  run->has_derivs = 1;
  run->mu = srmpc_cfg.penalty_initial;
  remember_if_best(c, run);
  for (it = 0; it < srmpc_cfg.max_iterations && sqp_iterate(c, run); ++it) {
  }
  if (run->status == SQP_EVALUATION_FAILED && run->iterations == 0) return;
  for (i = 0; i < NZ; ++i) same = same && c->best_x[i] == c->x[i];
  if (run->have_best && !same) {
    for (i = 0; i < NZ; ++i) c->x[i] = c->best_x[i];
    evaluate(c, c->x, 0, &c->ev[c->ev_cur]);
  }
  if (run->status == SQP_CONVERGED &&
      !(violation(c, c->x, &c->ev[c->ev_cur]) <= srmpc_cfg.feasibility_tolerance)) {
    run->status = SQP_INFEASIBLE;
  }
}

/* ---- the controller sample (MultiModelNmpc::Step) ---- */

/* The last solution shifted by one sample, projected onto the rate limits and input bounds. */
static void shifted_guess(srmpc_ctrl* c) {
  double u_run[2];
  int j, i;
  for (i = 0; i < NZ; ++i) c->x[i] = 0.0;
  for (j = 0; j + 1 < NC; ++j) {
    for (i = 0; i < 2; ++i) c->x[2 * j + i] = c->z_prev[2 * j + 2 + i];
  }
  u_run[0] = c->u_base[0];
  u_run[1] = c->u_base[1];
  for (j = 0; j < NC; ++j) {
    for (i = 0; i < 2; ++i) {
      double dz = dmin(dmax(c->x[2 * j + i], -srmpc_cfg.du_max[i]), srmpc_cfg.du_max[i]);
      dz = dmin(dmax(u_run[i] + dz, srmpc_cfg.u_min[i]), srmpc_cfg.u_max[i]) - u_run[i];
      c->x[2 * j + i] = dz;
      u_run[i] += dz;
    }
  }
}

/* Every command inside the input box; a non-finite one holds `keep`, else the box centre. */
static double into_box(double v, int i, double keep) {
  const double lo = srmpc_cfg.u_min[i], hi = srmpc_cfg.u_max[i];
  if (!isfinite(v)) v = isfinite(keep) ? keep : 0.5 * (lo + hi);
  return dmin(dmax(v, lo), hi);
}

void srmpc_ctrl_init(srmpc_ctrl* c, const double u0[2], const double y0[2]) {
  int p, l, i;
  for (p = 0; p < NM; ++p) {
    for (l = 0; l < SRMPC_MAX_LAG; ++l) {
      for (i = 0; i < 2; ++i) {
        c->y_hist[p][l][i] = y0[i];
        c->u_hist[p][l][i] = u0[i];
      }
    }
    for (i = 0; i < 2; ++i) c->eta[p][i] = c->delta_eta[p][i] = 0.0;
  }
  for (i = 0; i < 2; ++i) c->u_prev[i] = c->applied[i] = u0[i];
  for (i = 0; i < NZ; ++i) c->z_prev[i] = 0.0;
  c->have_sp = 0;
  c->nominal = 0;
  c->fallback = 0;
  c->iterations = c->qp_iterations = c->elastic_qps = c->backtracks = 0;
  c->ev_cur = 0;
  c->hard_m = c->elastic_m = -1;
  c->hard.is_setup = c->elastic.is_setup = 0;
}

void srmpc_ctrl_set_applied(srmpc_ctrl* c, const double u_applied[2]) {
  c->applied[0] = u_applied[0];
  c->applied[1] = u_applied[1];
}

/* RNMPC_MZ: a new set-point re-schedules the nominal model to the zone that holds it. */
static void schedule(srmpc_ctrl* c, const double y_sp[2]) {
  int zone;
  if (c->have_sp && c->last_sp[0] == y_sp[0] && c->last_sp[1] == y_sp[1]) return;
  c->have_sp = 1;
  c->last_sp[0] = y_sp[0];
  c->last_sp[1] = y_sp[1];
  zone = srmpc_setpoint_zone(y_sp[0], y_sp[1]);
  if (zone >= 1 && zone <= 4 && srmpc_cfg.zone_model[zone] >= 0) {
    c->nominal = srmpc_cfg.zone_model[zone];
  }
}

/* The models and their offset-free filters see the new measurement. */
static void filter_update(srmpc_ctrl* c, const double y[2]) {
  int p, i;
  for (p = 0; p < NM; ++p) {
    double y_model[2];
    if (!predict_one_step(c, p, c->applied, y_model)) {
      y_model[0] = y[0];
      y_model[1] = y[1];
    }
    push_history(c, p, c->applied, y);
    for (i = 0; i < 2; ++i) {
      const double e_pri = y[i] - y_model[i] - c->eta[p][i];
      c->delta_eta[p][i] = srmpc_cfg.omega * c->delta_eta[p][i] + (1 - srmpc_cfg.omega) * e_pri;
      c->eta[p][i] += srmpc_cfg.K * c->delta_eta[p][i];
    }
  }
}

static int step_code(int sqp_status) {
  switch (sqp_status) {
    case SQP_CONVERGED:
      return SRMPC_STEP_CONVERGED;
    case SQP_ITERATION_LIMIT:
      return SRMPC_STEP_ITERATION_LIMIT;
    case SQP_INFEASIBLE:
      return SRMPC_STEP_INFEASIBLE;
    case SQP_LINE_SEARCH_FAILED:
      return SRMPC_STEP_LINE_SEARCH_FAILED;
    case SQP_EVALUATION_FAILED:
      return SRMPC_STEP_PREDICTION_FAILED;
    default:
      return SRMPC_STEP_QP_FAILED;
  }
}

int srmpc_ctrl_step(srmpc_ctrl* c, const double y_meas[2], const double y_sp[2],
                    const srmpc_envelope* env, double u_out[2]) {
  sqp_run run;
  int i, fallback;
  c->elastic_qps = c->backtracks = 0;
  if (srmpc_cfg.zone_model[1] >= 0 || srmpc_cfg.zone_model[4] >= 0) schedule(c, y_sp);
  filter_update(c, y_meas);
  for (i = 0; i < 2; ++i) {
    c->bias[i] = c->applied[i] - c->u_prev[i];
    c->u_base[i] = c->u_prev[i];
    c->r[i] = y_sp[i];
  }
  c->k_dt = env->k_dt;
  c->k_ut = env->k_ut;
  c->H_max = env->H_max_m;
  c->backoff = srmpc_cfg.backoff_m;
  c->rows_per_step = env->H_max_m > 0 ? 3 : 2;
  c->m_env = NM * NP * c->rows_per_step;
  shifted_guess(c);
  sqp_solve(c, &run);
  if (run.status == SQP_EVALUATION_FAILED && run.iterations == 0) {
    for (i = 0; i < NZ; ++i) c->x[i] = 0.0; /* from zero moves when the guess cannot be evaluated */
    sqp_solve(c, &run);
  }
  c->iterations = run.iterations;
  c->qp_iterations = run.qp_iterations;
  fallback = (run.status == SQP_EVALUATION_FAILED && run.iterations == 0) ||
             (run.status == SQP_QP_FAILED && run.iterations <= 1);
  c->fallback = fallback;
  if (fallback) {
    for (i = 0; i < NZ; ++i) c->z_prev[i] = 0.0;
    for (i = 0; i < 2; ++i) c->u_prev[i] = into_box(c->u_prev[i], i, c->u_prev[i]);
  } else {
    for (i = 0; i < NZ; ++i) c->z_prev[i] = c->x[i];
    for (i = 0; i < 2; ++i) {
      const double u = dmin(dmax(c->u_base[i] + c->x[i], srmpc_cfg.u_min[i]), srmpc_cfg.u_max[i]);
      c->u_prev[i] = into_box(u, i, c->u_prev[i]);
    }
  }
  for (i = 0; i < 2; ++i) u_out[i] = c->applied[i] = c->u_prev[i];
  return step_code(run.status);
}
