#include "srmpc/qp/settings.h"

#include <cmath>
#include <sstream>

#include "srmpc/common/validation.h"
#include "srmpc/qp/types.h"

namespace srmpc::qp {
namespace {

// "qp.<field>: must be in <range> (got value)", through the one validation helper.
bool FailRange(std::string* error, const char* field, double value, const char* range) {
  std::ostringstream os;
  os << "qp." << field << ": must be in " << range << " (got " << value << ")";
  return Fail(error, os.str());
}

}  // namespace

bool Settings::IsValid(std::string* error) const {
  auto finite = [](double v) { return std::isfinite(v); };
  if (max_iter < 1) return FailRange(error, "max_iter", max_iter, "[1, inf)");
  if (!finite(time_limit_s) || time_limit_s < 0)
    return FailRange(error, "time_limit_s", time_limit_s, "[0, inf)");
  if (!finite(eps_primal) || eps_primal <= 0 || eps_primal > 1e-2)
    return FailRange(error, "eps_primal", eps_primal, "(0, 1e-2]");
  if (!finite(eps_dual) || eps_dual <= 0 || eps_dual > 1e-2)
    return FailRange(error, "eps_dual", eps_dual, "(0, 1e-2]");
  if (!finite(eps_zero) || eps_zero <= 0 || eps_zero > 1e-4)
    return FailRange(error, "eps_zero", eps_zero, "(0, 1e-4]");
  if (scaling_iters < 0 || scaling_iters > 100)
    return FailRange(error, "scaling_iters", scaling_iters, "[0, 100]");
  if (!finite(proximal_rho) || proximal_rho < 1e-12 || proximal_rho > 1)
    return FailRange(error, "proximal_rho", proximal_rho, "[1e-12, 1]");
  if (!finite(strict_convexity_tol) || strict_convexity_tol < 0 || strict_convexity_tol >= 1)
    return FailRange(error, "strict_convexity_tol", strict_convexity_tol, "[0, 1)");
  if (!finite(nonconvex_tol) || nonconvex_tol < 0 || nonconvex_tol >= 1)
    return FailRange(error, "nonconvex_tol", nonconvex_tol, "[0, 1)");
  if (max_prox_iter < 1) return FailRange(error, "max_prox_iter", max_prox_iter, "[1, inf)");
  if (!finite(eps_prox) || eps_prox <= 0 || eps_prox > 1e-3)
    return FailRange(error, "eps_prox", eps_prox, "(0, 1e-3]");
  if (!finite(eps_unbounded) || eps_unbounded <= 0 || eps_unbounded > 1e-2)
    return FailRange(error, "eps_unbounded", eps_unbounded, "(0, 1e-2]");
  if (!finite(elastic_weight) || elastic_weight <= 0)
    return FailRange(error, "elastic_weight", elastic_weight, "(0, inf)");
  if (std::isnan(infinity) || infinity < 1e10)
    return FailRange(error, "infinity", infinity, "[1e10, inf]");
  if (error) error->clear();
  return true;
}

const char* ToString(Status status) {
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

std::string Info::BriefReport() const {
  std::ostringstream out;
  out << ToString(status) << " (" << message << "), " << iterations << " iterations, "
      << prox_iterations << " proximal, primal residual " << primal_residual << ", dual residual "
      << dual_residual << ", " << solve_time_s * 1e3 << " ms";
  return out.str();
}

}  // namespace srmpc::qp
