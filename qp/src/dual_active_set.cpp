#include "dual_active_set.h"

#include <cmath>
#include <limits>

namespace srmpc::qp::internal {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Rotates columns a and b of M (length `rows`) by the Givens pair (c, s):
// a <- c a + s b, b <- -s a + c b.
inline void RotateColumns(double* a, double* b, int rows, double c, double s) {
  for (int i = 0; i < rows; ++i) {
    const double ai = a[i], bi = b[i];
    a[i] = c * ai + s * bi;
    b[i] = -s * ai + c * bi;
  }
}

}  // namespace

void DualActiveSet::Allocate(int n, int m) {
  n_ = n;
  m_ = m;
  k_ = 0;
  // llt_ gets its storage at the first Factorize() (in Setup); assigning a sized LLT here would
  // copy Eigen's uninitialized info field (flagged by UBSan).
  J0_.setIdentity(n, n);
  J_.setIdentity(n, n);
  R_.setZero(n, n);
  act_row_.assign(n, -1);
  act_side_.assign(n, kSideNone);
  row_state_.assign(m, kSideNone);
  mult_.setZero(n + 1);
  x_.setZero(n);
  d_.setZero(n);
  z_.setZero(n);
  r_.setZero(n);
  np_.setZero(n);
  w_.setZero(n);
  tq_.setZero(n);
  s_.setZero(m);
  threshold_.setZero(m);
  for (Eigen::VectorXd* v : {&cg_r_, &cg_z_, &cg_d_, &cg_pd_}) v->setZero(n);
  certificate_.setZero(m);
}

bool DualActiveSet::Factorize(const Eigen::MatrixXd& H) {
  llt_.compute(H);
  if (llt_.info() != Eigen::Success) return false;
  // J0 = L^{-T}: solve L' J0 = I.
  J0_.setIdentity();
  llt_.matrixU().solveInPlace(J0_);
  if (!J0_.allFinite()) return false;
  ClearActiveSet();
  return true;
}

void DualActiveSet::ClearActiveSet() {
  J_ = J0_;
  k_ = 0;
  std::fill(row_state_.begin(), row_state_.end(), kSideNone);
}

void DualActiveSet::Normal(const Eigen::MatrixXd& At, int row, std::int8_t side,
                           Eigen::VectorXd* n) const {
  if (side == kSideUpper) {
    *n = -At.col(row);
  } else {
    *n = At.col(row);
  }
}

double DualActiveSet::Rhs(const Eigen::VectorXd& l, const Eigen::VectorXd& u, int row,
                          std::int8_t side) {
  return side == kSideUpper ? -u[row] : l[row];
}

bool DualActiveSet::AddFromD(int row, std::int8_t side, double multiplier, double normal_norm,
                             double eps_zero) {
  if (k_ >= n_) return false;
  // Zero d(k+1..n-1) from the bottom up; each rotation acts on two columns of J.
  for (int j = n_ - 1; j > k_; --j) {
    const double a = d_[j - 1], b = d_[j];
    if (b == 0.0) continue;
    const double h = std::sqrt(a * a + b * b);  // entries are O(1) after scaling
    const double c = a / h, s = b / h;
    d_[j - 1] = h;
    d_[j] = 0.0;
    RotateColumns(J_.col(j - 1).data(), J_.col(j).data(), n_, c, s);
  }
  if (std::abs(d_[k_]) <= eps_zero * std::max(1.0, normal_norm)) return false;
  R_.col(k_).head(k_ + 1) = d_.head(k_ + 1);
  act_row_[k_] = row;
  act_side_[k_] = side;
  mult_[k_] = multiplier;
  row_state_[row] = side;
  ++k_;
  return true;
}

