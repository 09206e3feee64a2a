#include "srmpc/qp/solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <type_traits>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "dual_active_set.h"
#include "scaling.h"
#include "srmpc/common/error.h"

namespace srmpc::qp {
namespace {

using Clock = std::chrono::steady_clock;
using internal::KernelStatus;
constexpr double kInf = std::numeric_limits<double>::infinity();

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// Throws srmpc::Error("qp::Solver: " + what()) when !ok; the message is only built on failure
// so that the checks cost nothing on the MPC path.
template <typename Message>
void Require(bool ok, const Message& what) {
  if (!ok) {
    if constexpr (std::is_invocable_v<Message>) {
      throw srmpc::Error("qp::Solver: " + std::string(what()));
    } else {
      throw srmpc::Error("qp::Solver: " + std::string(what));
    }
  }
}

}  // namespace

// Internally the solver works on an "internal" problem: the user's problem, plus (elastic
// mode) one slack column per soft row, with soft row i split into
//   a_i'x + s_k >= l_i   (row i),   a_i'x - s_k <= u_i   (row m + 2k),   s_k >= 0 (row m + 2k + 1)
// and cost elastic_weight * s_k. That problem is equilibrated (scaling.h) and handed to the
// dual active-set kernel, directly when P is positive definite, else inside a proximal loop.
struct Solver::Impl {
  Settings settings;
  bool is_setup = false;
  int n = 0, m = 0, ns = 0, ni = 0, mi = 0;
  std::vector<int> soft_of_row;  // per user row: slack index k or -1
  std::vector<int> soft_rows;

  // Internal problem, user units.
  Eigen::MatrixXd Pi, Ai, Ait;  // Ait = Ai' (columns are rows of Ai)
  Eigen::VectorXd qi, li, ui;
  // Scaled internal problem.
  internal::Scaling sc;
  Eigen::MatrixXd Ps, As, Ats, H;
  Eigen::VectorXd qs, ls, us, row_norm;
  bool nonconvex = false, factor_ok = false, prox = false;
  double rho = 0.0;
  internal::DualActiveSet kernel;
  // DecideConvexity's factorisations, kept so that an Update does not allocate.
  Eigen::LLT<Eigen::MatrixXd> convexity_llt;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> convexity_eig;
  std::vector<int> convexity_nonzero;  // SpectrumRange's rows and columns of Ps that are not 0
  Eigen::MatrixXd convexity_block;

  // Warm-start state.
  std::vector<std::int8_t> pending_states;
  bool pending_ws = false;
  bool has_center = false;
  double ax_norm = 0.0;  // |A x|_inf of the last Finalize (user units)
  // Workspaces (sized in Setup).
  Eigen::VectorXd xc, qlin, dx, ybar, ybar_best, tn, tn2, tm, xi, yi;

  Solution sol;
  Info info;

