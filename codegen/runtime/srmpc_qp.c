/* The dense QP solver of srmpc::qp (qp/src/solver.cpp, scaling.cpp, dual_active_set.cpp)
 * written out in C99 for the embedded controller: the same internal elastic problem, Ruiz
 * equilibration, convexity decision, Goldfarb-Idnani dual active-set kernel with its warm
 * start, proximal loop and certificates, step by step in the library's order. No wall-clock
 * limit (the library's is 30 s and never binds; an embedded caller bounds the iterations). */
#include <math.h>

#include "srmpc_qp.h"

/* SSE2 (every x86-64 target) takes the equilibration sweeps two entries at a time; the result
 * is the scalar code's bit for bit (elementwise products and maxima of absolute values). */
#if defined(__SSE2__) && !defined(SRMPC_NO_SIMD)
#include <emmintrin.h>
#define SRMPC_SSE2 1
#endif

#define N_MAX SRMPC_QP_N_MAX
#define M_MAX SRMPC_QP_M_MAX

enum { SIDE_NONE = 0, SIDE_LOWER = -1, SIDE_UPPER = 1, SIDE_EQ = 2 };
enum { K_OPTIMAL, K_INFEASIBLE, K_ITERATION_LIMIT, K_NUMERICAL };

static double dmax(double a, double b) { return a > b ? a : b; }
static double dmin(double a, double b) { return a < b ? a : b; }

/* ---- dense helpers (row-major unless stated) ---- */

static double norm_inf(const double* v, int n) {
  double m = 0.0;
  int i;
  for (i = 0; i < n; ++i) m = dmax(m, fabs(v[i]));
  return m;
}

/* Every entry finite. With SSE2 two at a time: x - x == 0 holds exactly for a finite x (inf and
 * NaN give NaN), the same answer as isfinite. */
int srmpc_all_finite(const double* v, int n) {
  int i = 0;
#ifdef SRMPC_SSE2
  {
    __m128d ok = _mm_castsi128_pd(_mm_set1_epi32(-1));
    for (; i + 1 < n; i += 2) {
      const __m128d x = _mm_loadu_pd(v + i);
      ok = _mm_and_pd(ok, _mm_cmpeq_pd(_mm_sub_pd(x, x), _mm_setzero_pd()));
    }
    if (_mm_movemask_pd(ok) != 3) return 0;
  }
#endif
  for (; i < n; ++i) {
    if (!isfinite(v[i])) return 0;
  }
  return 1;
}

/* The first row t from which every row of H is zero left of its diagonal (the elastic QP's slack
 * block: H is block diagonal with a diagonal tail). */
static int diagonal_tail(const double* H, int n) {
  int t = n, j;
  while (t > 0) {
    const double* row = H + (t - 1) * n;
    for (j = 0; j < t - 1 && row[j] == 0.0; ++j) {
    }
    if (j < t - 1) break;
    --t;
  }
  return t;
}

/* Cholesky H = L L' (L row-major lower, n x n); 0 when H is not positive definite. Rows from
 * `tail` on hold only their diagonal (diagonal_tail): their L is the square root of it, which
 * is what the dense algorithm computes there (every product it would subtract is an exact 0). */
static int cholesky(const double* H, int n, int tail, double* L) {
  int i, j, k;
  for (i = 0; i < n * n; ++i) L[i] = 0.0;
  for (i = 0; i < tail; ++i) {
    for (j = 0; j <= i; ++j) L[i * n + j] = H[i * n + j];
  }
  for (k = 0; k < tail; ++k) {
    double x = L[k * n + k];
    for (j = 0; j < k; ++j) x -= L[k * n + j] * L[k * n + j];
    if (!(x > 0.0)) return 0;
    x = sqrt(x);
    L[k * n + k] = x;
    for (i = k + 1; i < tail; ++i) {
      double v = L[i * n + k];
      for (j = 0; j < k; ++j) v -= L[i * n + j] * L[k * n + j];
      L[i * n + k] = v / x;
    }
  }
  for (k = tail; k < n; ++k) {
    const double x = H[k * n + k];
    if (!(x > 0.0)) return 0;
    L[k * n + k] = sqrt(x);
  }
  return 1;
}

/* Eigenvalue range of a symmetric matrix by cyclic Jacobi rotations; only the columns that are
 * not exactly zero take part (a zero column adds the eigenvalue 0), so the elastic QP's slack
 * block costs nothing. */
static void eigen_range(const double* P, int n, double* work, int* idx, double* lmin,
                        double* lmax) {
  int i, j, p, q, sweep, nz = 0, zero_cols = 0;
  for (j = 0; j < n; ++j) {
    int zero = 1;
    for (i = 0; i < n; ++i) {
      if (P[i * n + j] != 0.0) zero = 0;
    }
    if (zero) {
      ++zero_cols;
    } else {
      idx[nz++] = j;
    }
  }
  for (i = 0; i < nz; ++i) {
    for (j = 0; j < nz; ++j) work[i * nz + j] = P[idx[i] * n + idx[j]];
  }
  for (sweep = 0; sweep < 100; ++sweep) {
    double off = 0.0, diag = 0.0;
    for (p = 0; p < nz; ++p) {
      diag += work[p * nz + p] * work[p * nz + p];
      for (q = p + 1; q < nz; ++q) off += work[p * nz + q] * work[p * nz + q];
    }
    if (off <= 1e-30 * diag || off == 0.0) break;
    for (p = 0; p < nz; ++p) {
      for (q = p + 1; q < nz; ++q) {
        const double apq = work[p * nz + q];
        double theta, t, cs, sn;
        int r;
        if (apq == 0.0) continue;
        theta = (work[q * nz + q] - work[p * nz + p]) / (2.0 * apq);
        t = (theta >= 0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(theta * theta + 1.0));
        cs = 1.0 / sqrt(t * t + 1.0);
        sn = t * cs;
        for (r = 0; r < nz; ++r) {
          const double arp = work[r * nz + p], arq = work[r * nz + q];
          work[r * nz + p] = cs * arp - sn * arq;
          work[r * nz + q] = sn * arp + cs * arq;
        }
        for (r = 0; r < nz; ++r) {
          const double apr = work[p * nz + r], aqr = work[q * nz + r];
          work[p * nz + r] = cs * apr - sn * aqr;
          work[q * nz + r] = sn * apr + cs * aqr;
        }
      }
    }
  }
  *lmin = zero_cols > 0 ? 0.0 : INFINITY;
  *lmax = zero_cols > 0 ? 0.0 : -INFINITY;
  for (i = 0; i < nz; ++i) {
    *lmin = dmin(*lmin, work[i * nz + i]);
    *lmax = dmax(*lmax, work[i * nz + i]);
  }
  if (n == 0) *lmin = *lmax = 0.0;
}

/* ---- the dual active-set kernel (dual_active_set.cpp) ---- */

#define JCOL(s, j) ((s)->J + (j) * (s)->ni)
#define RAT(s, i, j) ((s)->R[(j) * (s)->ni + (i)])

