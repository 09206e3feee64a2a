#include "srmpc/sr_engine/constant_fitter.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include <ceres/ceres.h>
#include <ceres/tiny_solver.h>

#include "srmpc/common/error.h"
#include "srmpc/common/summary.h"
#include "srmpc/common/validation.h"

namespace srmpc::sr {

const char* ToString(FitStatus status) {
  switch (status) {
    case FitStatus::kNotRun:
      return "not_run";
    case FitStatus::kNoConstants:
      return "no_constants";
    case FitStatus::kImproved:
      return "improved";
    case FitStatus::kNotImproved:
      return "not_improved";
    case FitStatus::kFailed:
      return "failed";
  }
  return "unknown";
}

std::string FitSummary::BriefReport() const {
  return BriefReportLine(ToString(status), message,
                         {{"iterations", double(iterations)},
                          {"evaluations", double(evaluations)},
                          {"initial_loss", initial_loss},
                          {"final_loss", final_loss}});
}

bool ConstantFitOptions::IsValid(std::string* error) const {
  if (max_iterations < 1) return Fail(error, "constant_fit.max_iterations: must be >= 1");
  if (restarts < 0) return Fail(error, "constant_fit.restarts: must be >= 0");
  if (!(parameter_tolerance >= 0))
    return Fail(error, "constant_fit.parameter_tolerance: must be >= 0");
  if (num_fitted < -1) return Fail(error, "constant_fit.num_fitted: must be >= -1");
  return true;
}

bool ConstantRefitOptions::IsValid(std::string* error) const {
  if (max_iterations < 1) return Fail(error, "constant_refit.max_iterations: must be >= 1");
  if (!(max_seconds >= 0)) return Fail(error, "constant_refit.max_seconds: must be >= 0");
  if (num_fitted < -1) return Fail(error, "constant_refit.num_fitted: must be >= -1");
  return true;
}

namespace {

constexpr double kFailedResidual = 1e300;

// The residual function TinySolver calls: r_i = f(x_i; c) - y_i, J column-major (rows x k).
class Residuals {
 public:
  using Scalar = double;
  enum { NUM_RESIDUALS = Eigen::Dynamic, NUM_PARAMETERS = Eigen::Dynamic };

  // Fits constants [0, num_fitted) (all when num_fitted < 0); the others stay at e's values.
  Residuals(const Expression& e, const DataView& x, const double* y, int num_fitted = -1)
      : e_(e),
        x_(x),
        y_(y),
        k_(num_fitted < 0 ? static_cast<int>(e.constants.size()) : num_fitted),
        n_(static_cast<int>(e.constants.size())) {}

  int NumResiduals() const { return static_cast<int>(x_.rows); }
  int NumParameters() const { return k_; }

  bool operator()(const double* c, double* r, double* jac) const {
    ++evaluations_;
    if (k_ < n_) {  // fixed constants after the fitted ones
      full_.assign(e_.constants.begin(), e_.constants.end());
      std::copy(c, c + k_, full_.begin());
      c = full_.data();
    }
    if (jac == nullptr) {
      if (!EvaluateBatch<double>(e_, x_, c, r, &scratch_)) return Fail(r);
      for (std::int64_t i = 0; i < x_.rows; ++i) r[i] -= y_[i];
      return true;
    }
    if (k_ <= 1) return WithJets<1>(c, r, jac);
    if (k_ <= 2) return WithJets<2>(c, r, jac);
    if (k_ <= 4) return WithJets<4>(c, r, jac);
    return WithJets<8>(c, r, jac);
  }

  int evaluations() const { return evaluations_; }

 private:
  bool Fail(double* r) const {
    for (std::int64_t i = 0; i < x_.rows; ++i) r[i] = kFailedResidual;
    return false;
  }

  // Derivatives for constants [start, start + N) per pass; more than 8 constants take
  // several passes.
  template <int N>
  bool WithJets(const double* c, double* r, double* jac) const {
    using J = ceres::Jet<double, N>;
    std::vector<J> cj(n_);
    BatchScratch<J>& scratch = JetScratch<N>();
    std::vector<J>& out = JetOut<N>();
    out.resize(x_.rows);
    for (int start = 0; start < k_; start += N) {
      for (int k = 0; k < n_; ++k) {
        cj[k] = J(c[k]);
        if (k >= start && k < start + N) cj[k].v[k - start] = 1.0;
      }
      if (!EvaluateBatch<J>(e_, x_, cj.data(), out.data(), &scratch)) return Fail(r);
      for (std::int64_t i = 0; i < x_.rows; ++i) {
        r[i] = out[i].a - y_[i];
        for (int k = start; k < std::min(k_, start + N); ++k) {
          const double d = out[i].v[k - start];
          if (!std::isfinite(d)) return Fail(r);
          jac[i + x_.rows * k] = d;
        }
      }
    }
    return true;
  }

