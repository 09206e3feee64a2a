// Independent checks of QP results used by the qp tests: KKT conditions and the two
// infeasibility certificates, computed from the problem data only (no solver internals).
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include <Eigen/Core>

namespace srmpc::qp::test {

struct QpData {
  Eigen::MatrixXd P;
  Eigen::VectorXd q;
  Eigen::MatrixXd A;
  Eigen::VectorXd l, u;
};

inline double Inf() { return std::numeric_limits<double>::infinity(); }

// Empty string when (x, y) satisfies the KKT conditions of the QP within tol (relative to
// the size of the terms), else a description of the first violated condition.
inline std::string KktViolation(const QpData& d, const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                                double tol) {
  const Eigen::VectorXd px = d.P * x, aty = d.A.transpose() * y, ax = d.A * x;
  const double scale = std::max({1.0, px.lpNorm<Eigen::Infinity>(), d.q.lpNorm<Eigen::Infinity>(),
                                 aty.lpNorm<Eigen::Infinity>()});
  const double stat = (px + d.q + aty).lpNorm<Eigen::Infinity>();
  if (stat > tol * scale) return "stationarity residual " + std::to_string(stat);
  const double ys = std::max(1.0, y.lpNorm<Eigen::Infinity>());
  for (int i = 0; i < d.A.rows(); ++i) {
    const double bt = tol * std::max(1.0, std::abs(ax[i]));
    if (ax[i] < d.l[i] - bt || ax[i] > d.u[i] + bt) {
      return "row " + std::to_string(i) + " infeasible: " + std::to_string(ax[i]);
    }
    // Dual sign and complementarity (OSQP convention).
    if (y[i] > tol * ys && std::abs(ax[i] - d.u[i]) > bt) {
      return "row " + std::to_string(i) + ": y > 0 but upper bound not active";
    }
    if (y[i] < -tol * ys && std::abs(ax[i] - d.l[i]) > bt) {
      return "row " + std::to_string(i) + ": y < 0 but lower bound not active";
    }
  }
  return "";
}

// Primal infeasibility certificate (OSQP form): A'y = 0 and u'max(y,0) + l'min(y,0) < 0, using
// only finite bounds (y_i > 0 needs u_i finite, y_i < 0 needs l_i finite).
inline std::string PrimalCertificateViolation(const QpData& d, const Eigen::VectorXd& y,
                                              double tol) {
  const double yn = y.lpNorm<Eigen::Infinity>();
  if (!(yn > 0)) return "certificate is zero";
  const Eigen::VectorXd yy = y / yn;
  const double an = std::max(1.0, d.A.cwiseAbs().maxCoeff());
  const double aty = (d.A.transpose() * yy).lpNorm<Eigen::Infinity>();
  if (aty > tol * an) return "|A'y| = " + std::to_string(aty);
  double support = 0.0;
  for (int i = 0; i < yy.size(); ++i) {
    if (yy[i] > tol) {
      if (!std::isfinite(d.u[i])) return "y_i > 0 on a row without upper bound";
      support += d.u[i] * yy[i];
    } else if (yy[i] < -tol) {
      if (!std::isfinite(d.l[i])) return "y_i < 0 on a row without lower bound";
      support += d.l[i] * yy[i];
    }
  }
  if (!(support < -tol)) return "u'y+ + l'y- = " + std::to_string(support) + " is not < 0";
  return "";
}

// Unboundedness certificate: P d = 0, q'd < 0, (A d)_i <= 0 where u_i is finite and >= 0 where
// l_i is finite.
inline std::string DualCertificateViolation(const QpData& d, const Eigen::VectorXd& dir,
                                            double tol) {
  const double dn = dir.lpNorm<Eigen::Infinity>();
  if (!(dn > 0)) return "certificate is zero";
  const Eigen::VectorXd dd = dir / dn;
  const double pn = (d.P * dd).lpNorm<Eigen::Infinity>();
  if (pn > tol * std::max(1.0, d.P.cwiseAbs().maxCoeff())) return "|Pd| = " + std::to_string(pn);
  if (!(d.q.dot(dd) < -tol)) return "q'd = " + std::to_string(d.q.dot(dd)) + " is not < 0";
  const Eigen::VectorXd ad = d.A * dd;
  for (int i = 0; i < ad.size(); ++i) {
    const double t = tol * std::max(1.0, d.A.row(i).cwiseAbs().maxCoeff());
    if (std::isfinite(d.u[i]) && ad[i] > t) return "(Ad)_i > 0 with u_i finite";
    if (std::isfinite(d.l[i]) && ad[i] < -t) return "(Ad)_i < 0 with l_i finite";
  }
  return "";
}

// A random feasible QP: x0 is strictly feasible for the inequality rows, a few rows are
// equalities through x0, a few bounds are infinite. P = M'M has rank `rank` (<= n); box rows
// on every variable keep singular problems bounded.
inline QpData RandomFeasibleQp(int n, int m_general, int rank, unsigned seed,
                               double eq_fraction = 0.1) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  QpData d;
  Eigen::MatrixXd M(rank, n);
  for (int i = 0; i < rank; ++i)
    for (int j = 0; j < n; ++j) M(i, j) = g(rng);
  d.P = M.transpose() * M;
  d.q.resize(n);
  for (int j = 0; j < n; ++j) d.q[j] = 3.0 * g(rng);
  Eigen::VectorXd x0(n);
  for (int j = 0; j < n; ++j) x0[j] = 0.5 * g(rng);
  const int m = m_general + n;
  d.A.setZero(m, n);
  d.l.resize(m);
  d.u.resize(m);
  for (int i = 0; i < m_general; ++i) {
    for (int j = 0; j < n; ++j) d.A(i, j) = g(rng);
    const double ax = d.A.row(i).dot(x0);
    const double r = uni(rng);
    if (r < eq_fraction) {
      d.l[i] = d.u[i] = ax;
    } else {
      d.l[i] = r < 0.4 ? -Inf() : ax - 0.1 - uni(rng);
      d.u[i] = r > 0.8 ? Inf() : ax + 0.1 + uni(rng);
    }
  }
  for (int j = 0; j < n; ++j) {
    d.A(m_general + j, j) = 1.0;
    d.l[m_general + j] = x0[j] - 1.0 - uni(rng);
    d.u[m_general + j] = x0[j] + 1.0 + uni(rng);
  }
  return d;
}

}  // namespace srmpc::qp::test