static void rotate_columns(double* a, double* b, int rows, double c, double s) {
  int i;
  for (i = 0; i < rows; ++i) {
    const double ai = a[i], bi = b[i];
    a[i] = c * ai + s * bi;
    b[i] = -s * ai + c * bi;
  }
}

static void k_clear(srmpc_qp* s) {
  int i;
  for (i = 0; i < s->ni * s->ni; ++i) s->J[i] = s->J0[i];
  s->k = 0;
  for (i = 0; i < s->mi; ++i) s->row_state[i] = SIDE_NONE;
}

/* H = L L', J0 = L^-T (column-major), working set emptied. */
static int k_factorize(srmpc_qp* s) {
  const int n = s->ni;
  int i, j, col;
  const int tail = diagonal_tail(s->H, n);
  if (!cholesky(s->H, n, tail, s->L)) return 0;
  /* L' J0 = I: back substitution column by column (J0 upper triangular); with L block diagonal
   * (leading block, diagonal tail) the other entries are exact zeros in the dense algorithm too. */
  for (i = 0; i < n * n; ++i) s->J0[i] = 0.0;
  for (col = 0; col < tail; ++col) {
    double* x = s->J0 + col * n;
    for (i = tail - 1; i >= 0; --i) {
      double v = i == col ? 1.0 : 0.0;
      for (j = i + 1; j < tail; ++j) v -= s->L[j * n + i] * x[j];
      x[i] = v / s->L[i * n + i];
    }
  }
  for (col = tail; col < n; ++col) s->J0[col * n + col] = 1.0 / s->L[col * n + col];
  if (!srmpc_all_finite(s->J0, n * n)) return 0;
  k_clear(s);
  return 1;
}

static void k_normal(const srmpc_qp* s, int row, int side, double* np) {
  const double* a = s->As + row * s->ni;
  int i;
  for (i = 0; i < s->ni; ++i) np[i] = 0.0;
  for (i = s->row_lo[row]; i < s->row_hi[row]; ++i) np[i] = side == SIDE_UPPER ? -a[i] : a[i];
  for (i = s->row_lo2[row]; i < s->row_hi2[row]; ++i) np[i] = side == SIDE_UPPER ? -a[i] : a[i];
}

static double k_rhs(const srmpc_qp* s, int row, int side) {
  return side == SIDE_UPPER ? -s->us[row] : s->ls[row];
}

/* d = J' np */
static void k_jt(srmpc_qp* s, const double* v, double* out) {
  int i, j;
  for (j = 0; j < s->ni; ++j) {
    const double* col = JCOL(s, j);
    double acc = 0.0;
    for (i = 0; i < s->ni; ++i) acc += col[i] * v[i];
    out[j] = acc;
  }
}

/* d = J' np for the normal of `row`: only the row's spans of np are nonzero, and leaving out
 * exact zero terms changes no sum. */
static void k_jt_normal(srmpc_qp* s, int row, const double* np, double* out) {
  const int lo = s->row_lo[row], hi = s->row_hi[row], lo2 = s->row_lo2[row], hi2 = s->row_hi2[row];
  int i, j;
  for (j = 0; j < s->ni; ++j) {
    const double* col = JCOL(s, j);
    double acc = 0.0;
    for (i = lo; i < hi; ++i) acc += col[i] * np[i];
    for (i = lo2; i < hi2; ++i) acc += col[i] * np[i];
    out[j] = acc;
  }
}

static int k_add_from_d(srmpc_qp* s, int row, int side, double multiplier, double normal_norm) {
  const int n = s->ni;
  int j;
  if (s->k >= n) return 0;
  for (j = n - 1; j > s->k; --j) {
    const double a = s->d[j - 1], b = s->d[j];
    double h, c, sn;
    if (b == 0.0) continue;
    h = sqrt(a * a + b * b);
    c = a / h;
    sn = b / h;
    s->d[j - 1] = h;
    s->d[j] = 0.0;
    rotate_columns(JCOL(s, j - 1), JCOL(s, j), n, c, sn);
  }
  if (fabs(s->d[s->k]) <= srmpc_cfg.qp_eps_zero * dmax(1.0, normal_norm)) return 0;
  for (j = 0; j <= s->k; ++j) RAT(s, j, s->k) = s->d[j];
  s->act_row[s->k] = row;
  s->act_side[s->k] = (signed char)side;
  s->mult[s->k] = multiplier;
  s->row_state[row] = (signed char)side;
  ++s->k;
  return 1;
}

static void k_drop(srmpc_qp* s, int pos) {
  const int n = s->ni;
  int i, j, col;
  s->row_state[s->act_row[pos]] = SIDE_NONE;
  for (j = pos; j + 1 < s->k; ++j) {
    for (i = 0; i < j + 2; ++i) RAT(s, i, j) = RAT(s, i, j + 1);
    s->act_row[j] = s->act_row[j + 1];
    s->act_side[j] = s->act_side[j + 1];
    s->mult[j] = s->mult[j + 1];
  }
  --s->k;
  for (j = pos; j < s->k; ++j) {
    const double a = RAT(s, j, j), b = RAT(s, j + 1, j);
    double h, c, sn;
    if (b == 0.0) continue;
    h = sqrt(a * a + b * b);
    c = a / h;
    sn = b / h;
    RAT(s, j, j) = h;
    RAT(s, j + 1, j) = 0.0;
    for (col = j + 1; col < s->k; ++col) {
      const double rj = RAT(s, j, col), rj1 = RAT(s, j + 1, col);
      RAT(s, j, col) = c * rj + sn * rj1;
      RAT(s, j + 1, col) = -sn * rj + c * rj1;
    }
    rotate_columns(JCOL(s, j), JCOL(s, j + 1), n, c, sn);
  }
  for (i = 0; i < n; ++i) RAT(s, i, s->k) = 0.0;
}

static int is_eq_row(const srmpc_qp* s, int i) {
  return isfinite(s->ls[i]) && s->ls[i] == s->us[i];
}

static void k_load_working_set(srmpc_qp* s) {
  int pass, i;
  k_clear(s);
  for (pass = 0; pass < 2; ++pass) {
    for (i = 0; i < s->mi && s->k < s->ni; ++i) {
      int st = s->pending_states[i];
      const int is_eq = is_eq_row(s, i);
      if (st == SIDE_NONE || s->row_state[i] != SIDE_NONE) continue;
      if ((pass == 0) != is_eq) continue;
      if (is_eq) st = SIDE_EQ;
      if (st == SIDE_LOWER && !isfinite(s->ls[i])) continue;
      if (st == SIDE_UPPER && !isfinite(s->us[i])) continue;
      if (st == SIDE_EQ && !is_eq) continue;
      k_normal(s, i, st, s->np);
      k_jt_normal(s, i, s->np, s->d);
      k_add_from_d(s, i, st, 0.0, s->row_norm[i]);
    }
  }
}