void DualActiveSet::Drop(int pos) {
  row_state_[act_row_[pos]] = kSideNone;
  for (int j = pos; j + 1 < k_; ++j) {
    R_.col(j).head(j + 2) = R_.col(j + 1).head(j + 2);
    act_row_[j] = act_row_[j + 1];
    act_side_[j] = act_side_[j + 1];
    mult_[j] = mult_[j + 1];
  }
  --k_;
  // R is now upper Hessenberg from column pos on; restore it with rotations on rows (j, j+1)
  // and the matching columns of J.
  for (int j = pos; j < k_; ++j) {
    const double a = R_(j, j), b = R_(j + 1, j);
    if (b == 0.0) continue;
    const double h = std::sqrt(a * a + b * b);
    const double c = a / h, s = b / h;
    R_(j, j) = h;
    R_(j + 1, j) = 0.0;
    for (int col = j + 1; col < k_; ++col) {
      const double rj = R_(j, col), rj1 = R_(j + 1, col);
      R_(j, col) = c * rj + s * rj1;
      R_(j + 1, col) = -s * rj + c * rj1;
    }
    RotateColumns(J_.col(j).data(), J_.col(j + 1).data(), n_, c, s);
  }
  R_.col(k_).setZero();
}

void DualActiveSet::LoadWorkingSet(const std::int8_t* states, const Eigen::MatrixXd& At,
                                   const Eigen::VectorXd& row_norm, const Eigen::VectorXd& l,
                                   const Eigen::VectorXd& u, double eps_zero) {
  ClearActiveSet();
  for (int pass = 0; pass < 2; ++pass) {
    for (int i = 0; i < m_ && k_ < n_; ++i) {
      std::int8_t st = states[i];
      if (st == kSideNone || row_state_[i] != kSideNone) continue;
      const bool is_eq = std::isfinite(l[i]) && l[i] == u[i];
      if ((pass == 0) != is_eq) continue;
      if (is_eq) st = kSideEquality;
      if (st == kSideLower && !std::isfinite(l[i])) continue;
      if (st == kSideUpper && !std::isfinite(u[i])) continue;
      if (st == kSideEquality && !is_eq) continue;
      Normal(At, i, st, &np_);
      d_.noalias() = J_.transpose() * np_;
      AddFromD(i, st, 0.0, row_norm[i], eps_zero);
    }
  }
}

void DualActiveSet::WorkingSetSolution(const Eigen::VectorXd& q, const Eigen::VectorXd& l,
                                       const Eigen::VectorXd& u) {
  // With x = J w the objective is 1/2|w|^2 + (J'q)'w and the working set reads R'w1 = b.
  tq_.noalias() = J_.transpose() * q;
  for (int j = 0; j < k_; ++j) w_[j] = Rhs(l, u, act_row_[j], act_side_[j]);
  if (k_ > 0) {
    R_.topLeftCorner(k_, k_).transpose().triangularView<Eigen::Lower>().solveInPlace(w_.head(k_));
  }
  w_.tail(n_ - k_) = -tq_.tail(n_ - k_);
  x_.noalias() = J_ * w_;
  // Multipliers: R u = w1 + J1'q.
  if (k_ > 0) {
    r_.head(k_) = w_.head(k_) + tq_.head(k_);
    R_.topLeftCorner(k_, k_).triangularView<Eigen::Upper>().solveInPlace(r_.head(k_));
    mult_.head(k_) = r_.head(k_);
  }
}

// Equality rows enter the working set first (free multipliers, never dropped). A dependent
// equality is left out; if it is inconsistent the main loop finds it violated.
void DualActiveSet::AddEqualityRows(const Eigen::MatrixXd& At, const Eigen::VectorXd& row_norm,
                                    const Eigen::VectorXd& l, const Eigen::VectorXd& u,
                                    double eps_zero) {
  for (int i = 0; i < m_ && k_ < n_; ++i) {
    if (row_state_[i] != kSideNone || !std::isfinite(l[i]) || l[i] != u[i]) continue;
    if (row_norm[i] == 0.0) continue;
    Normal(At, i, kSideEquality, &np_);
    d_.noalias() = J_.transpose() * np_;
    AddFromD(i, kSideEquality, 0.0, row_norm[i], eps_zero);
  }
}