  void BuildMatrices(const Eigen::MatrixXd& P, const Eigen::MatrixXd& A) {
    Pi.setZero(ni, ni);
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i <= j; ++i) {
        Pi(i, j) = P(i, j);
        Pi(j, i) = P(i, j);
      }
    }
    Ai.setZero(mi, ni);
    Ai.topLeftCorner(m, n) = A;
    for (int k = 0; k < ns; ++k) {
      const int i = soft_rows[k];
      Ai(i, n + k) = 1.0;
      Ai.row(m + 2 * k).head(n) = A.row(i);
      Ai(m + 2 * k, n + k) = -1.0;
      Ai(m + 2 * k + 1, n + k) = 1.0;
    }
    Ait = Ai.transpose();
  }

  void BuildVectors(const Eigen::VectorXd& q, const Eigen::VectorXd& l, const Eigen::VectorXd& u) {
    qi.head(n) = q;
    qi.tail(ns).setConstant(settings.elastic_weight);
    auto clean = [&](double v) {
      if (v >= settings.infinity) return kInf;
      if (v <= -settings.infinity) return -kInf;
      return v;
    };
    for (int i = 0; i < m; ++i) {
      li[i] = clean(l[i]);
      ui[i] = clean(u[i]);
    }
    for (int k = 0; k < ns; ++k) {
      const int i = soft_rows[k];
      li[m + 2 * k] = -kInf;
      ui[m + 2 * k] = ui[i];
      ui[i] = kInf;
      li[m + 2 * k + 1] = 0.0;
      ui[m + 2 * k + 1] = kInf;
    }
  }

  void PrepareMatrices() {
    internal::ComputeScaling(Pi, Ai, qi, settings.scaling_iters, &sc, &Ps, &As);
    // Rows to unit Euclidean norm (folded into E): the kernel then measures violations as
    // distances without a division per row.
    row_norm.resize(mi);
    for (int i = 0; i < mi; ++i) {
      const double norm = As.row(i).norm();
      row_norm[i] = norm > 0 ? 1.0 : 0.0;
      if (norm > 0) {
        As.row(i) /= norm;
        sc.E[i] /= norm;
      }
    }
    Ats = As.transpose();
    DecideConvexity();
    H = Ps;
    if (prox) H.diagonal().array() += rho;
    factor_ok = nonconvex ? false : kernel.Factorize(H);
  }

  // Convexity: the spectrum of the scaled P decides between a direct solve (smallest
  // eigenvalue above strict_convexity_tol * max(1, largest)), the proximal loop and
  // kNonConvex. Most MPC QPs are clearly positive definite, which a Cholesky factorisation of
  // Ps - strict_convexity_tol * max(1, |Ps|_inf) I proves (|Ps|_inf bounds the largest
  // eigenvalue) at a tenth of the eigenvalues' cost; only when it fails are they computed.
  void DecideConvexity() {
    nonconvex = false;
    prox = false;
    rho = 0.0;
    if (ni == 0) {
      prox = !(0.0 > settings.strict_convexity_tol);
      rho = prox ? settings.proximal_rho : 0.0;
      return;
    }
    const double bound = std::max(1.0, Ps.cwiseAbs().rowwise().sum().maxCoeff());
    H = Ps;
    H.diagonal().array() -= settings.strict_convexity_tol * bound;
    convexity_llt.compute(H);
    if (convexity_llt.info() == Eigen::Success) return;
    double lmin = 0.0, lmax = 0.0;
    SpectrumRange(&lmin, &lmax);
    const double ref = std::max(1.0, std::abs(lmax));
    nonconvex = lmin < -settings.nonconvex_tol * ref;
    prox = !(lmin > settings.strict_convexity_tol * ref);
    rho = prox ? std::max(settings.proximal_rho, -2.0 * lmin) : 0.0;
  }

  // Smallest and largest eigenvalue of Ps. A row and column of Ps that are identically zero
  // split off an eigenvalue 0, so the spectrum is that of the block of the other rows and
  // columns plus 0: the elastic QP's slack columns (one per soft row, 96 for a controller with
  // four models on the tight envelope) are such zeros, and the eigenvalues of its 12 x 12 block
  // replace those of the whole 108 x 108 matrix (about a millisecond per elastic QP).
  void SpectrumRange(double* lmin, double* lmax) {
    convexity_nonzero.clear();
    for (int j = 0; j < ni; ++j) {
      if ((Ps.col(j).array() != 0.0).any() || (Ps.row(j).array() != 0.0).any()) {
        convexity_nonzero.push_back(j);
      }
    }
    const int nz = static_cast<int>(convexity_nonzero.size());
    if (nz == ni) {
      convexity_eig.compute(Ps, Eigen::EigenvaluesOnly);
    } else if (nz > 0) {
      convexity_block = Ps(convexity_nonzero, convexity_nonzero);
      convexity_eig.compute(convexity_block, Eigen::EigenvaluesOnly);
    }
    *lmin = nz > 0 ? convexity_eig.eigenvalues().minCoeff() : 0.0;
    *lmax = nz > 0 ? convexity_eig.eigenvalues().maxCoeff() : 0.0;
    if (nz < ni) {
      *lmin = std::min(*lmin, 0.0);
      *lmax = std::max(*lmax, 0.0);
    }
  }

  void PrepareVectors() {
    qs = sc.c * (sc.D.array() * qi.array()).matrix();
    ls = (sc.E.array() * li.array()).matrix();
    us = (sc.E.array() * ui.array()).matrix();
  }

  void CheckVectors(const Eigen::VectorXd& q, const Eigen::VectorXd& l,
                    const Eigen::VectorXd& u) const {
    auto size_msg = [](const char* name, Eigen::Index got, int want) {
      return [=] {
        return std::string(name) + " has size " + std::to_string(got) + ", expected " +
               std::to_string(want);
      };
    };
    Require(q.size() == n, size_msg("q", q.size(), n));
    Require(l.size() == m, size_msg("l", l.size(), m));
    Require(u.size() == m, size_msg("u", u.size(), m));
    Require(q.allFinite(), "q is not finite");
    for (int i = 0; i < m; ++i) {
      // NaN fails l <= u; +inf lower or -inf upper bounds make the row unsatisfiable.
      const bool ok = l[i] <= u[i] && l[i] < kInf && u[i] > -kInf;
      Require(ok, [&] {
        return "row " + std::to_string(i) + " has invalid bounds [" + std::to_string(l[i]) + ", " +
               std::to_string(u[i]) + "] (need l <= u, l < +inf, u > -inf, no NaN)";
      });
    }
  }

  void CheckMatrices(const Eigen::MatrixXd& P, const Eigen::MatrixXd& A) const {
    auto dims = [](const char* name, const Eigen::MatrixXd& M, int r, int c) {
      return [&M, name, r, c] {
        return std::string(name) + " is " + std::to_string(M.rows()) + "x" +
               std::to_string(M.cols()) + ", expected " + std::to_string(r) + "x" +
               std::to_string(c);
      };
    };
    Require(P.rows() == n && P.cols() == n, dims("P", P, n, n));
    Require(A.rows() == m && A.cols() == n, dims("A", A, m, n));
    Require(P.allFinite(), "P is not finite");
    Require(A.allFinite(), "A is not finite");
  }

  // States of the user's working set mapped to the internal rows.
  void MapWorkingSet(const std::vector<RowState>& ws) {
    std::fill(pending_states.begin(), pending_states.end(), internal::kSideNone);
    for (int i = 0; i < m; ++i) {
      const RowState st = ws[i];
      const int k = soft_of_row[i];
      switch (st) {
        case RowState::kInactive:
          break;
        case RowState::kLower:
          pending_states[i] = internal::kSideLower;
          break;
        case RowState::kUpper:
          if (k >= 0) {
            pending_states[m + 2 * k] = internal::kSideUpper;
          } else {
            pending_states[i] = internal::kSideUpper;
          }
          break;
        case RowState::kEquality:
          pending_states[i] = internal::kSideEquality;
          break;
      }
    }
  }

  // Whether the scaled direction dx (nonzero) is, within eps_unbounded, a ray along which the
  // objective decreases without bound: P d = 0, q'd < 0, A d in the recession cone.
  bool IsUnboundedRay(const Eigen::VectorXd& d_raw, double norm) {
    const double eps = settings.eps_unbounded;
    tn2.noalias() = Ps * d_raw;
    if (tn2.lpNorm<Eigen::Infinity>() > eps * norm) return false;
    if (qs.dot(d_raw) > -eps * norm) return false;
    tm.noalias() = Ats.transpose() * d_raw;
    for (int i = 0; i < mi; ++i) {
      const double tol = eps * norm * std::max(1.0, row_norm[i]);
      if (std::isfinite(us[i]) && tm[i] > tol) return false;
      if (std::isfinite(ls[i]) && tm[i] < -tol) return false;
    }
    return true;
  }

  // Certificates are checked on the internal problem in user units (Pi, qi, Ai, li, ui), not in
  // the scaled one the kernel saw: with badly scaled data the kernel can conclude infeasibility
  // from rounding, and a certificate that does not verify must not be reported as one. Each sum
  // is compared with kCertificateTol times the largest entry of its row or column (the
  // certificate has |.|_inf = 1), so a column of 1e60 and one of 1 are each judged at their scale.
  static constexpr double kCertificateTol = 1e-6;
  // Entries of a normalised certificate below this are rounding noise (not a weight on a bound).
  static constexpr double kCertificateNoise = 1e-12;

  // y (internal rows, |y|_inf = 1): A'y ~ 0 and u'max(y, 0) + l'min(y, 0) < 0.
  bool PrimalCertificateHolds(const Eigen::Ref<const Eigen::VectorXd>& y) const {
    for (int j = 0; j < ni; ++j) {
      const double r = Ait.row(j).dot(y);
      if (!(std::abs(r) <= kCertificateTol * Ait.row(j).lpNorm<Eigen::Infinity>())) return false;
    }
    double support = 0.0, mag = 0.0;
    for (int i = 0; i < mi; ++i) {
      if (std::abs(y[i]) <= kCertificateNoise) continue;
      const double bound = y[i] > 0 ? ui[i] : li[i];
      if (!std::isfinite(bound)) return false;  // an infinite support: no certificate
      support += bound * y[i];
      mag += std::abs(bound * y[i]);
    }
    return support < -kCertificateTol * mag && support < 0.0;
  }

  // d (internal variables, |d|_inf = 1): P d ~ 0, q'd < 0 and A d in the recession cone of [l, u].
  bool DualCertificateHolds(const Eigen::Ref<const Eigen::VectorXd>& d) const {
    for (int j = 0; j < ni; ++j) {
      const double r = Pi.row(j).dot(d);
      if (!(std::abs(r) <= kCertificateTol * Pi.row(j).lpNorm<Eigen::Infinity>())) return false;
    }
    const double qd = qi.dot(d);
    if (!(qd < -kCertificateTol * qi.lpNorm<Eigen::Infinity>() && qd < 0.0)) return false;
    for (int i = 0; i < mi; ++i) {
      const double ad = Ait.col(i).dot(d);
      const double tol = kCertificateTol * Ait.col(i).lpNorm<Eigen::Infinity>();
      if (std::isfinite(ui[i]) && !(ad <= tol)) return false;
      if (std::isfinite(li[i]) && !(ad >= -tol)) return false;
    }
    return true;
  }

  Status Solve();
  Status SolveOnce(Clock::time_point t0);
  void Finalize(const Eigen::VectorXd& xbar, const Eigen::VectorXd& ybar_in);
  // The pieces of SolveOnce.
  Status Finish(Clock::time_point t0, Status st, const char* message);
  internal::KernelOptions KernelOptionsFor(Clock::time_point t0) const;
  Status KernelFailure(Clock::time_point t0, KernelStatus ks, const Eigen::VectorXd& xbar,
                       const Eigen::VectorXd& ybar_in);
  // The proximal point loop; returns false with *st set when it ended the solve.
  bool SolveProximal(Clock::time_point t0, const internal::KernelOptions& opt, Status* st);
  Status FinishUnbounded(Clock::time_point t0);
  Status AccuracyStatus(Clock::time_point t0);
};

