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

void PreScaleColumns(Scaling* s, Eigen::MatrixXd* Ps, Eigen::MatrixXd* As) {
  const int n = static_cast<int>(Ps->rows());
  const int m = static_cast<int>(As->rows());
  Eigen::VectorXd dcol(n), erow(m);
  for (int sweep = 0; sweep < kMaxPreSweeps; ++sweep) {
    bool changed = false;
    for (int j = 0; j < n; ++j) {
      double norm = Ps->col(j).lpNorm<Eigen::Infinity>();
      if (m > 0) norm = std::max(norm, As->col(j).lpNorm<Eigen::Infinity>());
      dcol[j] = OutOfRange(norm) ? PowerOfTwoInverse(norm, 2) : 1.0;
      changed = changed || dcol[j] != 1.0;
    }
    for (int i = 0; i < m; ++i) {
      const double norm = As->row(i).lpNorm<Eigen::Infinity>();
      erow[i] = OutOfRange(norm) ? PowerOfTwoInverse(norm, 2) : 1.0;
      changed = changed || erow[i] != 1.0;
    }
    if (!changed) return;
    *Ps = dcol.asDiagonal() * (*Ps) * dcol.asDiagonal();
    *As = erow.asDiagonal() * (*As) * dcol.asDiagonal();
    s->D.array() *= dcol.array();
    s->E.array() *= erow.array();
  }
}

}  // namespace

void ComputeScaling(const Eigen::MatrixXd& P, const Eigen::MatrixXd& A, const Eigen::VectorXd& q,
                    int iterations, Scaling* s, Eigen::MatrixXd* Ps, Eigen::MatrixXd* As) {
  const int n = static_cast<int>(P.rows());
  const int m = static_cast<int>(A.rows());
  s->D.setOnes(n);
  s->E.setOnes(m);
  s->c = 1.0;
  *Ps = P;
  *As = A;
  if (iterations > 0) {
    const double cost_norm =
        std::max(n > 0 ? Ps->lpNorm<Eigen::Infinity>() : 0.0, q.lpNorm<Eigen::Infinity>());
    if (OutOfRange(cost_norm)) {
      s->c = PowerOfTwoInverse(cost_norm, 1);
      *Ps *= s->c;
    }
    PreScaleColumns(s, Ps, As);
  }
  Eigen::VectorXd dcol(n), erow(m);
  for (int it = 0; it < iterations; ++it) {
    for (int j = 0; j < n; ++j) {
      double norm = n > 0 ? Ps->col(j).lpNorm<Eigen::Infinity>() : 0.0;
      if (m > 0) norm = std::max(norm, As->col(j).lpNorm<Eigen::Infinity>());
      dcol[j] = 1.0 / std::sqrt(Clamp(norm));
    }
    for (int i = 0; i < m; ++i) {
      erow[i] = 1.0 / std::sqrt(Clamp(As->row(i).lpNorm<Eigen::Infinity>()));
    }
    *Ps = dcol.asDiagonal() * (*Ps) * dcol.asDiagonal();
    *As = erow.asDiagonal() * (*As) * dcol.asDiagonal();
    s->D.array() *= dcol.array();
    s->E.array() *= erow.array();
  }
  if (iterations > 0) {
    // Cost scaling: bring the larger of the mean column norm of P and |D q| to about 1.
    double mean_col = 0.0;
    for (int j = 0; j < n; ++j) mean_col += Ps->col(j).lpNorm<Eigen::Infinity>();
    mean_col = n > 0 ? mean_col / n : 0.0;
    const double qn = s->c * (s->D.array() * q.array()).matrix().lpNorm<Eigen::Infinity>();
    const double cost_norm = std::max(mean_col, qn);
    // Column scaling of extreme data can leave the cost far from 1 again: exact powers of two.
    const double c =
        OutOfRange(cost_norm) ? PowerOfTwoInverse(cost_norm, 1) : 1.0 / Clamp(cost_norm);
    s->c *= c;
    *Ps *= c;
  }
}

}  // namespace srmpc::qp::internal