// The equality-constrained optimum on the working set; drops inequalities whose multiplier has
// the wrong sign until it is dual feasible.
void DualActiveSet::FixDualSigns(const Eigen::VectorXd& q, const Eigen::VectorXd& l,
                                 const Eigen::VectorXd& u, double eps_zero, int* iterations) {
  while (true) {
    WorkingSetSolution(q, l, u);
    double worst = 0.0, scale = 1.0;
    for (int j = 0; j < k_; ++j) scale = std::max(scale, std::abs(mult_[j]));
    int pos = -1;
    for (int j = 0; j < k_; ++j) {
      if (act_side_[j] == kSideEquality) continue;
      if (mult_[j] < -eps_zero * scale && mult_[j] < worst) {
        worst = mult_[j];
        pos = j;
      }
    }
    if (pos < 0) {
      for (int j = 0; j < k_; ++j) {
        if (act_side_[j] != kSideEquality && mult_[j] < 0.0) mult_[j] = 0.0;
      }
      return;
    }
    Drop(pos);
    ++*iterations;
  }
}

// Violation thresholds eps_primal * max(1, |finite bounds|) per row.
void DualActiveSet::SetViolationThresholds(const Eigen::VectorXd& l, const Eigen::VectorXd& u,
                                           double eps_primal) {
  for (int i = 0; i < m_; ++i) {
    double b = 1.0;
    if (std::isfinite(l[i])) b = std::max(b, std::abs(l[i]));
    if (std::isfinite(u[i])) b = std::max(b, std::abs(u[i]));
    threshold_[i] = eps_primal * b;
  }
}

// Most violated constraint outside the working set (-1: none), and the side it violates. The
// rows are scaled to unit norm (see solver.cpp), so the violation is the distance to the
// constraint's hyperplane; ties go to the lowest row index, which keeps the choice
// deterministic.
int DualActiveSet::MostViolatedRow(const Eigen::MatrixXd& At, const Eigen::VectorXd& l,
                                   const Eigen::VectorXd& u, std::int8_t* side) {
  s_.noalias() = At.transpose() * x_;
  int p = -1;
  *side = kSideNone;
  const double* sp = s_.data();
  const double* lp = l.data();
  const double* upp = u.data();
  const double* thr = threshold_.data();
  const std::int8_t* st = row_state_.data();
  double best = 0.0;
  for (int i = 0; i < m_; ++i) {
    const double v = std::max(lp[i] - sp[i], sp[i] - upp[i]);
    if (v > best && v > thr[i] && st[i] == kSideNone) {
      best = v;
      p = i;
    }
  }
  if (p >= 0) *side = lp[p] - sp[p] > sp[p] - upp[p] ? kSideLower : kSideUpper;
  return p;
}

// n_p is a nonpositive combination of the working set: p can never be satisfied. Farkas
// multipliers: 1 on p, -r_j on the working set.
void DualActiveSet::FarkasCertificate(int p, std::int8_t p_side) {
  certificate_.setZero();
  auto put = [&](int row, std::int8_t side, double lambda) {
    certificate_[row] += side == kSideUpper ? lambda : -lambda;
  };
  put(p, p_side, 1.0);
  for (int j = 0; j < k_; ++j) put(act_row_[j], act_side_[j], -r_[j]);
}