Status Solver::Impl::Solve() {
  const Clock::time_point t0 = Clock::now();
  const bool warm = pending_ws || (settings.warm_start && kernel.num_active() > 0);
  Status st = SolveOnce(t0);
  if (st == Status::kNumericalError && warm && is_setup && factor_ok) {
    // A hot start from a working set that no longer fits the data can break down; the cold
    // start does not depend on it.
    const int iters = info.iterations;
    kernel.ClearActiveSet();
    pending_ws = false;
    has_center = false;
    st = SolveOnce(t0);
    info.iterations += iters;
  }
  return st;
}

Status Solver::Impl::Finish(Clock::time_point t0, Status st, const char* message) {
  info.status = st;
  info.message = message;
  info.solve_time_s = Seconds(t0, Clock::now());
  return st;
}

internal::KernelOptions Solver::Impl::KernelOptionsFor(Clock::time_point t0) const {
  internal::KernelOptions opt;
  opt.eps_primal = settings.eps_primal;
  opt.eps_zero = settings.eps_zero;
  opt.max_iter = settings.max_iter;
  if (settings.time_limit_s > 0) {
    opt.has_deadline = true;
    opt.deadline = t0 + std::chrono::duration_cast<Clock::duration>(
                            std::chrono::duration<double>(settings.time_limit_s));
  }
  return opt;
}