/* x and the multipliers of the equality-constrained QP on the working set. */
static void k_working_set_solution(srmpc_qp* s, const double* q) {
  const int n = s->ni, k = s->k;
  int i, j;
  k_jt(s, q, s->tq);
  for (j = 0; j < k; ++j) s->w[j] = k_rhs(s, s->act_row[j], s->act_side[j]);
  for (i = 0; i < k; ++i) { /* R' w = b (R' lower triangular) */
    double v = s->w[i];
    for (j = 0; j < i; ++j) v -= RAT(s, j, i) * s->w[j];
    s->w[i] = v / RAT(s, i, i);
  }
  for (j = k; j < n; ++j) s->w[j] = -s->tq[j];
  for (i = 0; i < n; ++i) {
    double acc = 0.0;
    for (j = 0; j < n; ++j) acc += s->J[j * n + i] * s->w[j];
    s->x[i] = acc;
  }
  if (k > 0) {
    for (j = 0; j < k; ++j) s->r[j] = s->w[j] + s->tq[j];
    for (i = k - 1; i >= 0; --i) {
      double v = s->r[i];
      for (j = i + 1; j < k; ++j) v -= RAT(s, i, j) * s->r[j];
      s->r[i] = v / RAT(s, i, i);
    }
    for (j = 0; j < k; ++j) s->mult[j] = s->r[j];
  }
}

static void k_add_equality_rows(srmpc_qp* s) {
  int i;
  for (i = 0; i < s->mi && s->k < s->ni; ++i) {
    if (s->row_state[i] != SIDE_NONE || !isfinite(s->ls[i]) || s->ls[i] != s->us[i]) continue;
    if (s->row_norm[i] == 0.0) continue;
    k_normal(s, i, SIDE_EQ, s->np);
    k_jt_normal(s, i, s->np, s->d);
    k_add_from_d(s, i, SIDE_EQ, 0.0, s->row_norm[i]);
  }
}

static void k_fix_dual_signs(srmpc_qp* s, const double* q) {
  const double eps_zero = srmpc_cfg.qp_eps_zero;
  for (;;) {
    double worst = 0.0, scale = 1.0;
    int j, pos = -1;
    k_working_set_solution(s, q);
    for (j = 0; j < s->k; ++j) scale = dmax(scale, fabs(s->mult[j]));
    for (j = 0; j < s->k; ++j) {
      if (s->act_side[j] == SIDE_EQ) continue;
      if (s->mult[j] < -eps_zero * scale && s->mult[j] < worst) {
        worst = s->mult[j];
        pos = j;
      }
    }
    if (pos < 0) {
      for (j = 0; j < s->k; ++j) {
        if (s->act_side[j] != SIDE_EQ && s->mult[j] < 0.0) s->mult[j] = 0.0;
      }
      return;
    }
    k_drop(s, pos);
    ++s->iterations;
  }
}

static void k_set_thresholds(srmpc_qp* s) {
  int i;
  for (i = 0; i < s->mi; ++i) {
    double b = 1.0;
    if (isfinite(s->ls[i])) b = dmax(b, fabs(s->ls[i]));
    if (isfinite(s->us[i])) b = dmax(b, fabs(s->us[i]));
    s->threshold[i] = srmpc_cfg.qp_eps_primal * b;
  }
}

/* A row times v over the row's nonzero span (see measure). */
static double row_dot(const srmpc_qp* s, const double* A, int i, const double* v) {
  const double* a = A + i * s->ni;
  double acc = 0.0;
  int j;
  for (j = s->row_lo[i]; j < s->row_hi[i]; ++j) acc += a[j] * v[j];
  for (j = s->row_lo2[i]; j < s->row_hi2[i]; ++j) acc += a[j] * v[j];
  return acc;
}

static void k_row_values(srmpc_qp* s) {
  int i;
  for (i = 0; i < s->mi; ++i) s->s[i] = row_dot(s, s->As, i, s->x);
}

static int k_most_violated(srmpc_qp* s, int* side) {
  double best = 0.0;
  int i, p = -1;
  k_row_values(s);
  *side = SIDE_NONE;
  for (i = 0; i < s->mi; ++i) {
    const double v = dmax(s->ls[i] - s->s[i], s->s[i] - s->us[i]);
    if (v > best && v > s->threshold[i] && s->row_state[i] == SIDE_NONE) {
      best = v;
      p = i;
    }
  }
  if (p >= 0) *side = s->ls[p] - s->s[p] > s->s[p] - s->us[p] ? SIDE_LOWER : SIDE_UPPER;
  return p;
}

static void k_put(srmpc_qp* s, int row, int side, double lambda) {
  s->certificate[row] += side == SIDE_UPPER ? lambda : -lambda;
}

static void k_farkas(srmpc_qp* s, int p, int p_side) {
  int i, j;
  for (i = 0; i < s->mi; ++i) s->certificate[i] = 0.0;
  k_put(s, p, p_side, 1.0);
  for (j = 0; j < s->k; ++j) k_put(s, s->act_row[j], s->act_side[j], -s->r[j]);
}

/* z = J(:, k:) d(k:), r = R^-1 d(0:k) */
static void k_directions(srmpc_qp* s) {
  const int n = s->ni, k = s->k;
  int i, j;
  for (i = 0; i < n; ++i) s->z[i] = 0.0;
  for (j = k; j < n; ++j) {
    const double* col = JCOL(s, j);
    const double dj = s->d[j];
    for (i = 0; i < n; ++i) s->z[i] += col[i] * dj;
  }
  for (i = k - 1; i >= 0; --i) {
    double v = s->d[i];
    for (j = i + 1; j < k; ++j) v -= RAT(s, i, j) * s->r[j];
    s->r[i] = v / RAT(s, i, i);
  }
}

static double dot(const double* a, const double* b, int n) {
  double acc = 0.0;
  int i;
  for (i = 0; i < n; ++i) acc += a[i] * b[i];
  return acc;
}

/* a . b over the spans of `row` (where its normal is nonzero). */
static double normal_dot(const srmpc_qp* s, int row, const double* a, const double* b) {
  double acc = 0.0;
  int i;
  for (i = s->row_lo[row]; i < s->row_hi[row]; ++i) acc += a[i] * b[i];
  for (i = s->row_lo2[row]; i < s->row_hi2[row]; ++i) acc += a[i] * b[i];
  return acc;
}