  template <int N>
  BatchScratch<ceres::Jet<double, N>>& JetScratch() const {
    if constexpr (N == 1)
      return s1_;
    else if constexpr (N == 2)
      return s2_;
    else if constexpr (N == 4)
      return s4_;
    else
      return s8_;
  }
  template <int N>
  std::vector<ceres::Jet<double, N>>& JetOut() const {
    if constexpr (N == 1)
      return o1_;
    else if constexpr (N == 2)
      return o2_;
    else if constexpr (N == 4)
      return o4_;
    else
      return o8_;
  }

  mutable BatchScratch<ceres::Jet<double, 1>> s1_;
  mutable BatchScratch<ceres::Jet<double, 2>> s2_;
  mutable BatchScratch<ceres::Jet<double, 4>> s4_;
  mutable BatchScratch<ceres::Jet<double, 8>> s8_;
  mutable std::vector<ceres::Jet<double, 1>> o1_;
  mutable std::vector<ceres::Jet<double, 2>> o2_;
  mutable std::vector<ceres::Jet<double, 4>> o4_;
  mutable std::vector<ceres::Jet<double, 8>> o8_;
  const Expression& e_;
  DataView x_;
  const double* y_;
  int k_;
  int n_;
  mutable std::vector<double> full_;
  mutable BatchScratch<double> scratch_;
  mutable int evaluations_ = 0;
};

double Mse(const Expression& e, const double* c, const DataView& x, const double* y,
           std::vector<double>* buf, int num_fitted = -1) {
  std::vector<double> full;
  if (num_fitted >= 0 && num_fitted < static_cast<int>(e.constants.size())) {
    full = e.constants;
    std::copy(c, c + num_fitted, full.begin());
    c = full.data();
  }
  BatchScratch<double> s;
  buf->resize(x.rows);
  if (!EvaluateBatch<double>(e, x, c, buf->data(), &s))
    return std::numeric_limits<double>::infinity();
  double sum = 0;
  for (std::int64_t i = 0; i < x.rows; ++i) {
    const double d = (*buf)[i] - y[i];
    sum += d * d;
  }
  const double m = sum / static_cast<double>(x.rows);
  return std::isfinite(m) ? m : std::numeric_limits<double>::infinity();
}

// The number of constants a fit changes: the first num_fitted, or all of them when it is -1.
int FittedCount(const Expression& e, int num_fitted) {
  const int all = static_cast<int>(e.constants.size());
  return num_fitted < 0 ? all : std::min(num_fitted, all);
}

template <typename Options>
void RequireValid(const Options& options) {
  std::string error;
  if (!options.IsValid(&error)) throw Error(error);
}

}  // namespace

FitSummary FitConstants(const DataView& x, const double* y, const ConstantFitOptions& options,
                        Rng* rng, Expression* e) {
  RequireValid(options);
  FitSummary s;
  const int k = FittedCount(*e, options.num_fitted);
  std::vector<double> buf;
  s.initial_loss = Mse(*e, e->constants.data(), x, y, &buf);
  s.final_loss = s.initial_loss;
  if (k == 0) {
    s.status = FitStatus::kNoConstants;
    s.message = "no constants";
    return s;
  }
  Residuals fn(*e, x, y, k);
  using Solver = ceres::TinySolver<Residuals>;
  Solver solver;
  solver.options.max_num_iterations = options.max_iterations + 1;  // TinySolver counts from 1
  solver.options.gradient_tolerance = 1e-14;
  solver.options.parameter_tolerance = options.parameter_tolerance;
  solver.options.function_tolerance = 0.0;
  solver.options.cost_threshold = 0.0;

  const Eigen::Map<const Eigen::VectorXd> c0(e->constants.data(), k);
  Eigen::VectorXd best = c0;
  double best_loss = s.initial_loss;
  for (int start = 0; start <= options.restarts; ++start) {
    Eigen::VectorXd c = c0;
    if (start > 0) {
      if (rng == nullptr) break;
      for (int i = 0; i < k; ++i) c[i] *= 1.0 + 0.5 * rng->Normal();
    }
    // TinySolver does not handle a failing first evaluation; skip such starts.
    if (!std::isfinite(Mse(*e, c.data(), x, y, &buf, k))) continue;
    const auto& summary = solver.Solve(fn, &c);
    s.iterations += std::max(0, summary.iterations);
    const double loss = Mse(*e, c.data(), x, y, &buf, k);
    if (loss < best_loss) {
      best_loss = loss;
      best = c;
    }
  }
  s.evaluations = fn.evaluations();
  if (best_loss < s.initial_loss) {
    for (int i = 0; i < k; ++i) e->constants[i] = best[i];
    s.final_loss = best_loss;
    s.status = FitStatus::kImproved;
    s.message = "constants improved";
  } else if (!std::isfinite(s.initial_loss)) {
    s.status = FitStatus::kFailed;
    s.message = "non-finite predictions at every start";
  } else {
    s.status = FitStatus::kNotImproved;
    s.message = "no start improved the loss";
  }
  return s;
}

namespace {

// ceres::CostFunction over all rows; residuals and the Jacobian come from the batched Jet
// interpreter (Residuals), transposed to the row-major layout ceres expects.
class BatchedCost : public ceres::CostFunction {
 public:
  BatchedCost(const Expression& e, const DataView& x, const double* y, int num_fitted)
      : fn_(e, x, y, num_fitted) {
    set_num_residuals(fn_.NumResiduals());
    mutable_parameter_block_sizes()->push_back(fn_.NumParameters());
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    // A non-finite prediction is reported as a very bad but finite point, which the trust
    // region rejects like any uphill step (returning false would make Ceres log an error
    // for every such step).
    const int m = fn_.NumResiduals(), k = fn_.NumParameters();
    auto bad = [&]() {
      for (int i = 0; i < m; ++i) residuals[i] = 1e100;
      if (jacobians && jacobians[0])
        std::fill(jacobians[0], jacobians[0] + static_cast<std::size_t>(m) * k, 0.0);
      return true;
    };
    if (jacobians == nullptr || jacobians[0] == nullptr) {
      return fn_(parameters[0], residuals, nullptr) ? true : bad();
    }
    col_major_.resize(static_cast<std::size_t>(m) * k);
    if (!fn_(parameters[0], residuals, col_major_.data())) return bad();
    for (int i = 0; i < m; ++i) {
      for (int j = 0; j < k; ++j)
        jacobians[0][i * k + j] = col_major_[i + static_cast<std::size_t>(m) * j];
    }
    return true;
  }