// A kernel stop other than kOptimal, reported with (xbar, ybar_in) as the returned iterate. An
// infeasibility certificate is reported only when it verifies in the original units.
Status Solver::Impl::KernelFailure(Clock::time_point t0, KernelStatus ks,
                                   const Eigen::VectorXd& xbar, const Eigen::VectorXd& ybar_in) {
  switch (ks) {
    case KernelStatus::kInfeasible: {
      tm = (sc.E.array() * kernel.certificate().array()).matrix();
      const double norm = tm.lpNorm<Eigen::Infinity>();
      if (norm > 0) tm /= norm;
      if (!(norm > 0) || !tm.allFinite() || !PrimalCertificateHolds(tm)) {
        Finalize(xbar, ybar_in);
        return Finish(t0, Status::kIllConditioned,
                      "the kernel found no feasible point, but its infeasibility certificate "
                      "does not verify in the original units (ill-conditioned data)");
      }
      for (int i = 0; i < m; ++i) {
        const int k = soft_of_row[i];
        info.primal_certificate[i] = tm[i] + (k >= 0 ? tm[m + 2 * k] : 0.0);
      }
      Finalize(xbar, ybar_in);
      return Finish(t0, Status::kPrimalInfeasible, "primal infeasible (certificate in Info)");
    }
    case KernelStatus::kIterationLimit:
      Finalize(xbar, ybar_in);
      return Finish(t0, Status::kIterationLimit, "iteration limit reached");
    case KernelStatus::kTimeLimit:
      Finalize(xbar, ybar_in);
      return Finish(t0, Status::kTimeLimit, "time limit reached");
    default:
      Finalize(xbar, ybar_in);
      return Finish(t0, Status::kNumericalError, "numerical error in the active-set kernel");
  }
}