/* Steps until row p enters the working set (1) or the kernel stops (*status, 0). */
static int k_add_violated(srmpc_qp* s, int p, int p_side, int* status) {
  const double eps_zero = srmpc_cfg.qp_eps_zero;
  const double b = k_rhs(s, p, p_side);
  const double nn = s->row_norm[p] * s->row_norm[p];
  double up = 0.0;
  k_normal(s, p, p_side, s->np);
  for (;;) {
    double rmax = 0.0, r_tol, t1 = INFINITY, t2 = INFINITY, zn, slack, t;
    int j, block = -1, z_zero;
    if (s->iterations >= srmpc_cfg.qp_max_iter) {
      *status = K_ITERATION_LIMIT;
      return 0;
    }
    k_jt_normal(s, p, s->np, s->d);
    k_directions(s);
    for (j = 0; j < s->k; ++j) rmax = dmax(rmax, fabs(s->r[j]));
    r_tol = eps_zero * dmax(1.0, rmax);
    for (j = 0; j < s->k; ++j) {
      double ratio;
      if (s->act_side[j] == SIDE_EQ || s->r[j] <= r_tol) continue;
      ratio = dmax(0.0, s->mult[j]) / s->r[j];
      if (ratio < t1 || (ratio == t1 && block >= 0 && s->act_row[j] < s->act_row[block])) {
        t1 = ratio;
        block = j;
      }
    }
    zn = normal_dot(s, p, s->z, s->np);
    slack = normal_dot(s, p, s->np, s->x) - b;
    z_zero = zn <= eps_zero * dmax(1.0, nn) || norm_inf(s->z, s->ni) == 0.0;
    if (!z_zero) t2 = dmax(0.0, -slack) / zn;
    if (block < 0 && z_zero) {
      k_farkas(s, p, p_side);
      *status = K_INFEASIBLE;
      return 0;
    }
    if (z_zero) {
      for (j = 0; j < s->k; ++j) s->mult[j] -= t1 * s->r[j];
      up += t1;
      k_drop(s, block);
      ++s->iterations;
      continue;
    }
    t = dmin(t1, t2);
    for (j = 0; j < s->ni; ++j) s->x[j] += t * s->z[j];
    for (j = 0; j < s->k; ++j) s->mult[j] -= t * s->r[j];
    up += t;
    if (t2 <= t1) {
      if (!k_add_from_d(s, p, p_side, up, s->row_norm[p])) {
        *status = K_NUMERICAL;
        return 0;
      }
      ++s->iterations;
      return 1;
    }
    k_drop(s, block);
    ++s->iterations;
  }
}

static int k_solve(srmpc_qp* s, const double* q) {
  int refined = 1;
  k_add_equality_rows(s);
  k_fix_dual_signs(s, q);
  k_set_thresholds(s);
  for (;;) {
    int p_side = SIDE_NONE, p, status = K_OPTIMAL;
    if (s->iterations >= srmpc_cfg.qp_max_iter) return K_ITERATION_LIMIT;
    if (!srmpc_all_finite(s->x, s->ni)) return K_NUMERICAL;
    p = k_most_violated(s, &p_side);
    if (p >= 0 && s->row_norm[p] == 0.0) {
      int i;
      for (i = 0; i < s->mi; ++i) s->certificate[i] = 0.0;
      s->certificate[p] = p_side == SIDE_LOWER ? -1.0 : 1.0;
      return K_INFEASIBLE;
    }
    if (p < 0) {
      if (refined) return K_OPTIMAL;
      refined = 1;
      k_fix_dual_signs(s, q);
      continue;
    }
    refined = 0;
    if (!k_add_violated(s, p, p_side, &status)) return status;
  }
}

static void k_duals(const srmpc_qp* s, double* y) {
  int i, j;
  for (i = 0; i < s->mi; ++i) y[i] = 0.0;
  for (j = 0; j < s->k; ++j) {
    const double mu = s->mult[j];
    y[s->act_row[j]] = s->act_side[j] == SIDE_UPPER ? mu : -mu;
  }
}

/* out = P x for P (n x n) whose nonzeros all lie in its leading `active` rows and columns (the
 * elastic QP's slack block of P is zero); the zero terms are left out of the sums. */
static void sym_matvec(const double* P, int n, int active, const double* x, double* out) {
  int i, j;
  for (i = 0; i < active; ++i) {
    double acc = 0.0;
    for (j = 0; j < active; ++j) acc += P[i * n + j] * x[j];
    out[i] = acc;
  }
  for (i = active; i < n; ++i) out[i] = 0.0;
}

/* z = J2 J2' r over the face of the working set */
static void k_project(srmpc_qp* s, const double* r, double* z) {
  const int n = s->ni, nf = s->ni - s->k;
  int i, j;
  for (j = 0; j < nf; ++j) s->d[j] = dot(JCOL(s, s->k + j), r, n);
  for (i = 0; i < n; ++i) z[i] = 0.0;
  for (j = 0; j < nf; ++j) {
    const double* col = JCOL(s, s->k + j);
    for (i = 0; i < n; ++i) z[i] += col[i] * s->d[j];
  }
}

static int k_polish(srmpc_qp* s, int max_steps) {
  const int n = s->ni;
  int i, it;
  double rz, stop;
  if (n - s->k == 0) return 1;
  sym_matvec(s->Ps, n, s->p_active, s->x, s->cg_r);
  for (i = 0; i < n; ++i) s->cg_r[i] += s->qs[i];
  k_project(s, s->cg_r, s->cg_z);
  rz = dot(s->cg_r, s->cg_z, n);
  stop = 1e-26 * dmax(1.0, dot(s->qs, s->qs, n));
  if (rz <= stop) return 1;
  for (i = 0; i < n; ++i) s->cg_d[i] = -s->cg_z[i];
  for (it = 0; it < max_steps; ++it) {
    double curvature, alpha, rz_new;
    sym_matvec(s->Ps, n, s->p_active, s->cg_d, s->cg_pd);
    curvature = dot(s->cg_d, s->cg_pd, n);
    if (!(curvature > 1e-14 * dot(s->cg_d, s->cg_d, n))) return 0;
    alpha = rz / curvature;
    for (i = 0; i < n; ++i) {
      s->x[i] += alpha * s->cg_d[i];
      s->cg_r[i] += alpha * s->cg_pd[i];
    }
    k_project(s, s->cg_r, s->cg_z);
    rz_new = dot(s->cg_r, s->cg_z, n);
    if (rz_new <= stop) return 1;
    for (i = 0; i < n; ++i) s->cg_d[i] = -s->cg_z[i] + (rz_new / rz) * s->cg_d[i];
    rz = rz_new;
  }
  return 0;
}

static int k_is_kkt(srmpc_qp* s) {
  const int n = s->ni, k = s->k;
  double qn, scale = 1.0, acc;
  int i, j;
  if (!srmpc_all_finite(s->x, n)) return 0;
  k_row_values(s);
  for (i = 0; i < s->mi; ++i) {
    double b = 1.0, tol;
    if (isfinite(s->ls[i])) b = dmax(b, fabs(s->ls[i]));
    if (isfinite(s->us[i])) b = dmax(b, fabs(s->us[i]));
    tol = srmpc_cfg.qp_eps_primal * b;
    if (s->s[i] < s->ls[i] - tol || s->s[i] > s->us[i] + tol) return 0;
  }
  sym_matvec(s->Ps, n, s->p_active, s->x, s->cg_r);
  for (i = 0; i < n; ++i) s->cg_r[i] += s->qs[i];
  k_jt(s, s->cg_r, s->tq);
  qn = dmax(1.0, norm_inf(s->qs, n));
  acc = 0.0;
  for (j = k; j < n; ++j) acc += s->tq[j] * s->tq[j];
  if (k < n && sqrt(acc) > 1e-10 * qn) return 0;
  for (i = k - 1; i >= 0; --i) {
    double v = s->tq[i];
    for (j = i + 1; j < k; ++j) v -= RAT(s, i, j) * s->r[j];
    s->r[i] = v / RAT(s, i, i);
  }
  for (j = 0; j < k; ++j) scale = dmax(scale, fabs(s->r[j]));
  for (j = 0; j < k; ++j) {
    if (s->act_side[j] != SIDE_EQ && s->r[j] < -1e3 * srmpc_cfg.qp_eps_zero * scale) return 0;
  }
  for (j = 0; j < k; ++j) s->mult[j] = s->act_side[j] == SIDE_EQ ? s->r[j] : dmax(0.0, s->r[j]);
  return 1;
}

