// MPC-shaped random QPs for bench_qp: a condensed linear MPC with nu = 2 inputs over a horizon
// of N = 6 steps (n = 12 decision variables), box constraints on every input and linear output
// constraints |G x_k| <= g on the predicted states, 200 rows in all.
#pragma once

#include <Eigen/Core>

#include "srmpc/common/random.h"

namespace srmpc::qp::bench {

struct MpcQp {
  int nx = 4, nu = 2, horizon = 6;
  Eigen::MatrixXd Ad, Bd;      // x+ = Ad x + Bd u
  Eigen::MatrixXd Phi, Gamma;  // stacked predictions X = Phi x0 + Gamma U
  Eigen::MatrixXd P, A;        // QP matrices (fixed across MPC steps)
  Eigen::MatrixXd F;           // rows of output constraints on the stacked states
  Eigen::VectorXd fbound;      // |F X| <= fbound
  Eigen::MatrixXd Qbar;        // stacked state weight
  double umax = 0.5;
  // q, l, u for x0 = [initial state; set-point] (size 2 nx).
  void Vectors(const Eigen::VectorXd& x0, Eigen::VectorXd* q, Eigen::VectorXd* l,
               Eigen::VectorXd* u) const;
};

// A random stable system and constraint set; m = 200 rows in total.
MpcQp MakeMpcQp(unsigned seed, int m = 200);

// A random [initial state; set-point] that makes a good number of constraints active.
Eigen::VectorXd RandomState(const MpcQp& mpc, Rng* rng);

}  // namespace srmpc::qp::bench