bool DualActiveSet::AddViolatedRow(int p, std::int8_t p_side, const Eigen::MatrixXd& At,
                                   const Eigen::VectorXd& row_norm, const Eigen::VectorXd& l,
                                   const Eigen::VectorXd& u, const KernelOptions& opt,
                                   int* iterations, KernelStatus* status) {
  int& iters = *iterations;
  const double eps_zero = opt.eps_zero;
  Normal(At, p, p_side, &np_);
  const double b = Rhs(l, u, p, p_side);
  const double nn = row_norm[p] * row_norm[p];
  double up = 0.0;
  while (true) {
    if (iters >= opt.max_iter) {
      *status = KernelStatus::kIterationLimit;
      return false;
    }
    d_.noalias() = J_.transpose() * np_;
    if (k_ < n_) {
      z_.noalias() = J_.rightCols(n_ - k_) * d_.tail(n_ - k_);
    } else {
      z_.setZero();  // a full working set leaves no primal direction
    }
    if (k_ > 0) {
      r_.head(k_) = d_.head(k_);
      R_.topLeftCorner(k_, k_).triangularView<Eigen::Upper>().solveInPlace(r_.head(k_));
    }
    // Dual step length: largest t keeping the inequality multipliers nonnegative.
    double rmax = 0.0;
    for (int j = 0; j < k_; ++j) rmax = std::max(rmax, std::abs(r_[j]));
    const double r_tol = eps_zero * std::max(1.0, rmax);
    double t1 = kInf;
    int block = -1;
    for (int j = 0; j < k_; ++j) {
      if (act_side_[j] == kSideEquality || r_[j] <= r_tol) continue;
      const double ratio = std::max(0.0, mult_[j]) / r_[j];
      if (ratio < t1 || (ratio == t1 && act_row_[j] < act_row_[block])) {
        t1 = ratio;
        block = j;
      }
    }
    // Primal step length: the full step that makes constraint p active.
    const double zn = z_.dot(np_);
    const double slack = np_.dot(x_) - b;
    double t2 = kInf;
    const bool z_zero = zn <= eps_zero * std::max(1.0, nn) || z_.lpNorm<Eigen::Infinity>() == 0.0;
    if (!z_zero) t2 = std::max(0.0, -slack) / zn;

    if (block < 0 && z_zero) {
      FarkasCertificate(p, p_side);
      *status = KernelStatus::kInfeasible;
      return false;
    }
    if (z_zero) {
      // Pure dual step: shift weight onto p and drop the blocking constraint.
      mult_.head(k_) -= t1 * r_.head(k_);
      up += t1;
      Drop(block);
      ++iters;
      continue;
    }
    const double t = std::min(t1, t2);
    x_ += t * z_;
    mult_.head(k_) -= t * r_.head(k_);
    up += t;
    if (t2 <= t1) {
      if (!AddFromD(p, p_side, up, row_norm[p], eps_zero)) {
        *status = KernelStatus::kNumericalError;
        return false;
      }
      ++iters;
      return true;
    }
    Drop(block);
    ++iters;
  }
}

KernelStatus DualActiveSet::Solve(const Eigen::VectorXd& q, const Eigen::MatrixXd& At,
                                  const Eigen::VectorXd& row_norm, const Eigen::VectorXd& l,
                                  const Eigen::VectorXd& u, const KernelOptions& opt,
                                  int* iterations) {
  AddEqualityRows(At, row_norm, l, u, opt.eps_zero);
  FixDualSigns(q, l, u, opt.eps_zero, iterations);
  SetViolationThresholds(l, u, opt.eps_primal);
  // x and the multipliers were just computed from the factorization, so the first "no row
  // violated" needs no refinement pass.
  bool refined = true;
  while (true) {
    if (*iterations >= opt.max_iter) return KernelStatus::kIterationLimit;
    if (opt.has_deadline && std::chrono::steady_clock::now() >= opt.deadline) {
      return KernelStatus::kTimeLimit;
    }
    if (!x_.allFinite()) return KernelStatus::kNumericalError;
    std::int8_t p_side = kSideNone;
    const int p = MostViolatedRow(At, l, u, &p_side);
    if (p >= 0 && row_norm[p] == 0.0) {
      // A zero row that is violated proves infeasibility on its own.
      certificate_.setZero();
      certificate_[p] = p_side == kSideLower ? -1.0 : 1.0;
      return KernelStatus::kInfeasible;
    }
    if (p < 0) {
      if (refined) return KernelStatus::kOptimal;
      // Iterative refinement: recompute x and the multipliers from the factorization of the
      // final working set (removing the drift of the incremental updates) and check again.
      refined = true;
      FixDualSigns(q, l, u, opt.eps_zero, iterations);
      continue;
    }
    refined = false;
    KernelStatus status = KernelStatus::kOptimal;
    if (!AddViolatedRow(p, p_side, At, row_norm, l, u, opt, iterations, &status)) return status;
  }
}