// The objective looked unbounded along dx: report the descent ray if it verifies in the
// original units.
Status Solver::Impl::FinishUnbounded(Clock::time_point t0) {
  tn.head(ni) = (sc.D.array() * dx.array()).matrix();
  const double norm = tn.head(ni).lpNorm<Eigen::Infinity>();
  if (norm > 0) tn.head(ni) /= norm;
  // Checked before Finalize, which uses tn as its workspace.
  const bool verified = norm > 0 && tn.head(ni).allFinite() && DualCertificateHolds(tn.head(ni));
  const double user_norm = tn.head(n).lpNorm<Eigen::Infinity>();
  if (verified) info.dual_certificate = tn.head(n) / (user_norm > 0 ? user_norm : 1.0);
  Finalize(kernel.x(), ybar_best);
  if (!verified) {
    return Finish(t0, Status::kIllConditioned,
                  "the objective looked unbounded, but the descent ray does not verify in "
                  "the original units (ill-conditioned data)");
  }
  return Finish(t0, Status::kDualInfeasible, "dual infeasible: unbounded (certificate in Info)");
}

// Proximal point loop: each inner QP min f(x) + rho/2 |x - xc|^2 is strictly convex and hot
// starts from the previous working set and factorization (H does not change).
bool Solver::Impl::SolveProximal(Clock::time_point t0, const internal::KernelOptions& opt,
                                 Status* st) {
  if (!has_center || !settings.warm_start) xc.setZero();
  const double qs_norm = qs.lpNorm<Eigen::Infinity>();
  bool converged = false, unbounded = false, have_best = false;
  KernelStatus ks = KernelStatus::kOptimal;
  for (int outer = 0; outer < settings.max_prox_iter; ++outer) {
    qlin = qs - rho * xc;
    const int iters_before = info.iterations;
    ks = kernel.Solve(qlin, Ats, row_norm, ls, us, opt, &info.iterations);
    ++info.prox_iterations;
    if (ks != KernelStatus::kOptimal) break;
    kernel.Duals(&ybar_best);
    have_best = true;
    dx = kernel.x() - xc;
    const double dxn = dx.lpNorm<Eigen::Infinity>();
    const double xn = kernel.x().lpNorm<Eigen::Infinity>();
    if (!std::isfinite(dxn) || !std::isfinite(xn)) {
      ks = KernelStatus::kNumericalError;
      break;
    }
    if (dxn > 0 && IsUnboundedRay(dx, dxn)) {
      unbounded = true;
      break;
    }
    xc = kernel.x();
    if (dxn <= settings.eps_prox * std::max(1.0, xn)) {
      converged = true;
      break;
    }
    if (outer > 0 && info.iterations == iters_before) {
      // The working set survived a proximal step: finish on its face with projected CG and
      // stop if that is a KKT point of the unregularized problem.
      const bool cg_ok = kernel.PolishOnWorkingSet(Ps, qs, 2 * ni + 10);
      if (cg_ok && kernel.IsKktPoint(Ps, qs, Ats, ls, us, settings.eps_primal, settings.eps_zero)) {
        kernel.Duals(&ybar_best);
        xc = kernel.x();
        converged = true;
        break;
      }
    }
    // Dual residual of the original scaled problem is rho * dx.
    tn.noalias() = Ps * xc;
    const double scale = std::max({1.0, qs_norm, tn.lpNorm<Eigen::Infinity>()});
    if (rho * dxn <= 1e-3 * settings.eps_dual * scale) {
      converged = true;
      break;
    }
  }
  has_center = true;
  if (unbounded) {
    *st = FinishUnbounded(t0);
    return false;
  }
  if (ks != KernelStatus::kOptimal) {
    // Best iterate: the last completed proximal step (feasible) if there is one.
    if (have_best && ks != KernelStatus::kInfeasible) {
      *st = KernelFailure(t0, ks, xc, ybar_best);
      return false;
    }
    kernel.Duals(&ybar);
    *st = KernelFailure(t0, ks, kernel.x(), ybar);
    return false;
  }
  Finalize(xc, ybar_best);
  if (!converged) {
    *st = Finish(t0, Status::kIterationLimit, "proximal iteration limit reached");
    return false;
  }
  return true;
}

