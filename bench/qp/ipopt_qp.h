// IPOPT (3.11, C++ TNLP interface) on a dense QP, the reference solver of bench_qp. Rows of A
// with a single nonzero become variable bounds; the others are linear constraints with a
// constant Jacobian and a constant Hessian.
#pragma once

#include <string>

#include "srmpc/qp/problem_io.h"

namespace srmpc::qp::bench {

struct IpoptResult {
  bool ok = false;  // IPOPT reported Solve_Succeeded / Solved_To_Acceptable_Level
  std::string status;
  double objective = 0.0;  // includes r
  double seconds = 0.0;    // wall time of OptimizeTNLP
  int iterations = 0;
};

IpoptResult SolveWithIpopt(const Problem& p, double tol = 1e-8);

}  // namespace srmpc::qp::bench