/* ---- Ruiz equilibration (scaling.cpp) ---- */

#define MIN_NORM 1e-4
#define MAX_SCALE 1e4
#define TINY_NORM 1e-8
#define HUGE_NORM 1e8

static double clamp_norm(double norm) {
  if (norm < MIN_NORM) return 1.0;
  return dmin(norm, MAX_SCALE);
}
static int out_of_range(double norm) { return norm > 0 && (norm < TINY_NORM || norm > HUGE_NORM); }
static double pow2_inverse(double norm, int root) {
  return ldexp(1.0, -(int)lround(log2(norm) / root));
}
static double column_norm(const srmpc_qp* s, int j) { return dmax(s->p_col[j], s->a_col[j]); }

/* Row i of A scaled by se[i] and sd (when `scale`), and its norms taken in the same pass. Only
 * the row's nonzero span is read: the entries outside it are exact zeros, which neither raise a
 * maximum nor change under scaling, so the result is the dense computation's. Two running
 * maxima break the dependency chain (a maximum is exact in any order). */
static void measure_row(srmpc_qp* s, int i, int scale) {
  double* a = s->As + i * s->ni;
  double* col = s->a_col;
  const double* d = s->sd;
  const double e = scale ? s->se[i] : 1.0;
  double r0 = 0.0, r1 = 0.0;
  const int spans = s->ns > 0 ? 2 : 1; /* the hard QP has no slack columns */
  int span;
  for (span = 0; span < spans; ++span) { /* the user columns' span, then the slack columns' */
    int j = span == 0 ? s->row_lo[i] : s->row_lo2[i];
    const int hi = span == 0 ? s->row_hi[i] : s->row_hi2[i];
#ifdef SRMPC_SSE2
    if (j + 1 < hi) {
      const __m128d sign = _mm_set1_pd(-0.0), ev = _mm_set1_pd(e);
      __m128d r = _mm_set_pd(r1, r0);
      double rr[2];
      for (; j + 1 < hi; j += 2) {
        __m128d x = _mm_loadu_pd(a + j);
        if (scale) {
          x = _mm_mul_pd(_mm_mul_pd(ev, x), _mm_loadu_pd(d + j));
          _mm_storeu_pd(a + j, x);
        }
        x = _mm_andnot_pd(sign, x);
        _mm_storeu_pd(col + j, _mm_max_pd(_mm_loadu_pd(col + j), x));
        r = _mm_max_pd(r, x);
      }
      _mm_storeu_pd(rr, r);
      r0 = rr[0];
      r1 = rr[1];
    }
#endif
    for (; j + 1 < hi; j += 2) {
      double v0, v1;
      if (scale) {
        a[j] = (e * a[j]) * d[j];
        a[j + 1] = (e * a[j + 1]) * d[j + 1];
      }
      v0 = fabs(a[j]);
      v1 = fabs(a[j + 1]);
      col[j] = dmax(col[j], v0);
      col[j + 1] = dmax(col[j + 1], v1);
      r0 = dmax(r0, v0);
      r1 = dmax(r1, v1);
    }
    if (j < hi) {
      double v;
      if (scale) a[j] = (e * a[j]) * d[j];
      v = fabs(a[j]);
      col[j] = dmax(col[j], v);
      r0 = dmax(r0, v);
    }
  }
  s->a_row[i] = dmax(r0, r1);
}

#ifdef SRMPC_SSE2
/* Rows of the fixed width SRMPC_NZ (the hard QP's A, and its P) scaled by e[i] on the left and
 * sd on the right and measured densely, the column maxima kept in registers across the rows
 * (into col), the row maxima into row (when not null): the zeros outside a row's span change
 * nothing (see measure_row), so the result is the span-wise scalar code's. */
static void measure_rows_dense(double* rows, int count, const double* e, const double* sd,
                               int scale, double* col, double* row) {
  enum { kPairs = SRMPC_NZ / 2 };
  const __m128d sign = _mm_set1_pd(-0.0);
  __m128d cm[SRMPC_NZ / 2], dd[SRMPC_NZ / 2];
  int i, w;
  for (w = 0; w < kPairs; ++w) {
    cm[w] = _mm_setzero_pd();
    dd[w] = _mm_loadu_pd(sd + 2 * w);
  }
  for (i = 0; i < count; ++i) {
    double* a = rows + i * SRMPC_NZ;
    const __m128d ev = _mm_set1_pd(e[i]);
    __m128d r = _mm_setzero_pd();
    double rr[2];
    for (w = 0; w < kPairs; ++w) {
      __m128d x = _mm_loadu_pd(a + 2 * w);
      if (scale) {
        x = _mm_mul_pd(_mm_mul_pd(ev, x), dd[w]);
        _mm_storeu_pd(a + 2 * w, x);
      }
      x = _mm_andnot_pd(sign, x);
      cm[w] = _mm_max_pd(cm[w], x);
      r = _mm_max_pd(r, x);
    }
    if (row) {
      _mm_storeu_pd(rr, r);
      row[i] = dmax(rr[0], rr[1]);
    }
  }
  for (w = 0; w < kPairs; ++w) _mm_storeu_pd(col + 2 * w, cm[w]);
}
#endif

/* P's column norms (the scaled P is symmetric only up to rounding: columns, as the library),
 * then A's rows, scaled first when asked. */
static void measure_all(srmpc_qp* s, int scale) {
  const int n = s->ni, m = s->mi;
  int i, j;
  const int pa = s->p_active; /* P is zero outside its leading pa x pa block */
#ifdef SRMPC_SSE2
  if (s->ns == 0 && n == SRMPC_NZ && pa == n) { /* the hard QP: dense at the fixed width */
    measure_rows_dense(s->Ps, n, s->sd, s->sd, scale, s->p_col, 0);
    measure_rows_dense(s->As, m, s->se, s->sd, scale, s->a_col, s->a_row);
    return;
  }
#endif
  for (j = 0; j < n; ++j) s->a_col[j] = s->p_col[j] = 0.0;
  for (i = 0; i < pa; ++i) {
    double* p = s->Ps + i * n;
    if (scale) {
      for (j = 0; j < pa; ++j) p[j] = (s->sd[i] * p[j]) * s->sd[j];
    }
    for (j = 0; j < pa; ++j) s->p_col[j] = dmax(s->p_col[j], fabs(p[j]));
  }

  for (i = 0; i < m; ++i) measure_row(s, i, scale);
}

static void measure(srmpc_qp* s) { measure_all(s, 0); }

static void scale_and_measure(srmpc_qp* s) {
  int i, j;
  measure_all(s, 1);
  for (j = 0; j < s->ni; ++j) s->D[j] *= s->sd[j];
  for (i = 0; i < s->mi; ++i) s->E[i] *= s->se[i];
}