// Accuracy check in user units: the active-set solution is exact up to rounding, so a residual
// above 1e-6 relative to |Ax| signals trouble rather than a loose tolerance.
Status Solver::Impl::AccuracyStatus(Clock::time_point t0) {
  if (!std::isfinite(info.primal_residual) || !std::isfinite(info.dual_residual)) {
    return Finish(t0, Status::kNumericalError, "non-finite residual");
  }
  if (info.primal_residual > 1e-6 * std::max(1.0, ax_norm)) {
    return Finish(t0, Status::kSolvedInaccurate, "solved, primal residual above tolerance");
  }
  return Finish(t0, Status::kSolved, "solved");
}

Status Solver::Impl::SolveOnce(Clock::time_point t0) {
  info.iterations = 0;
  info.prox_iterations = 0;
  info.proximal = prox;
  info.primal_certificate.setZero();
  info.dual_certificate.setZero();
  if (!is_setup) return Finish(t0, Status::kNotRun, "Setup() was not called");
  if (nonconvex) {
    sol.x.setZero();
    sol.y.setZero();
    return Finish(t0, Status::kNonConvex, "P has a negative eigenvalue");
  }
  if (!factor_ok) return Finish(t0, Status::kNumericalError, "factorization of P failed");

  const internal::KernelOptions opt = KernelOptionsFor(t0);
  if (pending_ws) {
    kernel.LoadWorkingSet(pending_states.data(), Ats, row_norm, ls, us, settings.eps_zero);
    pending_ws = false;
  } else if (!settings.warm_start) {
    kernel.ClearActiveSet();
  }
  if (!prox) {
    const KernelStatus ks = kernel.Solve(qs, Ats, row_norm, ls, us, opt, &info.iterations);
    kernel.Duals(&ybar);
    if (ks != KernelStatus::kOptimal) return KernelFailure(t0, ks, kernel.x(), ybar);
    Finalize(kernel.x(), ybar);
    has_center = true;
    xc = kernel.x();
  } else {
    Status st = Status::kNotRun;
    if (!SolveProximal(t0, opt, &st)) return st;
  }
  return AccuracyStatus(t0);
}