 private:
  Residuals fn_;
  mutable std::vector<double> col_major_;
};

}  // namespace

FitSummary RefitConstants(const DataView& x, const double* y, const ConstantRefitOptions& options,
                          Expression* e) {
  RequireValid(options);
  FitSummary s;
  std::vector<double> buf;
  const int k = FittedCount(*e, options.num_fitted);
  s.initial_loss = Mse(*e, e->constants.data(), x, y, &buf);
  s.final_loss = s.initial_loss;
  if (k == 0) {
    s.status = FitStatus::kNoConstants;
    s.message = "no constants";
    return s;
  }
  if (!std::isfinite(s.initial_loss)) {
    s.status = FitStatus::kFailed;
    s.message = "non-finite predictions at the initial constants";
    return s;
  }
  std::vector<double> c(e->constants.begin(), e->constants.begin() + k);
  auto* cost = new BatchedCost(*e, x, y, k);
  ceres::Problem problem;
  problem.AddResidualBlock(cost, nullptr, c.data());
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::DENSE_QR;
  o.max_num_iterations = options.max_iterations;
  o.function_tolerance = 1e-16;
  o.gradient_tolerance = 1e-16;
  o.parameter_tolerance = 1e-14;
  o.logging_type = ceres::SILENT;
  o.minimizer_progress_to_stdout = false;
  o.num_threads = 1;
  if (options.max_seconds > 0) o.max_solver_time_in_seconds = options.max_seconds;
  ceres::Solver::Summary summary;
  ceres::Solve(o, &problem, &summary);
  s.iterations = static_cast<int>(summary.iterations.size());
  const double loss = Mse(*e, c.data(), x, y, &buf, k);
  if (loss < s.initial_loss) {
    std::copy(c.begin(), c.end(), e->constants.begin());
    s.final_loss = loss;
    s.status = FitStatus::kImproved;
    s.message = "constants improved";
  } else {
    s.status = FitStatus::kNotImproved;
    s.message = "refit did not improve the loss";
  }
  return s;
}

}  // namespace srmpc::sr
