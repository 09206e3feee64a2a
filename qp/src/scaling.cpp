#include "scaling.h"

#include <algorithm>
#include <cmath>

namespace srmpc::qp::internal {
namespace {

// Norms below this are treated as 1 so that empty rows/columns are left alone; scale factors
// are kept within [1/kMaxScale, kMaxScale] per sweep, as OSQP does.
constexpr double kMinNorm = 1e-4;
constexpr double kMaxScale = 1e4;

double Clamp(double norm) {
  if (norm < kMinNorm) return 1.0;
  return std::min(norm, kMaxScale);
}

// Data beyond these magnitudes (entries like 1e60 or 1e-60) cannot be equilibrated by the
// clamped sweeps (a factor of at most 1e4 per sweep), and the kernel's absolute tolerances then
// decide on nonsense. Such data is first brought near 1 by powers of two (exact, no rounding):
// the cost (P and q together, which leaves the minimiser unchanged), then columns and rows. Data
// inside [kTinyNorm, kHugeNorm] is never touched by this step, so ordinary problems are scaled
// exactly as before.
constexpr double kTinyNorm = 1e-8;
constexpr double kHugeNorm = 1e8;
constexpr int kMaxPreSweeps = 16;

bool OutOfRange(double norm) { return norm > 0 && (norm < kTinyNorm || norm > kHugeNorm); }

// 2^-round(log2(norm) / root): the power of two that brings `norm` near 1 when applied `root`
// times (root = 2 for a symmetric D P D, 1 otherwise).
double PowerOfTwoInverse(double norm, int root) {
  return std::ldexp(1.0, -static_cast<int>(std::lround(std::log2(norm) / root)));
}

// Infinity norms of the columns of the symmetric P and of the columns and rows of A. Every
// sweep needs them after it scaled, so they are taken in the same pass as the scaling, in
// storage (column) order: for the small dense MPC QPs this set-up is a third of a controller
// sample, and a second pass (or rows read with a stride) would be most of it.
using Norms = ScalingWorkspace;

void MeasureColumn(const Eigen::MatrixXd& Ps, const Eigen::MatrixXd& As, Eigen::Index j,
                   Norms* norms) {
  norms->p_col[j] = Ps.col(j).lpNorm<Eigen::Infinity>();
  if (As.rows() == 0) return;
  const auto column = As.col(j).cwiseAbs();
  norms->a_col[j] = column.maxCoeff();
  norms->a_row = norms->a_row.cwiseMax(column);
}

void ResetNorms(Eigen::Index n, Eigen::Index m, Norms* norms) {
  norms->p_col.setZero(n);
  norms->a_col.setZero(n);
  norms->a_row.setZero(m);
}

void Measure(const Eigen::MatrixXd& Ps, const Eigen::MatrixXd& As, Norms* norms) {
  ResetNorms(Ps.cols(), As.rows(), norms);
  for (Eigen::Index j = 0; j < Ps.cols(); ++j) MeasureColumn(Ps, As, j, norms);
}

// Ps <- diag(d) Ps diag(d), As <- diag(e) As diag(d) (every entry (d_i x_ij) d_j, the rounding
// of Eigen's diagonal-product expression), then the norms of the result; D and E take the
// factors.
void ScaleAndMeasure(const Eigen::VectorXd& d, const Eigen::VectorXd& e, Scaling* s,
                     Eigen::MatrixXd* Ps, Eigen::MatrixXd* As, Norms* norms) {
  const Eigen::Index n = Ps->cols(), m = As->rows();
  ResetNorms(n, m, norms);
  for (Eigen::Index j = 0; j < n; ++j) {
    Ps->col(j) = (d.array() * Ps->col(j).array()) * d[j];
    if (m > 0) As->col(j) = (e.array() * As->col(j).array()) * d[j];
    MeasureColumn(*Ps, *As, j, norms);
  }
  s->D.array() *= d.array();
  s->E.array() *= e.array();
}

// Brings columns and rows whose norms are outside [kTinyNorm, kHugeNorm] near 1 by powers of
// two, sweep by sweep, until none is.
void PreScaleColumns(Scaling* s, Eigen::MatrixXd* Ps, Eigen::MatrixXd* As, Norms* norms) {
  const Eigen::Index n = Ps->rows();
  const Eigen::Index m = As->rows();
  Eigen::VectorXd& dcol = norms->d;
  Eigen::VectorXd& erow = norms->e;
  for (int sweep = 0; sweep < kMaxPreSweeps; ++sweep) {
    bool changed = false;
    for (Eigen::Index j = 0; j < n; ++j) {
      const double norm = norms->Column(j);
      dcol[j] = OutOfRange(norm) ? PowerOfTwoInverse(norm, 2) : 1.0;
      changed = changed || dcol[j] != 1.0;
    }
    for (Eigen::Index i = 0; i < m; ++i) {
      erow[i] = OutOfRange(norms->a_row[i]) ? PowerOfTwoInverse(norms->a_row[i], 2) : 1.0;
      changed = changed || erow[i] != 1.0;
    }
    if (!changed) return;
    ScaleAndMeasure(dcol, erow, s, Ps, As, norms);
  }
}

// Cost scaling: brings the larger of the mean column norm of P and |D q| to about 1.
void ScaleCost(const Eigen::VectorXd& q, const Norms& norms, Scaling* s, Eigen::MatrixXd* Ps) {
  const Eigen::Index n = Ps->cols();
  double mean_col = 0.0;
  for (Eigen::Index j = 0; j < n; ++j) mean_col += norms.p_col[j];
  mean_col = n > 0 ? mean_col / static_cast<double>(n) : 0.0;
  const double qn = s->c * (s->D.array() * q.array()).matrix().lpNorm<Eigen::Infinity>();
  const double cost_norm = std::max(mean_col, qn);
  // Column scaling of extreme data can leave the cost far from 1 again: exact powers of two.
  const double c = OutOfRange(cost_norm) ? PowerOfTwoInverse(cost_norm, 1) : 1.0 / Clamp(cost_norm);
  s->c *= c;
  *Ps *= c;
}

}  // namespace

void ComputeScaling(const Eigen::MatrixXd& P, const Eigen::MatrixXd& A, const Eigen::VectorXd& q,
                    int iterations, Scaling* s, Eigen::MatrixXd* Ps, Eigen::MatrixXd* As) {
  const Eigen::Index n = P.rows();
  const Eigen::Index m = A.rows();
  s->D.setOnes(n);
  s->E.setOnes(m);
  s->c = 1.0;
  *Ps = P;
  *As = A;
  if (iterations <= 0) return;
  Norms& norms = s->workspace;
  norms.d.resize(n);
  norms.e.resize(m);
  Measure(*Ps, *As, &norms);
  const double p_norm = n > 0 ? norms.p_col.maxCoeff() : 0.0;
  const double cost_norm = std::max(p_norm, q.lpNorm<Eigen::Infinity>());
  if (OutOfRange(cost_norm)) {
    s->c = PowerOfTwoInverse(cost_norm, 1);
    *Ps *= s->c;
    Measure(*Ps, *As, &norms);
  }
  PreScaleColumns(s, Ps, As, &norms);
  for (int it = 0; it < iterations; ++it) {
    for (Eigen::Index j = 0; j < n; ++j) norms.d[j] = 1.0 / std::sqrt(Clamp(norms.Column(j)));
    for (Eigen::Index i = 0; i < m; ++i) norms.e[i] = 1.0 / std::sqrt(Clamp(norms.a_row[i]));
    ScaleAndMeasure(norms.d, norms.e, s, Ps, As, &norms);
  }
  ScaleCost(q, norms, s, Ps);
}

}  // namespace srmpc::qp::internal
