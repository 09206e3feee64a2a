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
    const double qn = (s->D.array() * q.array()).matrix().lpNorm<Eigen::Infinity>();
    s->c = 1.0 / Clamp(std::max(mean_col, qn));
    *Ps *= s->c;
  }
}

}  // namespace srmpc::qp::internal
