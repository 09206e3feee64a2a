// Options of the dense active-set QP solver (srmpc::qp::Solver). Every field has an in-class
// default; Settings::IsValid() says whether a combination is usable. Tolerances marked "scaled"
// apply to the internally equilibrated problem (see docs/qp.md), the others to the user's data.
#pragma once

#include <string>

namespace srmpc::qp {

struct Settings {
  // Upper bound on active-set changes (one add or one drop is one iteration) per Solve().
  // Range: >= 1.
  int max_iter = 100000;

  // Wall-clock budget of one Solve() in seconds; 0 disables the limit. When it expires Solve()
  // returns Status::kTimeLimit with the best iterate it has (see docs/qp.md). Range: >= 0.
  double time_limit_s = 0.0;

  // Primal feasibility tolerance (scaled): a row counts as violated when its violation divided
  // by the row norm exceeds eps_primal * max(1, |bound| / row norm). Range: (0, 1e-2].
  double eps_primal = 1e-9;

  // Relative dual-residual tolerance used by the proximal outer loop (scaled units of the
  // stationarity residual relative to max(1, |q|, |Px|, |A'y|)). Range: (0, 1e-2].
  double eps_dual = 1e-9;

  // Relative threshold under which a constraint normal is treated as linearly dependent on
  // the working set, and under which a dual direction entry is treated as zero. Range: (0, 1e-4].
  double eps_zero = 1e-12;

  // Ruiz equilibration sweeps applied to [P A'; A 0] at Setup; 0 disables scaling. Range: [0, 100].
  int scaling_iters = 10;

  // Proximal weight rho (scaled) of the outer loop min f(x) + rho/2 |x - x_k|^2 used when P is
  // singular or nearly so (LP-like problems). Smaller converges in fewer outer iterations but
  // makes P + rho I worse conditioned. Range: [1e-12, 1].
  double proximal_rho = 1e-6;

  // P (scaled) counts as positive definite, and the proximal loop is skipped, when its smallest
  // eigenvalue exceeds strict_convexity_tol * max(1, largest eigenvalue). Range: [0, 1).
  double strict_convexity_tol = 1e-7;

  // P (scaled) is declared non-convex when its smallest eigenvalue is below
  // -nonconvex_tol * max(1, largest eigenvalue). Range: [0, 1).
  double nonconvex_tol = 1e-9;

  // Maximum outer (proximal) iterations per Solve(). Range: >= 1.
  int max_prox_iter = 5000;

  // The proximal loop stops when |x_{k+1} - x_k|_inf <= eps_prox * max(1, |x|_inf) (scaled)
  // and the dual residual meets eps_dual. Range: (0, 1e-3].
  double eps_prox = 1e-12;

  // Tolerance of the unboundedness certificate d: |Pd|_inf, the recession-cone violation of Ad
  // and -q'd are compared with eps_unbounded * |d|_inf (scaled). Range: (0, 1e-2].
  double eps_unbounded = 1e-7;

  // Reuse the working set (and, when P and A did not change, the factorization) of the previous
  // Solve() or of WarmStart(). false makes every Solve() a cold start.
  bool warm_start = true;

  // Weight of the exact L1 penalty on the slacks of soft (elastic) rows, in the user's
  // objective units per unit of constraint violation. It must exceed the largest |y_i| of the
  // hard problem for the elastic solution to equal the hard one. Range: > 0.
  double elastic_weight = 1e5;

  // Bounds whose magnitude is >= infinity are treated as absent (+-inf also works). Range: >= 1e10.
  double infinity = 1e20;

  // Returns false and explains why in *error (if non-null) when a field is out of range.
  bool IsValid(std::string* error) const;
};

}  // namespace srmpc::qp