static void pre_scale_columns(srmpc_qp* s) {
  int sweep, i, j;
  for (sweep = 0; sweep < 16; ++sweep) {
    int changed = 0;
    for (j = 0; j < s->ni; ++j) {
      const double norm = column_norm(s, j);
      s->sd[j] = out_of_range(norm) ? pow2_inverse(norm, 2) : 1.0;
      changed = changed || s->sd[j] != 1.0;
    }
    for (i = 0; i < s->mi; ++i) {
      s->se[i] = out_of_range(s->a_row[i]) ? pow2_inverse(s->a_row[i], 2) : 1.0;
      changed = changed || s->se[i] != 1.0;
    }
    if (!changed) return;
    scale_and_measure(s);
  }
}

static void scale_cost(srmpc_qp* s) {
  const int n = s->ni;
  double mean_col = 0.0, qn = 0.0, cost_norm, c;
  int j;
  for (j = 0; j < n; ++j) mean_col += s->p_col[j];
  mean_col = n > 0 ? mean_col / (double)n : 0.0;
  for (j = 0; j < n; ++j) qn = dmax(qn, fabs(s->D[j] * s->qi[j]));
  qn *= s->c;
  cost_norm = dmax(mean_col, qn);
  c = out_of_range(cost_norm) ? pow2_inverse(cost_norm, 1) : 1.0 / clamp_norm(cost_norm);
  s->c *= c;
  for (j = 0; j < n * n; ++j) s->Ps[j] *= c;
}

static void compute_scaling(srmpc_qp* s) {
  const int n = s->ni, m = s->mi;
  double p_norm = 0.0, cost_norm;
  int i, it;
  for (i = 0; i < n; ++i) s->D[i] = 1.0;
  for (i = 0; i < m; ++i) s->E[i] = 1.0;
  s->c = 1.0;
  for (i = 0; i < n * n; ++i) s->Ps[i] = s->Pi[i];
  for (i = 0; i < m * n; ++i) s->As[i] = s->Ai[i];
  if (srmpc_cfg.qp_scaling_iters <= 0) return;
  measure(s);
  for (i = 0; i < n; ++i) p_norm = dmax(p_norm, s->p_col[i]);
  cost_norm = dmax(p_norm, norm_inf(s->qi, n));
  if (out_of_range(cost_norm)) {
    s->c = pow2_inverse(cost_norm, 1);
    for (i = 0; i < n * n; ++i) s->Ps[i] *= s->c;
    measure(s);
  }
  pre_scale_columns(s);
  for (it = 0; it < srmpc_cfg.qp_scaling_iters; ++it) {
    for (i = 0; i < n; ++i) s->sd[i] = 1.0 / sqrt(clamp_norm(column_norm(s, i)));
    for (i = 0; i < m; ++i) s->se[i] = 1.0 / sqrt(clamp_norm(s->a_row[i]));
    scale_and_measure(s);
  }
  scale_cost(s);
}

/* ---- the solver (solver.cpp) ---- */

static void build_matrices(srmpc_qp* s, const double* P, const double* A) {
  const int n = s->n, m = s->m, ni = s->ni;
  int i, j, k;
  /* Without soft rows (the hard QP) every entry is written below: no zeroing needed. */
  if (s->ns > 0) {
    for (i = 0; i < ni * ni; ++i) s->Pi[i] = 0.0;
    for (i = 0; i < s->mi * ni; ++i) s->Ai[i] = 0.0;
  }
  for (j = 0; j < n; ++j) {
    for (i = 0; i <= j; ++i) {
      s->Pi[i * ni + j] = P[i * n + j];
      s->Pi[j * ni + i] = P[i * n + j];
    }
  }
  for (i = 0; i < m; ++i) {
    for (j = 0; j < n; ++j) s->Ai[i * ni + j] = A[i * n + j];
  }
  for (k = 0; k < s->ns; ++k) {
    const int row = s->soft_rows[k];
    s->Ai[row * ni + n + k] = 1.0;
    for (j = 0; j < n; ++j) s->Ai[(m + 2 * k) * ni + j] = A[row * n + j];
    s->Ai[(m + 2 * k) * ni + n + k] = -1.0;
    s->Ai[(m + 2 * k + 1) * ni + n + k] = 1.0;
  }
  /* The leading block of Pi that holds its nonzeros: the user's P, the slack block being zero
   * (with no slacks the whole matrix, whatever zeros the user's P has). */
  s->p_active = s->ns > 0 ? 0 : ni;
  for (i = 0; i < ni && s->ns > 0; ++i) {
    for (j = 0; j < ni; ++j) {
      if (s->Pi[i * ni + j] != 0.0) s->p_active = i + 1 > s->p_active ? i + 1 : s->p_active;
      if (s->Pi[i * ni + j] != 0.0) s->p_active = j + 1 > s->p_active ? j + 1 : s->p_active;
    }
  }
  for (i = 0; i < s->mi; ++i) { /* each row's nonzero spans, user columns and slack columns */
    const double* a = s->Ai + i * ni;
    int lo = 0, hi = n;
    while (lo < n && a[lo] == 0.0) ++lo;
    while (hi > lo && a[hi - 1] == 0.0) --hi;
    s->row_lo[i] = lo < hi ? lo : 0;
    s->row_hi[i] = lo < hi ? hi : 0;
    lo = n;
    hi = ni;
    while (lo < ni && a[lo] == 0.0) ++lo;
    while (hi > lo && a[hi - 1] == 0.0) --hi;
    s->row_lo2[i] = lo < hi ? lo : n;
    s->row_hi2[i] = lo < hi ? hi : n;
  }
}

static double clean_bound(double v) {
  if (v >= srmpc_cfg.qp_infinity) return INFINITY;
  if (v <= -srmpc_cfg.qp_infinity) return -INFINITY;
  return v;
}

static void build_vectors(srmpc_qp* s, const double* q, const double* l, const double* u) {
  int i, k;
  for (i = 0; i < s->n; ++i) s->qi[i] = q[i];
  for (i = s->n; i < s->ni; ++i) s->qi[i] = s->elastic_weight;
  for (i = 0; i < s->m; ++i) {
    s->li[i] = clean_bound(l[i]);
    s->ui[i] = clean_bound(u[i]);
  }
  for (k = 0; k < s->ns; ++k) {
    const int row = s->soft_rows[k];
    s->li[s->m + 2 * k] = -INFINITY;
    s->ui[s->m + 2 * k] = s->ui[row];
    s->ui[row] = INFINITY;
    s->li[s->m + 2 * k + 1] = 0.0;
    s->ui[s->m + 2 * k + 1] = INFINITY;
  }
}

/* Convexity of the scaled P: a Cholesky factorization of Ps - tol * max(1, |Ps|_inf) I proves
 * it positive definite; otherwise its eigenvalues decide (proximal loop or non-convex). */
