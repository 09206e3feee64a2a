#include "srmpc/qp/settings.h"

#include <cmath>
#include <sstream>

#include "srmpc/qp/types.h"

namespace srmpc::qp {
namespace {

// Appends a range violation to *error; returns false so checks can be chained with &&.
bool Fail(std::string* error, const char* field, double value, const char* range) {
  if (error) {
    std::ostringstream os;
    os << "qp::Settings::" << field << " = " << value << " is out of range " << range;
    *error = os.str();
  }
  return false;
}

}  // namespace

bool Settings::IsValid(std::string* error) const {
  auto finite = [](double v) { return std::isfinite(v); };
  if (max_iter < 1) return Fail(error, "max_iter", max_iter, "[1, inf)");
  if (!finite(time_limit_s) || time_limit_s < 0)
    return Fail(error, "time_limit_s", time_limit_s, "[0, inf)");
  if (!finite(eps_primal) || eps_primal <= 0 || eps_primal > 1e-2)
    return Fail(error, "eps_primal", eps_primal, "(0, 1e-2]");
  if (!finite(eps_dual) || eps_dual <= 0 || eps_dual > 1e-2)
    return Fail(error, "eps_dual", eps_dual, "(0, 1e-2]");
  if (!finite(eps_zero) || eps_zero <= 0 || eps_zero > 1e-4)
    return Fail(error, "eps_zero", eps_zero, "(0, 1e-4]");
  if (scaling_iters < 0 || scaling_iters > 100)
    return Fail(error, "scaling_iters", scaling_iters, "[0, 100]");
  if (!finite(proximal_rho) || proximal_rho < 1e-12 || proximal_rho > 1)
    return Fail(error, "proximal_rho", proximal_rho, "[1e-12, 1]");
  if (!finite(strict_convexity_tol) || strict_convexity_tol < 0 || strict_convexity_tol >= 1)
    return Fail(error, "strict_convexity_tol", strict_convexity_tol, "[0, 1)");
  if (!finite(nonconvex_tol) || nonconvex_tol < 0 || nonconvex_tol >= 1)
    return Fail(error, "nonconvex_tol", nonconvex_tol, "[0, 1)");
  if (max_prox_iter < 1) return Fail(error, "max_prox_iter", max_prox_iter, "[1, inf)");
  if (!finite(eps_prox) || eps_prox <= 0 || eps_prox > 1e-3)
    return Fail(error, "eps_prox", eps_prox, "(0, 1e-3]");
  if (!finite(eps_unbounded) || eps_unbounded <= 0 || eps_unbounded > 1e-2)
    return Fail(error, "eps_unbounded", eps_unbounded, "(0, 1e-2]");
  if (!finite(elastic_weight) || elastic_weight <= 0)
    return Fail(error, "elastic_weight", elastic_weight, "(0, inf)");
  if (std::isnan(infinity) || infinity < 1e10)
    return Fail(error, "infinity", infinity, "[1e10, inf]");
  if (error) error->clear();
  return true;
}

const char* StatusName(Status status) {
  switch (status) {
    case Status::kNotRun:
      return "not_run";
    case Status::kSolved:
      return "solved";
    case Status::kSolvedInaccurate:
      return "solved_inaccurate";
    case Status::kPrimalInfeasible:
      return "primal_infeasible";
    case Status::kDualInfeasible:
      return "dual_infeasible";
    case Status::kNonConvex:
      return "non_convex";
    case Status::kIterationLimit:
      return "iteration_limit";
    case Status::kTimeLimit:
      return "time_limit";
    case Status::kNumericalError:
      return "numerical_error";
    case Status::kIllConditioned:
      return "ill_conditioned";
  }
  return "unknown";
}

}  // namespace srmpc::qp