bool DualActiveSet::PolishOnWorkingSet(const Eigen::MatrixXd& P, const Eigen::VectorXd& q,
                                       int max_steps) {
  const int nf = n_ - k_;  // dimension of the face
  if (nf == 0) return true;
  auto project = [&](const Eigen::VectorXd& r, Eigen::VectorXd* z) {
    // z = J2 J2' r: the H^{-1}-projection of r onto the null space of the working set.
    d_.head(nf).noalias() = J_.rightCols(nf).transpose() * r;
    z->noalias() = J_.rightCols(nf) * d_.head(nf);
  };
  cg_r_.noalias() = P * x_;
  cg_r_ += q;
  project(cg_r_, &cg_z_);
  double rz = cg_r_.dot(cg_z_);
  const double stop = 1e-26 * std::max(1.0, q.squaredNorm());
  if (rz <= stop) return true;
  cg_d_ = -cg_z_;
  for (int it = 0; it < max_steps; ++it) {
    cg_pd_.noalias() = P * cg_d_;
    const double curvature = cg_d_.dot(cg_pd_);
    if (!(curvature > 1e-14 * cg_d_.squaredNorm())) return false;
    const double alpha = rz / curvature;
    x_ += alpha * cg_d_;
    cg_r_ += alpha * cg_pd_;
    project(cg_r_, &cg_z_);
    const double rz_new = cg_r_.dot(cg_z_);
    if (rz_new <= stop) return true;
    cg_d_ = -cg_z_ + (rz_new / rz) * cg_d_;
    rz = rz_new;
  }
  return false;  // not converged within max_steps
}

bool DualActiveSet::IsKktPoint(const Eigen::MatrixXd& P, const Eigen::VectorXd& q,
                               const Eigen::MatrixXd& At, const Eigen::VectorXd& l,
                               const Eigen::VectorXd& u, double eps_primal, double eps_zero) {
  if (!x_.allFinite()) return false;
  s_.noalias() = At.transpose() * x_;
  for (int i = 0; i < m_; ++i) {
    double b = 1.0;
    if (std::isfinite(l[i])) b = std::max(b, std::abs(l[i]));
    if (std::isfinite(u[i])) b = std::max(b, std::abs(u[i]));
    const double tol = eps_primal * b;
    if (s_[i] < l[i] - tol || s_[i] > u[i] + tol) return false;
  }
  // Multipliers from J'(Px + q) = [R mult; 0].
  cg_r_.noalias() = P * x_;
  cg_r_ += q;
  tq_.noalias() = J_.transpose() * cg_r_;
  // Stationarity on the face: the reduced gradient J2'(Px + q) must vanish.
  const double qn = std::max(1.0, q.lpNorm<Eigen::Infinity>());
  if (k_ < n_ && tq_.tail(n_ - k_).norm() > 1e-10 * qn) return false;
  if (k_ > 0) {
    r_.head(k_) = tq_.head(k_);
    R_.topLeftCorner(k_, k_).triangularView<Eigen::Upper>().solveInPlace(r_.head(k_));
  }
  // Note the sign: stationarity is Px + q = N mult with mult >= 0 for n'x >= b.
  double scale = 1.0;
  for (int j = 0; j < k_; ++j) scale = std::max(scale, std::abs(r_[j]));
  for (int j = 0; j < k_; ++j) {
    if (act_side_[j] != kSideEquality && r_[j] < -1e3 * eps_zero * scale) return false;
  }
  for (int j = 0; j < k_; ++j) {
    mult_[j] = act_side_[j] == kSideEquality ? r_[j] : std::max(0.0, r_[j]);
  }
  return true;
}

void DualActiveSet::Duals(Eigen::VectorXd* y) const {
  y->setZero();
  for (int j = 0; j < k_; ++j) {
    const double mu = mult_[j];
    (*y)[act_row_[j]] = act_side_[j] == kSideUpper ? mu : -mu;
  }
}

}  // namespace srmpc::qp::internal
