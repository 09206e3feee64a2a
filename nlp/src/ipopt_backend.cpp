#include "srmpc/nlp/ipopt_backend.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "srmpc/common/error.h"
#include "srmpc/common/summary.h"
#include "srmpc/common/timing.h"
#include "srmpc/common/validation.h"

#ifdef SRMPC_HAVE_IPOPT
#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#endif

namespace srmpc::nlp {
namespace {

// Bounds at or beyond this are absent (srmpc::qp's convention); IPOPT treats |b| >= 1e19
// (nlp_{lower,upper}_bound_inf) as absent.
constexpr double kAbsent = 1e20;
constexpr double kIpoptInfinity = 2e19;

double ToIpoptBound(double b) {
  if (b >= kAbsent) return kIpoptInfinity;
  if (b <= -kAbsent) return -kIpoptInfinity;
  return b;
}

double Violation(const Eigen::VectorXd& a, const Eigen::VectorXd& l, const Eigen::VectorXd& u) {
  double v = 0;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    if (std::abs(l[i]) < kAbsent) v = std::max(v, l[i] - a[i]);
    if (std::abs(u[i]) < kAbsent) v = std::max(v, a[i] - u[i]);
  }
  return v;
}

#ifdef SRMPC_HAVE_IPOPT
using Ipopt::Index;
using Ipopt::Number;

// The TNLP view of an NlpProblem. IPOPT asks for f, grad f, g and J separately, flagging a new
// x; one NlpProblem::Evaluate serves all of them at the same x (with derivatives when any
// derivative is asked for).
class Adapter : public Ipopt::TNLP {
 public:
  Adapter(NlpProblem* p, const Eigen::VectorXd& x0, bool use_hessian)
      : p_(p),
        n_(p->num_variables()),
        m_(p->num_constraints()),
        x0_(x0),
        use_hessian_(use_hessian) {
    p_->GetBounds(&xl_, &xu_, &cl_, &cu_);
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = n_;
    m = m_;
    nnz_jac = n_ * m_;
    nnz_h = use_hessian_ ? n_ * (n_ + 1) / 2 : 0;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index n, Number* xl, Number* xu, Index m, Number* gl, Number* gu) override {
    for (Index j = 0; j < n; ++j) {
      xl[j] = ToIpoptBound(xl_[j]);
      xu[j] = ToIpoptBound(xu_[j]);
    }
    for (Index i = 0; i < m; ++i) {
      gl[i] = ToIpoptBound(cl_[i]);
      gu[i] = ToIpoptBound(cu_[i]);
    }
    return true;
  }
  bool get_starting_point(Index n, bool init_x, Number* x, bool, Number*, Number*, Index, bool,
                          Number*) override {
    if (init_x) {
      for (Index j = 0; j < n; ++j) x[j] = std::clamp(x0_[j], xl_[j], xu_[j]);
    }
    return true;
  }
  bool eval_f(Index, const Number* x, bool new_x, Number& f) override {
    if (!Ensure(x, new_x, false)) return false;
    f = ev_.f;
    return true;
  }
  bool eval_grad_f(Index n, const Number* x, bool new_x, Number* g) override {
    if (!Ensure(x, new_x, true)) return false;
    Eigen::Map<Eigen::VectorXd>(g, n) = ev_.grad;
    return true;
  }
  bool eval_g(Index, const Number* x, bool new_x, Index m, Number* g) override {
    if (!Ensure(x, new_x, false)) return false;
    Eigen::Map<Eigen::VectorXd>(g, m) = ev_.c;
    return true;
  }
  bool eval_jac_g(Index, const Number* x, bool new_x, Index, Index, Index* ir, Index* jc,
                  Number* values) override {
    if (values == nullptr) {
      Index k = 0;
      for (Index i = 0; i < m_; ++i) {
        for (Index j = 0; j < n_; ++j, ++k) {
          ir[k] = i;
          jc[k] = j;
        }
      }
      return true;
    }
    if (!Ensure(x, new_x, true)) return false;
    Index k = 0;
    for (Index i = 0; i < m_; ++i) {
      for (Index j = 0; j < n_; ++j) values[k++] = ev_.jac(i, j);
    }
    return true;
  }
  bool eval_h(Index, const Number* x, bool new_x, Number obj_factor, Index m, const Number* lambda,
              bool, Index, Index* ir, Index* jc, Number* values) override {
    if (values == nullptr) {
      Index k = 0;
      for (Index i = 0; i < n_; ++i) {
        for (Index j = 0; j <= i; ++j, ++k) {
          ir[k] = i;
          jc[k] = j;
        }
      }
      return true;
    }
    // NlpProblem::Hessian may reuse what Evaluate computed at this x.
    if (!Ensure(x, new_x, true)) return false;
    const Eigen::Map<const Eigen::VectorXd> xv(x, n_);
    const Eigen::VectorXd y = Eigen::Map<const Eigen::VectorXd>(lambda, m);
    if (!p_->Hessian(xv, obj_factor, y, &H_) || !H_.allFinite()) return false;
    Index k = 0;
    for (Index i = 0; i < n_; ++i) {
      for (Index j = 0; j <= i; ++j) values[k++] = H_(i, j);
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number* z_L,
                         const Number* z_U, Index m, const Number*, const Number* lambda,
                         Number obj, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    x_final_ = Eigen::Map<const Eigen::VectorXd>(x, n);
    y_bounds_ =
        Eigen::Map<const Eigen::VectorXd>(z_U, n) - Eigen::Map<const Eigen::VectorXd>(z_L, n);
    y_constraints_ = Eigen::Map<const Eigen::VectorXd>(lambda, m);
    f_ = obj;
    finalized_ = true;
  }

  bool finalized() const { return finalized_; }
  const Eigen::VectorXd& x_final() const { return x_final_; }
  const Eigen::VectorXd& y_bounds() const { return y_bounds_; }
  const Eigen::VectorXd& y_constraints() const { return y_constraints_; }
  double f() const { return f_; }
  int evaluations() const { return evaluations_; }
  const Eigen::VectorXd& xl() const { return xl_; }
  const Eigen::VectorXd& xu() const { return xu_; }
  const Eigen::VectorXd& cl() const { return cl_; }
  const Eigen::VectorXd& cu() const { return cu_; }

 private:
  bool Ensure(const Number* x, bool new_x, bool derivatives) {
    const Eigen::Map<const Eigen::VectorXd> xv(x, n_);
    if (new_x || !have_values_ || xv != at_) have_values_ = have_derivatives_ = false;
    if (derivatives ? have_derivatives_ : have_values_) return true;
    ++evaluations_;
    if (!p_->Evaluate(xv, derivatives, &ev_) || !std::isfinite(ev_.f)) return false;
    at_ = xv;
    have_values_ = true;
    have_derivatives_ = derivatives;
    return true;
  }

  NlpProblem* p_;
  int n_, m_;
  Eigen::VectorXd x0_, xl_, xu_, cl_, cu_, at_;
  bool use_hessian_;
  NlpEvaluation ev_;
  Eigen::MatrixXd H_;
  bool have_values_ = false, have_derivatives_ = false;
  int evaluations_ = 0;
  bool finalized_ = false;
  Eigen::VectorXd x_final_, y_bounds_, y_constraints_;
  double f_ = 0;
};
#endif

}  // namespace

std::string IpoptBackend::Summary::BriefReport() const {
  return BriefReportLine(
      ToString(status), message,
      {{"iterations", double(iterations)}, {"max_violation", max_violation}, {"time_ms", time_ms}});
}

const char* ToString(IpoptBackend::Status status) {
  using S = IpoptBackend::Status;
  switch (status) {
    case S::kNotRun:
      return "not_run";
    case S::kSolved:
      return "solved";
    case S::kAcceptable:
      return "acceptable";
    case S::kIterationLimit:
      return "iteration_limit";
    case S::kTimeLimit:
      return "time_limit";
    case S::kInfeasible:
      return "infeasible";
    case S::kFailed:
      return "failed";
    case S::kUnavailable:
      return "unavailable";
  }
  return "unknown";
}

bool IpoptBackend::Options::IsValid(std::string* error) const {
  if (!(tolerance > 0 && tolerance < 1)) return Fail(error, "ipopt.tolerance: must be in (0, 1)");
  if (!(constraint_tolerance > 0 && constraint_tolerance < 1)) {
    return Fail(error, "ipopt.constraint_tolerance: must be in (0, 1)");
  }
  if (max_iterations < 1) return Fail(error, "ipopt.max_iterations: must be >= 1");
  if (!(time_limit_s >= 0)) return Fail(error, "ipopt.time_limit_s: must be >= 0");
  if (print_level < 0 || print_level > 12)
    return Fail(error, "ipopt.print_level: must be in 0..12");
  return true;
}

struct IpoptBackend::Impl {
  Options options;
#ifdef SRMPC_HAVE_IPOPT
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  bool initialized = false;
  bool hessian_exact = false;  // the app's current hessian_approximation
#endif
};

bool IpoptBackend::Available() {
#ifdef SRMPC_HAVE_IPOPT
  return true;
#else
  return false;
#endif
}

IpoptBackend::IpoptBackend() : IpoptBackend(Options()) {}
IpoptBackend::IpoptBackend(const Options& options) : impl_(std::make_unique<Impl>()) {
  std::string error;
  if (!options.IsValid(&error)) throw Error(error);
  impl_->options = options;
}
IpoptBackend::~IpoptBackend() = default;
IpoptBackend::IpoptBackend(IpoptBackend&&) noexcept = default;
IpoptBackend& IpoptBackend::operator=(IpoptBackend&&) noexcept = default;

#ifdef SRMPC_HAVE_IPOPT
namespace {

// A fresh IPOPT application with the backend's options; false when IPOPT cannot initialise.
bool CreateApplication(const IpoptBackend::Options& options, bool exact_hessian,
                       Ipopt::SmartPtr<Ipopt::IpoptApplication>* app) {
  *app = IpoptApplicationFactory();
  auto ipopt_options = (*app)->Options();
  ipopt_options->SetIntegerValue("print_level", options.print_level);
  ipopt_options->SetStringValue("sb", "yes");
  ipopt_options->SetNumericValue("tol", options.tolerance);
  ipopt_options->SetNumericValue("constr_viol_tol", options.constraint_tolerance);
  ipopt_options->SetIntegerValue("max_iter", options.max_iterations);
  if (options.time_limit_s > 0)
    ipopt_options->SetNumericValue("max_cpu_time", options.time_limit_s);
  ipopt_options->SetStringValue("hessian_approximation",
                                exact_hessian ? "exact" : "limited-memory");
  if (options.warm_start_point) {
    ipopt_options->SetNumericValue("bound_push", 1e-9);
    ipopt_options->SetNumericValue("bound_frac", 1e-9);
  }
  return (*app)->Initialize() == Ipopt::Solve_Succeeded;
}

IpoptBackend::Status StatusOf(Ipopt::ApplicationReturnStatus status) {
  using S = IpoptBackend::Status;
  switch (status) {
    case Ipopt::Solve_Succeeded:
      return S::kSolved;
    case Ipopt::Solved_To_Acceptable_Level:
      return S::kAcceptable;
    case Ipopt::Maximum_Iterations_Exceeded:
      return S::kIterationLimit;
    case Ipopt::Maximum_CpuTime_Exceeded:
      return S::kTimeLimit;
    case Ipopt::Infeasible_Problem_Detected:
      return S::kInfeasible;
    default:
      return S::kFailed;
  }
}

// The solution, multipliers and the violation at it, when IPOPT reached finalize_solution.
void CollectSolution(const Adapter& adapter, NlpProblem* problem, Eigen::VectorXd* x,
                     IpoptBackend::Summary* summary) {
  if (!adapter.finalized()) return;
  *x = adapter.x_final();
  summary->f = adapter.f();
  summary->y_constraints = adapter.y_constraints();
  summary->y_bounds = adapter.y_bounds();
  NlpEvaluation at_solution;
  if (problem->Evaluate(*x, false, &at_solution)) {
    summary->max_violation = std::max(Violation(at_solution.c, adapter.cl(), adapter.cu()),
                                      Violation(*x, adapter.xl(), adapter.xu()));
  }
}

}  // namespace
#endif

void IpoptBackend::Solve(NlpProblem* problem, Eigen::VectorXd* x, Summary* summary) {
  const auto t0 = Clock::now();
  Summary local;
  Summary& result = summary ? *summary : local;
  result = Summary();
#ifndef SRMPC_HAVE_IPOPT
  (void)problem;
  (void)x;
  result.status = Status::kUnavailable;
  result.message = "srmpc was built without IPOPT (pkg-config ipopt not found)";
#else
  Impl& state = *impl_;
  const int n = problem->num_variables();
  if (n < 1 || x->size() != n) {
    result.status = Status::kFailed;
    result.message = "the start point does not match the problem's n";
    return;
  }
  // The application is created once and kept (IPOPT's set-up is most of a small solve's time);
  // only a change of Hessian mode needs a new one.
  const bool exact =
      state.options.use_problem_hessian && problem->hessian_kind() != NlpHessian::kNone;
  if (!state.initialized || exact != state.hessian_exact) {
    state.initialized = CreateApplication(state.options, exact, &state.app);
    if (!state.initialized) {
      result.status = Status::kFailed;
      result.message = "IPOPT could not be initialized";
      result.time_ms = MsSince(t0);
      return;
    }
    state.hessian_exact = exact;
  }
  Ipopt::SmartPtr<Adapter> adapter = new Adapter(problem, *x, exact);
  const Ipopt::ApplicationReturnStatus ipopt_status = state.app->OptimizeTNLP(adapter);
  result.ipopt_status = static_cast<int>(ipopt_status);
  result.status = StatusOf(ipopt_status);
  result.message = std::string("IPOPT returned status ") + std::to_string(result.ipopt_status) +
                   " (" + ToString(result.status) + ")";
  if (Ipopt::IsValid(state.app->Statistics()))
    result.iterations = state.app->Statistics()->IterationCount();
  result.evaluations = adapter->evaluations();
  CollectSolution(*adapter, problem, x, &result);
#endif
  result.time_ms = MsSince(t0);
}

}  // namespace srmpc::nlp