void Solver::Impl::Finalize(const Eigen::VectorXd& xbar, const Eigen::VectorXd& ybar_in) {
  xi = (sc.D.array() * xbar.array()).matrix();
  yi = (sc.E.array() * ybar_in.array()).matrix() / sc.c;
  // Residuals of the internal problem in user units.
  tm.noalias() = Ai * xi;
  double pres = 0.0;
  for (int i = 0; i < mi; ++i) {
    pres = std::max(pres, std::max(li[i] - tm[i], tm[i] - ui[i]));
  }
  info.primal_residual = pres;
  ax_norm = tm.lpNorm<Eigen::Infinity>();
  tn.noalias() = Pi * xi;
  tn += qi;
  for (int i = 0; i < mi; ++i) {
    if (yi[i] != 0.0) tn += yi[i] * Ait.col(i);  // only working-set rows have y != 0
  }
  info.dual_residual = tn.lpNorm<Eigen::Infinity>();
  // User-facing solution.
  sol.x = xi.head(n);
  tn.head(n).noalias() = Pi.topLeftCorner(n, n) * sol.x;
  info.objective = 0.5 * sol.x.dot(tn.head(n)) + qi.head(n).dot(sol.x);
  const auto& states = kernel.row_state();
  double penalty = 0.0;
  for (int i = 0; i < m; ++i) {
    const int k = soft_of_row[i];
    sol.y[i] = yi[i] + (k >= 0 ? yi[m + 2 * k] : 0.0);
    std::int8_t st = states[i];
    if (k >= 0 && st == internal::kSideNone) st = states[m + 2 * k];
    sol.working_set[i] = static_cast<RowState>(st);
    const double slack = k >= 0 ? std::max(0.0, xi[n + k]) : 0.0;
    sol.elastic_slack[i] = slack;
    penalty += settings.elastic_weight * slack;
  }
  info.elastic_penalty = penalty;
}

Solver::Solver() : impl_(std::make_unique<Impl>()) {}
Solver::~Solver() = default;
Solver::Solver(Solver&&) noexcept = default;
Solver& Solver::operator=(Solver&&) noexcept = default;

void Solver::Setup(const Eigen::MatrixXd& P, const Eigen::VectorXd& q, const Eigen::MatrixXd& A,
                   const Eigen::VectorXd& l, const Eigen::VectorXd& u, const Settings& settings,
                   std::span<const int> soft_rows) {
  const Clock::time_point t0 = Clock::now();
  std::string error;
  Require(settings.IsValid(&error), "invalid settings: " + error);
  Impl& s = *impl_;
  s.is_setup = false;
  s.settings = settings;
  s.n = static_cast<int>(q.size());
  s.m = static_cast<int>(A.rows());
  s.CheckMatrices(P, A);
  s.CheckVectors(q, l, u);
  s.soft_of_row.assign(s.m, -1);
  s.soft_rows.clear();
  for (int i : soft_rows) {
    Require(i >= 0 && i < s.m, "soft row " + std::to_string(i) + " is out of range");
    Require(s.soft_of_row[i] < 0, "soft row " + std::to_string(i) + " is listed twice");
    s.soft_of_row[i] = static_cast<int>(s.soft_rows.size());
    s.soft_rows.push_back(i);
  }
  s.ns = static_cast<int>(s.soft_rows.size());
  s.ni = s.n + s.ns;
  s.mi = s.m + 2 * s.ns;
  s.qi.resize(s.ni);
  s.li.resize(s.mi);
  s.ui.resize(s.mi);
  s.kernel.Allocate(s.ni, s.mi);
  s.BuildMatrices(P, A);
  s.BuildVectors(q, l, u);
  s.PrepareMatrices();
  s.PrepareVectors();
  s.pending_states.assign(s.mi, internal::kSideNone);
  s.pending_ws = false;
  s.has_center = false;
  for (Eigen::VectorXd* v : {&s.xc, &s.qlin, &s.dx, &s.tn, &s.tn2, &s.xi}) v->setZero(s.ni);
  for (Eigen::VectorXd* v : {&s.ybar, &s.ybar_best, &s.tm, &s.yi}) v->setZero(s.mi);
  s.sol.x.setZero(s.n);
  s.sol.y.setZero(s.m);
  s.sol.working_set.assign(s.m, RowState::kInactive);
  s.sol.elastic_slack.setZero(s.m);
  s.info = Info{};
  s.info.primal_certificate.setZero(s.m);
  s.info.dual_certificate.setZero(s.n);
  s.info.proximal = s.prox;
  s.info.setup_time_s = Seconds(t0, Clock::now());
  s.is_setup = true;
}

