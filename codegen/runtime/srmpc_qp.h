/* The QP solver of the embedded controller (srmpc_qp.c): the library's srmpc::qp::Solver,
 * set up once, updated and re-solved with its working set as the warm start. Internal. */
#ifndef SRMPC_QP_H
#define SRMPC_QP_H

#include "srmpc_internal.h"

/* Statuses, in the order of srmpc::qp::Status. */
enum {
  SRMPC_QP_NOT_RUN,
  SRMPC_QP_SOLVED,
  SRMPC_QP_SOLVED_INACCURATE,
  SRMPC_QP_PRIMAL_INFEASIBLE,
  SRMPC_QP_DUAL_INFEASIBLE,
  SRMPC_QP_NONCONVEX,
  SRMPC_QP_ITERATION_LIMIT,
  SRMPC_QP_TIME_LIMIT,
  SRMPC_QP_NUMERICAL_ERROR,
  SRMPC_QP_ILL_CONDITIONED
};

/* min 1/2 x'Px + q'x s.t. l <= A x <= u with n variables and m rows (P n x n, A m x n, both
 * row-major); the rows listed in soft_rows are elastic (exact L1 price elastic_weight). */
void srmpc_qp_setup(srmpc_qp* s, int n, int m, const double* P, const double* q, const double* A,
                    const double* l, const double* u, double elastic_weight, const int* soft_rows,
                    int num_soft);
/* New P and A (the working set is kept for the next solve), then new q, l, u. */
void srmpc_qp_update_matrices(srmpc_qp* s, const double* P, const double* A);
void srmpc_qp_update_vectors(srmpc_qp* s, const double* q, const double* l, const double* u);
int srmpc_qp_solve(srmpc_qp* s);
/* 1 when every one of v[0..n) is finite (shared by the QP and the controller runtime). */
int srmpc_all_finite(const double* v, int n);
/* Solved or solved inaccurately: the solution is usable. */
#define SRMPC_QP_USABLE(st) ((st) == SRMPC_QP_SOLVED || (st) == SRMPC_QP_SOLVED_INACCURATE)

#endif /* SRMPC_QP_H */