static void decide_convexity(srmpc_qp* s) {
  const int n = s->ni;
  double bound = 1.0, lmin, lmax, ref;
  int i, j;
  s->nonconvex = 0;
  s->prox = 0;
  s->rho = 0.0;
  for (i = 0; i < n; ++i) {
    double row = 0.0;
    for (j = 0; j < n; ++j) row += fabs(s->Ps[i * n + j]);
    bound = dmax(bound, row);
  }
  for (i = 0; i < n * n; ++i) s->H[i] = s->Ps[i];
  for (i = 0; i < n; ++i) s->H[i * n + i] -= srmpc_cfg.qp_strict_convexity_tol * bound;
  if (cholesky(s->H, n, diagonal_tail(s->H, n), s->L)) return;
  eigen_range(s->Ps, n, s->J, s->act_row, &lmin, &lmax);
  ref = dmax(1.0, fabs(lmax));
  s->nonconvex = lmin < -srmpc_cfg.qp_nonconvex_tol * ref;
  s->prox = !(lmin > srmpc_cfg.qp_strict_convexity_tol * ref);
  s->rho = s->prox ? dmax(srmpc_cfg.qp_proximal_rho, -2.0 * lmin) : 0.0;
}

static void prepare_matrices(srmpc_qp* s) {
  const int n = s->ni;
  int i, j;
  compute_scaling(s);
  for (i = 0; i < s->mi; ++i) {
    double* a = s->As + i * n;
    const double norm = sqrt(row_dot(s, s->As, i, a));
    s->row_norm[i] = norm > 0 ? 1.0 : 0.0;
    if (norm > 0) {
      for (j = s->row_lo[i]; j < s->row_hi[i]; ++j) a[j] /= norm;
      for (j = s->row_lo2[i]; j < s->row_hi2[i]; ++j) a[j] /= norm;
      s->E[i] /= norm;
    }
  }
  decide_convexity(s);
  for (i = 0; i < n * n; ++i) s->H[i] = s->Ps[i];
  if (s->prox) {
    for (i = 0; i < n; ++i) s->H[i * n + i] += s->rho;
  }
  s->factor_ok = s->nonconvex ? 0 : k_factorize(s);
}

static void prepare_vectors(srmpc_qp* s) {
  int i;
  for (i = 0; i < s->ni; ++i) s->qs[i] = s->c * (s->D[i] * s->qi[i]);
  for (i = 0; i < s->mi; ++i) {
    s->ls[i] = s->E[i] * s->li[i];
    s->us[i] = s->E[i] * s->ui[i];
  }
}

void srmpc_qp_setup(srmpc_qp* s, int n, int m, const double* P, const double* q, const double* A,
                    const double* l, const double* u, double elastic_weight, const int* soft_rows,
                    int num_soft) {
  int i;
  s->is_setup = 0;
  s->n = n;
  s->m = m;
  s->elastic_weight = elastic_weight;
  for (i = 0; i < m; ++i) s->soft_of_row[i] = -1;
  for (i = 0; i < num_soft; ++i) {
    s->soft_of_row[soft_rows[i]] = i;
    s->soft_rows[i] = soft_rows[i];
  }
  s->ns = num_soft;
  s->ni = n + num_soft;
  s->mi = m + 2 * num_soft;
  s->k = 0;
  for (i = 0; i < s->mi; ++i) s->row_state[i] = SIDE_NONE;
  build_matrices(s, P, A);
  build_vectors(s, q, l, u);
  prepare_matrices(s);
  prepare_vectors(s);
  for (i = 0; i < s->mi; ++i) s->pending_states[i] = SIDE_NONE;
  s->pending_ws = 0;
  s->has_center = 0;
  for (i = 0; i < s->ni; ++i) s->xc[i] = s->sol_x[i] = 0.0;
  for (i = 0; i < s->mi; ++i) s->sol_y[i] = s->sol_slack[i] = 0.0;
  s->iterations = s->prox_iterations = 0;
  s->status = SRMPC_QP_NOT_RUN;
  s->is_setup = 1;
}

void srmpc_qp_update_vectors(srmpc_qp* s, const double* q, const double* l, const double* u) {
  build_vectors(s, q, l, u);
  prepare_vectors(s);
}

void srmpc_qp_update_matrices(srmpc_qp* s, const double* P, const double* A) {
  int i;
  if (!s->pending_ws) {
    for (i = 0; i < s->mi; ++i) s->pending_states[i] = s->row_state[i];
  }
  for (i = 0; i < s->ni; ++i) s->xi[i] = s->D[i] * s->xc[i];
  build_matrices(s, P, A);
  prepare_matrices(s);
  prepare_vectors(s);
  for (i = 0; i < s->ni; ++i) s->xc[i] = s->xi[i] / s->D[i];
  s->pending_ws = 1;
}

/* The internal problem's residuals in user units and the user's solution. */
static void finalize(srmpc_qp* s, const double* xbar, const double* ybar_in) {
  const int n = s->n, ni = s->ni, mi = s->mi;
  double pres = 0.0;
  int i, j;
  for (j = 0; j < ni; ++j) s->xi[j] = s->D[j] * xbar[j];
  for (i = 0; i < mi; ++i) s->yi[i] = s->E[i] * ybar_in[i] / s->c;
  for (i = 0; i < mi; ++i) {
    s->tm[i] = row_dot(s, s->Ai, i, s->xi);
    pres = dmax(pres, dmax(s->li[i] - s->tm[i], s->tm[i] - s->ui[i]));
  }
  s->primal_residual = pres;
  s->ax_norm = norm_inf(s->tm, mi);
  sym_matvec(s->Pi, ni, s->p_active, s->xi, s->tn);
  for (j = 0; j < ni; ++j) s->tn[j] += s->qi[j];
  for (i = 0; i < mi; ++i) {
    if (s->yi[i] == 0.0) continue;
    for (j = 0; j < ni; ++j) s->tn[j] += s->yi[i] * s->Ai[i * ni + j];
  }
  s->dual_residual = norm_inf(s->tn, ni);
  for (j = 0; j < n; ++j) s->sol_x[j] = s->xi[j];
  for (i = 0; i < s->m; ++i) {
    const int k = s->soft_of_row[i];
    s->sol_y[i] = s->yi[i] + (k >= 0 ? s->yi[s->m + 2 * k] : 0.0);
    s->sol_slack[i] = k >= 0 ? dmax(0.0, s->xi[n + k]) : 0.0;
  }
}

/* y (internal rows, |y|_inf = 1): A'y ~ 0 and u'max(y, 0) + l'min(y, 0) < 0. */
static int primal_certificate_holds(const srmpc_qp* s, const double* y) {
  const int ni = s->ni;
  double support = 0.0, mag = 0.0;
  int i, j;
  for (j = 0; j < ni; ++j) {
    double r = 0.0, big = 0.0;
    for (i = 0; i < s->mi; ++i) {
      r += s->Ai[i * ni + j] * y[i];
      big = dmax(big, fabs(s->Ai[i * ni + j]));
    }
    if (!(fabs(r) <= 1e-6 * big)) return 0;
  }
  for (i = 0; i < s->mi; ++i) {
    double bound;
    if (fabs(y[i]) <= 1e-12) continue;
    bound = y[i] > 0 ? s->ui[i] : s->li[i];
    if (!isfinite(bound)) return 0;
    support += bound * y[i];
    mag += fabs(bound * y[i]);
  }
  return support < -1e-6 * mag && support < 0.0;
}