Status Solver::Solve() { return impl_->Solve(); }

void Solver::Update(const Eigen::VectorXd& q, const Eigen::VectorXd& l, const Eigen::VectorXd& u) {
  Impl& s = *impl_;
  Require(s.is_setup, "Update() before Setup()");
  s.CheckVectors(q, l, u);
  s.BuildVectors(q, l, u);
  s.PrepareVectors();
  s.info.status = Status::kNotRun;
  s.info.message = "Solve() was not called since Update()";
}

void Solver::Update(const Eigen::MatrixXd& P, const Eigen::MatrixXd& A) {
  const Clock::time_point t0 = Clock::now();
  Impl& s = *impl_;
  Require(s.is_setup, "Update() before Setup()");
  s.CheckMatrices(P, A);
  // Keep the working set across the refactorization.
  if (!s.pending_ws) {
    const auto& states = s.kernel.row_state();
    std::copy(states.begin(), states.end(), s.pending_states.begin());
  }
  // The proximal centre is kept in user units.
  s.xi = (s.sc.D.array() * s.xc.array()).matrix();
  s.BuildMatrices(P, A);
  s.PrepareMatrices();
  s.PrepareVectors();
  s.xc = (s.xi.array() / s.sc.D.array()).matrix();
  s.pending_ws = s.settings.warm_start;
  if (!s.pending_ws) s.kernel.ClearActiveSet();
  s.info.status = Status::kNotRun;
  s.info.message = "Solve() was not called since Update()";
  s.info.setup_time_s = Seconds(t0, Clock::now());
}

void Solver::WarmStart(const Eigen::VectorXd& x, const Eigen::VectorXd& y) {
  Impl& s = *impl_;
  Require(s.is_setup, "WarmStart() before Setup()");
  Require(y.size() == s.m, "WarmStart: y has the wrong size");
  std::vector<RowState> ws(s.m, RowState::kInactive);
  for (int i = 0; i < s.m; ++i) {
    if (y[i] == 0.0) continue;
    const bool eq = s.li[i] == s.ui[i] && s.soft_of_row[i] < 0;
    ws[i] = eq ? RowState::kEquality : (y[i] > 0 ? RowState::kUpper : RowState::kLower);
  }
  WarmStart(x, y, ws);
}

void Solver::WarmStart(const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                       const std::vector<RowState>& working_set) {
  Impl& s = *impl_;
  Require(s.is_setup, "WarmStart() before Setup()");
  Require(x.size() == s.n, "WarmStart: x has the wrong size");
  Require(y.size() == s.m, "WarmStart: y has the wrong size");
  Require(static_cast<int>(working_set.size()) == s.m, "WarmStart: working set has the wrong size");
  Require(x.allFinite(), "WarmStart: x is not finite");
  s.MapWorkingSet(working_set);
  s.pending_ws = true;
  s.xc.head(s.n) = (x.array() / s.sc.D.head(s.n).array()).matrix();
  s.xc.tail(s.ns).setZero();
  s.has_center = true;
}

void Solver::ColdStart() {
  Impl& s = *impl_;
  std::fill(s.pending_states.begin(), s.pending_states.end(), internal::kSideNone);
  s.pending_ws = s.is_setup;
  s.has_center = false;
}

const Solution& Solver::solution() const { return impl_->sol; }
const Info& Solver::info() const { return impl_->info; }
const Settings& Solver::settings() const { return impl_->settings; }
int Solver::num_variables() const { return impl_->n; }
int Solver::num_constraints() const { return impl_->m; }

}  // namespace srmpc::qp
