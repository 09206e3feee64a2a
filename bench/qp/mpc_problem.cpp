#include "mpc_problem.h"

#include <Eigen/Eigenvalues>

namespace srmpc::qp::bench {

void MpcQp::Vectors(const Eigen::VectorXd& x0, Eigen::VectorXd* q, Eigen::VectorXd* l,
                    Eigen::VectorXd* u) const {
  // x0 holds the initial state and the set-point: [x(0); r]. The cost tracks r at every step.
  const Eigen::VectorXd free = Phi * x0.head(nx);  // predicted states with U = 0
  const Eigen::VectorXd ref = x0.tail(nx).replicate(horizon, 1);
  *q = Gamma.transpose() * (Qbar * (free - ref));
  const int nbox = nu * horizon;
  const int nout = static_cast<int>(F.rows());
  l->resize(nbox + nout);
  u->resize(nbox + nout);
  l->head(nbox).setConstant(-umax);
  u->head(nbox).setConstant(umax);
  const Eigen::VectorXd ff = F * free;
  l->tail(nout) = -fbound - ff;
  u->tail(nout) = fbound - ff;
}

MpcQp MakeMpcQp(unsigned seed, int m) {
  Rng rng(seed);
  MpcQp mpc;
  const int nx = mpc.nx, nu = mpc.nu, N = mpc.horizon;
  mpc.Ad.resize(nx, nx);
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < nx; ++j) mpc.Ad(i, j) = rng.Normal();
  // Scale to spectral radius 0.98 (a lightly damped plant).
  const double radius = mpc.Ad.eigenvalues().cwiseAbs().maxCoeff();
  mpc.Ad *= 0.98 / radius;
  mpc.Bd.resize(nx, nu);
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < nu; ++j) mpc.Bd(i, j) = rng.Normal();
  mpc.Phi.setZero(nx * N, nx);
  mpc.Gamma.setZero(nx * N, nu * N);
  Eigen::MatrixXd Ak = Eigen::MatrixXd::Identity(nx, nx);
  for (int k = 0; k < N; ++k) {
    Ak = mpc.Ad * Ak;
    mpc.Phi.middleRows(k * nx, nx) = Ak;
    for (int j = 0; j <= k; ++j) {
      Eigen::MatrixXd Apow = Eigen::MatrixXd::Identity(nx, nx);
      for (int p = 0; p < k - j; ++p) Apow = mpc.Ad * Apow;
      mpc.Gamma.block(k * nx, j * nu, nx, nu) = Apow * mpc.Bd;
    }
  }
  mpc.Qbar = Eigen::MatrixXd::Identity(nx * N, nx * N);
  const Eigen::MatrixXd Rbar = 0.1 * Eigen::MatrixXd::Identity(nu * N, nu * N);
  mpc.P = mpc.Gamma.transpose() * mpc.Qbar * mpc.Gamma + Rbar;
  // Output constraints: random unit directions on each predicted state, spread over the
  // horizon.
  const int nbox = nu * N;
  const int nout = m - nbox;
  mpc.F.setZero(nout, nx * N);
  mpc.fbound.resize(nout);
  for (int r = 0; r < nout; ++r) {
    const int k = r % N;
    Eigen::VectorXd dir(nx);
    for (int i = 0; i < nx; ++i) dir[i] = rng.Normal();
    dir.normalize();
    mpc.F.block(r, k * nx, 1, nx) = dir.transpose();
    mpc.fbound[r] = 0.3 + 0.7 * rng.Uniform();
  }
  mpc.A.resize(m, nbox);
  mpc.A.topRows(nbox).setIdentity();
  mpc.A.bottomRows(nout) = mpc.F * mpc.Gamma;
  return mpc;
}

Eigen::VectorXd RandomState(const MpcQp& mpc, Rng* rng) {
  // A small initial state and a set-point well outside the output constraints, so that the
  // optimum presses against several of them.
  Eigen::VectorXd x0(2 * mpc.nx);
  for (int i = 0; i < mpc.nx; ++i) x0[i] = 0.2 * rng->Normal();
  for (int i = 0; i < mpc.nx; ++i) x0[mpc.nx + i] = 2.0 * rng->Normal();
  return x0;
}

}  // namespace srmpc::qp::bench
