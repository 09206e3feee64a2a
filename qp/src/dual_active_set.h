// The numerical core of srmpc::qp: the Goldfarb–Idnani dual active-set method for a strictly
// convex QP  min 1/2 x'Hx + q'x  s.t.  l <= A x <= u  (H positive definite).
//
// Each two-sided row gives two one-sided constraints n'x >= b: the lower side (n = a_i, b = l_i)
// and the upper side (n = -a_i, b = -u_i); an equality row (l_i = u_i) enters the working set
// once with a free multiplier. The working set is kept as the factorization
//     J = L^{-T} Q,   J' N = [R; 0]
// (H = L L', N the active normals), which a constraint addition updates with Givens rotations
// applied to J'n and a drop restores with Givens rotations on R — O(n^2) per change, never a
// refactorization. All storage is allocated by Allocate(); Solve() does not allocate.
#pragma once

#include <chrono>
#include <cstdint>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

namespace srmpc::qp::internal {

enum class KernelStatus { kOptimal, kInfeasible, kIterationLimit, kTimeLimit, kNumericalError };

// Side codes stored per row (same values as RowState).
inline constexpr std::int8_t kSideNone = 0;
inline constexpr std::int8_t kSideLower = -1;
inline constexpr std::int8_t kSideUpper = 1;
inline constexpr std::int8_t kSideEquality = 2;

struct KernelOptions {
  double eps_primal = 1e-9;
  double eps_zero = 1e-12;
  int max_iter = 100000;
  bool has_deadline = false;
  std::chrono::steady_clock::time_point deadline{};
};

class DualActiveSet {
 public:
  // n variables, m rows. Allocates everything.
  void Allocate(int n, int m);

  // Factorizes H = L L' and resets the working set. Returns false when H is not positive
  // definite (numerically).
  bool Factorize(const Eigen::MatrixXd& H);

  // Empties the working set (J = L^{-T}, R empty).
  void ClearActiveSet();

  // Empties the working set and re-enters the rows whose state is not kSideNone (equalities
  // first), skipping any normal that is linearly dependent on the ones already in. Only the
  // factorization changes; Solve() computes x and the multipliers.
  void LoadWorkingSet(const std::int8_t* states, const Eigen::MatrixXd& At,
                      const Eigen::VectorXd& row_norm, const Eigen::VectorXd& l,
                      const Eigen::VectorXd& u, double eps_zero);

  // Solves from the current working set. At is A' (n x m: column i is row i of A); its rows
  // must have unit Euclidean norm or be zero, row_norm holds those norms (1 or 0), l/u the bounds
  // (+-inf allowed), eq[i] whether row i is an equality. `iterations` counts working-set changes.
  KernelStatus Solve(const Eigen::VectorXd& q, const Eigen::MatrixXd& At,
                     const Eigen::VectorXd& row_norm, const Eigen::VectorXd& l,
                     const Eigen::VectorXd& u, const KernelOptions& options, int* iterations);

  // Minimizes 1/2 x'Px + q'x over the affine set of the current working set, starting from
  // x(), by projected preconditioned conjugate gradients with the constraint preconditioner
  // [H N; N' 0] already factorized (H = P + rho I). This finishes a proximal loop whose
  // working set has settled in a few O(n^2) steps instead of many slow proximal steps.
  // Returns false if a direction of nonpositive curvature of P on the face appeared (x() is
  // then left at the last CG iterate, still on the face).
  bool PolishOnWorkingSet(const Eigen::MatrixXd& P, const Eigen::VectorXd& q, int max_steps);

  // True when x() satisfies every row within eps_primal and the multipliers of
  // P x + q = N mult (recomputed here) have the right signs: x() is then a KKT point of
  // min 1/2 x'Px + q'x s.t. l <= A x <= u.
  bool IsKktPoint(const Eigen::MatrixXd& P, const Eigen::VectorXd& q, const Eigen::MatrixXd& At,
                  const Eigen::VectorXd& l, const Eigen::VectorXd& u, double eps_primal,
                  double eps_zero);

  const Eigen::VectorXd& x() const { return x_; }
  // Multipliers per row in the OSQP convention (y > 0 upper active, y < 0 lower active).
  void Duals(Eigen::VectorXd* y) const;
  // After kInfeasible: y per row with A'y = 0 and u'y+ + l'y- < 0 (not normalized).
  const Eigen::VectorXd& certificate() const { return certificate_; }
  const std::vector<std::int8_t>& row_state() const { return row_state_; }
  int num_active() const { return k_; }

 private:
  // Normal n and right-hand side b of the one-sided constraint n'x >= b for (row, side).
  void Normal(const Eigen::MatrixXd& At, int row, std::int8_t side, Eigen::VectorXd* n) const;
  static double Rhs(const Eigen::VectorXd& l, const Eigen::VectorXd& u, int row, std::int8_t side);
  // Adds the constraint whose J'n is in d_ (rotates d_ and J). Returns false if dependent.
  bool AddFromD(int row, std::int8_t side, double multiplier, double normal_norm, double eps_zero);
  // Removes working-set position `pos`.
  void Drop(int pos);
  // x and the multipliers of the equality-constrained QP on the current working set.
  void WorkingSetSolution(const Eigen::VectorXd& q, const Eigen::VectorXd& l,
                          const Eigen::VectorXd& u);
  // The pieces of Solve (dual_active_set.cpp), in the order it runs them.
  void AddEqualityRows(const Eigen::MatrixXd& At, const Eigen::VectorXd& row_norm,
                       const Eigen::VectorXd& l, const Eigen::VectorXd& u, double eps_zero);
  void FixDualSigns(const Eigen::VectorXd& q, const Eigen::VectorXd& l, const Eigen::VectorXd& u,
                    double eps_zero, int* iterations);
  void SetViolationThresholds(const Eigen::VectorXd& l, const Eigen::VectorXd& u,
                              double eps_primal);
  int MostViolatedRow(const Eigen::MatrixXd& At, const Eigen::VectorXd& l, const Eigen::VectorXd& u,
                      std::int8_t* side);
  void FarkasCertificate(int p, std::int8_t p_side);
  // Steps until row p enters the working set (true) or the kernel stops (*status).
  bool AddViolatedRow(int p, std::int8_t p_side, const Eigen::MatrixXd& At,
                      const Eigen::VectorXd& row_norm, const Eigen::VectorXd& l,
                      const Eigen::VectorXd& u, const KernelOptions& opt, int* iterations,
                      KernelStatus* status);

  int n_ = 0, m_ = 0, k_ = 0;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::MatrixXd J0_;  // L^{-T}
  Eigen::MatrixXd J_;
  Eigen::MatrixXd R_;
  std::vector<int> act_row_;
  std::vector<std::int8_t> act_side_;
  std::vector<std::int8_t> row_state_;
  Eigen::VectorXd mult_;  // multipliers of the working set (size n)
  Eigen::VectorXd x_, d_, z_, r_, np_, w_, tq_, s_, threshold_;
  Eigen::VectorXd cg_r_, cg_z_, cg_d_, cg_pd_;
  Eigen::VectorXd certificate_;
};

}  // namespace srmpc::qp::internal
