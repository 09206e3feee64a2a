#include "ipopt_qp.h"

#include <chrono>
#include <cmath>
#include <vector>

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>

namespace srmpc::qp::bench {
namespace {

using Ipopt::Index;
using Ipopt::Number;

constexpr double kBig = 1e19;  // IPOPT's default nlp_upper_bound_inf is 1e19

double Finite(double v) { return std::isinf(v) ? (v > 0 ? kBig : -kBig) : v; }

class QpTnlp : public Ipopt::TNLP {
 public:
  explicit QpTnlp(const Problem& p) : p_(p) {
    const int n = static_cast<int>(p.q.size());
    xl_.assign(n, -kBig);
    xu_.assign(n, kBig);
    for (int i = 0; i < p.A.rows(); ++i) {
      int nnz = 0, col = -1;
      for (int j = 0; j < n; ++j) {
        if (p.A(i, j) != 0.0) {
          ++nnz;
          col = j;
        }
      }
      if (nnz == 1) {
        // a x in [l, u]  ->  x in [l/a, u/a] (swapped for a < 0), intersected.
        const double a = p.A(i, col);
        double lo = p.l[i] / a, hi = p.u[i] / a;
        if (a < 0) std::swap(lo, hi);
        xl_[col] = std::max(xl_[col], Finite(lo));
        xu_[col] = std::min(xu_[col], Finite(hi));
      } else if (nnz > 1) {
        rows_.push_back(i);
      }
    }
    for (int r = 0; r < static_cast<int>(rows_.size()); ++r) {
      for (int j = 0; j < n; ++j) {
        if (p.A(rows_[r], j) != 0.0) {
          jr_.push_back(r);
          jc_.push_back(j);
          jv_.push_back(p.A(rows_[r], j));
        }
      }
    }
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j <= i; ++j) {
        if (p.P(i, j) != 0.0) {
          hr_.push_back(i);
          hc_.push_back(j);
          hv_.push_back(p.P(i, j));
        }
      }
    }
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = static_cast<Index>(p_.q.size());
    m = static_cast<Index>(rows_.size());
    nnz_jac = static_cast<Index>(jv_.size());
    nnz_h = static_cast<Index>(hv_.size());
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index n, Number* xl, Number* xu, Index m, Number* gl, Number* gu) override {
    for (Index j = 0; j < n; ++j) {
      xl[j] = xl_[j];
      xu[j] = xu_[j];
    }
    for (Index r = 0; r < m; ++r) {
      gl[r] = Finite(p_.l[rows_[r]]);
      gu[r] = Finite(p_.u[rows_[r]]);
    }
    return true;
  }
  bool get_starting_point(Index n, bool init_x, Number* x, bool, Number*, Number*, Index, bool,
                          Number*) override {
    if (init_x) {
      for (Index j = 0; j < n; ++j) {
        // Inside the variable bounds when they are finite.
        double v = 0.0;
        if (xl_[j] > -kBig && v < xl_[j]) v = xl_[j];
        if (xu_[j] < kBig && v > xu_[j]) v = xu_[j];
        x[j] = v;
      }
    }
    return true;
  }
  bool eval_f(Index n, const Number* x, bool, Number& f) override {
    Eigen::Map<const Eigen::VectorXd> xv(x, n);
    f = 0.5 * xv.dot(p_.P * xv) + p_.q.dot(xv);
    return true;
  }
  bool eval_grad_f(Index n, const Number* x, bool, Number* grad) override {
    Eigen::Map<const Eigen::VectorXd> xv(x, n);
    Eigen::Map<Eigen::VectorXd>(grad, n) = p_.P * xv + p_.q;
    return true;
  }
  bool eval_g(Index n, const Number* x, bool, Index m, Number* g) override {
    Eigen::Map<const Eigen::VectorXd> xv(x, n);
    for (Index r = 0; r < m; ++r) g[r] = p_.A.row(rows_[r]).dot(xv);
    return true;
  }
  bool eval_jac_g(Index, const Number*, bool, Index, Index nele, Index* ir, Index* jc,
                  Number* values) override {
    for (Index k = 0; k < nele; ++k) {
      if (values == nullptr) {
        ir[k] = jr_[k];
        jc[k] = jc_[k];
      } else {
        values[k] = jv_[k];
      }
    }
    return true;
  }
  bool eval_h(Index, const Number*, bool, Number obj_factor, Index, const Number*, bool, Index nele,
              Index* ir, Index* jc, Number* values) override {
    for (Index k = 0; k < nele; ++k) {
      if (values == nullptr) {
        ir[k] = hr_[k];
        jc[k] = hc_[k];
      } else {
        values[k] = obj_factor * hv_[k];
      }
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number*,
                         const Number*, Index, const Number*, const Number*, Number obj,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    objective_ = obj;
    x_.assign(x, x + n);
  }
  double objective() const { return objective_; }

 private:
  const Problem& p_;
  std::vector<double> xl_, xu_;
  std::vector<int> rows_;
  std::vector<Index> jr_, jc_, hr_, hc_;
  std::vector<double> jv_, hv_;
  double objective_ = 0.0;
  std::vector<double> x_;
};

}  // namespace

IpoptResult SolveWithIpopt(const Problem& p, double tol) {
  Ipopt::SmartPtr<QpTnlp> nlp = new QpTnlp(p);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetNumericValue("tol", tol);
  app->Options()->SetIntegerValue("max_iter", 3000);
  app->Options()->SetStringValue("hessian_constant", "yes");
  app->Options()->SetStringValue("jac_c_constant", "yes");
  app->Options()->SetStringValue("jac_d_constant", "yes");
  IpoptResult result;
  if (app->Initialize() != Ipopt::Solve_Succeeded) {
    result.status = "initialize failed";
    return result;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const Ipopt::ApplicationReturnStatus st = app->OptimizeTNLP(nlp);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  result.ok = st == Ipopt::Solve_Succeeded || st == Ipopt::Solved_To_Acceptable_Level;
  result.status = result.ok ? "solved" : "failed (" + std::to_string(static_cast<int>(st)) + ")";
  result.objective = nlp->objective() + p.r;
  if (Ipopt::IsValid(app->Statistics())) result.iterations = app->Statistics()->IterationCount();
  return result;
}

}  // namespace srmpc::qp::bench