static int kernel_failure(srmpc_qp* s, int ks, const double* xbar, const double* ybar_in) {
  if (ks == K_INFEASIBLE) {
    double norm;
    int i;
    for (i = 0; i < s->mi; ++i) s->tm[i] = s->E[i] * s->certificate[i];
    norm = norm_inf(s->tm, s->mi);
    if (norm > 0) {
      for (i = 0; i < s->mi; ++i) s->tm[i] /= norm;
    }
    if (!(norm > 0) || !srmpc_all_finite(s->tm, s->mi) || !primal_certificate_holds(s, s->tm)) {
      finalize(s, xbar, ybar_in);
      return SRMPC_QP_ILL_CONDITIONED;
    }
    finalize(s, xbar, ybar_in);
    return SRMPC_QP_PRIMAL_INFEASIBLE;
  }
  finalize(s, xbar, ybar_in);
  return ks == K_ITERATION_LIMIT ? SRMPC_QP_ITERATION_LIMIT : SRMPC_QP_NUMERICAL_ERROR;
}

/* Whether the scaled direction dx is a ray of unbounded descent (within eps_unbounded). */
static int is_unbounded_ray(srmpc_qp* s, const double* d, double norm) {
  const double eps = srmpc_cfg.qp_eps_unbounded;
  int i;
  sym_matvec(s->Ps, s->ni, s->p_active, d, s->tn2);
  if (norm_inf(s->tn2, s->ni) > eps * norm) return 0;
  if (dot(s->qs, d, s->ni) > -eps * norm) return 0;
  for (i = 0; i < s->mi; ++i) {
    const double t = row_dot(s, s->As, i, d);
    const double tol = eps * norm * dmax(1.0, s->row_norm[i]);
    if (isfinite(s->us[i]) && t > tol) return 0;
    if (isfinite(s->ls[i]) && t < -tol) return 0;
  }
  return 1;
}

/* The proximal point loop (P only positive semidefinite: the elastic QP). 1 = converged. */
static int solve_proximal(srmpc_qp* s, int* st) {
  const int ni = s->ni;
  const double qs_norm = norm_inf(s->qs, ni);
  int outer, i, converged = 0, unbounded = 0, have_best = 0, ks = K_OPTIMAL;
  if (!s->has_center) {
    for (i = 0; i < ni; ++i) s->xc[i] = 0.0;
  }
  for (outer = 0; outer < srmpc_cfg.qp_max_prox_iter; ++outer) {
    const int iters_before = s->iterations;
    double dxn, xn, scale;
    for (i = 0; i < ni; ++i) s->qlin[i] = s->qs[i] - s->rho * s->xc[i];
    ks = k_solve(s, s->qlin);
    ++s->prox_iterations;
    if (ks != K_OPTIMAL) break;
    k_duals(s, s->ybar_best);
    have_best = 1;
    for (i = 0; i < ni; ++i) s->dx[i] = s->x[i] - s->xc[i];
    dxn = norm_inf(s->dx, ni);
    xn = norm_inf(s->x, ni);
    if (!isfinite(dxn) || !isfinite(xn)) {
      ks = K_NUMERICAL;
      break;
    }
    if (dxn > 0 && is_unbounded_ray(s, s->dx, dxn)) {
      unbounded = 1;
      break;
    }
    for (i = 0; i < ni; ++i) s->xc[i] = s->x[i];
    if (dxn <= srmpc_cfg.qp_eps_prox * dmax(1.0, xn)) {
      converged = 1;
      break;
    }
    if (outer > 0 && s->iterations == iters_before) {
      const int cg_ok = k_polish(s, 2 * ni + 10);
      if (cg_ok && k_is_kkt(s)) {
        k_duals(s, s->ybar_best);
        for (i = 0; i < ni; ++i) s->xc[i] = s->x[i];
        converged = 1;
        break;
      }
    }
    sym_matvec(s->Ps, ni, s->p_active, s->xc, s->tn);
    scale = dmax(1.0, dmax(qs_norm, norm_inf(s->tn, ni)));
    if (s->rho * dxn <= 1e-3 * srmpc_cfg.qp_eps_dual * scale) {
      converged = 1;
      break;
    }
  }
  s->has_center = 1;
  if (unbounded) {
    finalize(s, s->x, s->ybar_best);
    *st = SRMPC_QP_DUAL_INFEASIBLE;
    return 0;
  }
  if (ks != K_OPTIMAL) {
    if (have_best && ks != K_INFEASIBLE) {
      *st = kernel_failure(s, ks, s->xc, s->ybar_best);
      return 0;
    }
    k_duals(s, s->ybar);
    *st = kernel_failure(s, ks, s->x, s->ybar);
    return 0;
  }
  finalize(s, s->xc, s->ybar_best);
  if (!converged) {
    *st = SRMPC_QP_ITERATION_LIMIT;
    return 0;
  }
  return 1;
}

static int accuracy_status(const srmpc_qp* s) {
  if (!isfinite(s->primal_residual) || !isfinite(s->dual_residual)) {
    return SRMPC_QP_NUMERICAL_ERROR;
  }
  if (s->primal_residual > 1e-6 * dmax(1.0, s->ax_norm)) return SRMPC_QP_SOLVED_INACCURATE;
  return SRMPC_QP_SOLVED;
}

static int solve_once(srmpc_qp* s) {
  s->iterations = 0;
  s->prox_iterations = 0;
  if (!s->is_setup) return SRMPC_QP_NOT_RUN;
  if (s->nonconvex) {
    int i;
    for (i = 0; i < s->n; ++i) s->sol_x[i] = 0.0;
    for (i = 0; i < s->m; ++i) s->sol_y[i] = 0.0;
    return SRMPC_QP_NONCONVEX;
  }
  if (!s->factor_ok) return SRMPC_QP_NUMERICAL_ERROR;
  if (s->pending_ws) {
    k_load_working_set(s);
    s->pending_ws = 0;
  }
  if (!s->prox) {
    const int ks = k_solve(s, s->qs);
    int i;
    k_duals(s, s->ybar);
    if (ks != K_OPTIMAL) return kernel_failure(s, ks, s->x, s->ybar);
    finalize(s, s->x, s->ybar);
    s->has_center = 1;
    for (i = 0; i < s->ni; ++i) s->xc[i] = s->x[i];
  } else {
    int st = SRMPC_QP_NOT_RUN;
    if (!solve_proximal(s, &st)) return st;
  }
  return accuracy_status(s);
}

int srmpc_qp_solve(srmpc_qp* s) {
  const int warm = s->pending_ws || s->k > 0;
  int st = solve_once(s);
  if (st == SRMPC_QP_NUMERICAL_ERROR && warm && s->is_setup && s->factor_ok) {
    /* A hot start from a working set that no longer fits the data can break down; the cold
     * start does not depend on it. */
    const int iters = s->iterations;
    k_clear(s);
    s->pending_ws = 0;
    s->has_center = 0;
    st = solve_once(s);
    s->iterations += iters;
  }
  s->status = st;
  return st;
}
