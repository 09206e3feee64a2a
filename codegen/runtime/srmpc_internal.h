/* What the generated model file (srmpc_models.c) gives the fixed runtime (srmpc_runtime.c):
 * the NARX models as tables of regressors plus their expression functions, the controller's
 * settings, and the zone of a set-point (RNMPC_MZ's scheduling). Not part of the API. */
#ifndef SRMPC_INTERNAL_H
#define SRMPC_INTERNAL_H

#include "srmpc_controller.h"

/* One regressor: an output (H = 0, q_c = 1) or an input (f = 0, Zc = 1) at a lag, with the
 * data set's affine scaling (scaled = (raw - offset) / scale). */
typedef struct {
  int is_output, var, lag;
  double offset, scale;
} srmpc_regressor;

/* One NARX model y(t) = offset + scale * F(scaled regressors); F and its gradient come from
 * the expression tree (sr_engine's C exporter). */
typedef struct {
  double (*value)(const double* xs);
  double (*grad)(const double* xs, double* g);
  int num_regressors;
  const srmpc_regressor* regressors;
  double offset, scale;
} srmpc_model;

/* A model pair: H and q_c, with the longest output and input lags (each >= 1). */
typedef struct {
  srmpc_model out[2];
  int output_history, input_history;
} srmpc_pair;

/* The controller's settings: tuning, constraint form, SQP and QP options of the library. */
typedef struct {
  double u_min[2], u_max[2], du_max[2], u_scale[2];
  double wy[2], wu[2]; /* Q / y_scale^2, R / u_scale^2 */
  double omega, K;     /* offset-free filter */
  double backoff_m;
  int correction; /* 0 none, 1 own, 2 nominal */
  int constrained[SRMPC_NUM_MODELS];
  int zone_model[5]; /* RNMPC_MZ: model of zone 1..4 (-1: none); all -1 otherwise */
  /* SQP */
  int max_iterations, max_line_search;
  double step_tolerance, merit_tolerance, armijo, backtrack, penalty_initial, penalty_margin;
  double elastic_weight, feasibility_tolerance, objective_scale;
  /* QP */
  int qp_max_iter, qp_scaling_iters, qp_max_prox_iter;
  double qp_eps_primal, qp_eps_dual, qp_eps_zero, qp_proximal_rho, qp_strict_convexity_tol;
  double qp_nonconvex_tol, qp_eps_prox, qp_eps_unbounded, qp_infinity;
} srmpc_settings;

extern const srmpc_pair srmpc_pairs[SRMPC_NUM_MODELS];
extern const srmpc_settings srmpc_cfg;
/* Zone (1..4) of the steady-state inputs that hold the set-point (H [m], q_c [m3/h]), 0 when
 * the controller does not schedule. */
int srmpc_setpoint_zone(double H_m, double qc_m3h);

#endif /* SRMPC_INTERNAL_H */
