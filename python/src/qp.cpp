// srmpc._core, QP: solve_qp() sets up and solves one dense problem with srmpc::qp::Solver
// (minimize 1/2 x'Px + q'x subject to l <= Ax <= u) and returns a dict that
// python/srmpc/qp.py wraps into an OSQP-like result; read_qp_problem() reads the QP problem JSON
// of docs/formats.md (the Maros–Mészáros files in tests/data/qp/).
#include <map>
#include <span>
#include <variant>

#include <pybind11/stl.h>
#include <Eigen/Core>

#include "bindings.h"
#include "srmpc/qp/problem_io.h"
#include "srmpc/qp/settings.h"
#include "srmpc/qp/solver.h"

namespace srmpc::python {
namespace {

Eigen::MatrixXd ToMatrix(const DoubleArray& a, std::int64_t rows, std::int64_t cols,
                         const char* what) {
  if (a.ndim() != 2 || a.shape(0) != rows || a.shape(1) != cols) {
    throw py::value_error(std::string(what) + " must have shape (" + std::to_string(rows) + ", " +
                          std::to_string(cols) + ")");
  }
  Eigen::MatrixXd out(rows, cols);
  const double* d = a.data();
  for (std::int64_t i = 0; i < rows; ++i) {
    for (std::int64_t j = 0; j < cols; ++j) out(i, j) = d[i * cols + j];
  }
  return out;
}

Eigen::VectorXd ToVector(const DoubleArray& a, std::int64_t size, const char* what) {
  if (a.ndim() != 1 || a.shape(0) != size) {
    throw py::value_error(std::string(what) + " must be 1-D of length " + std::to_string(size));
  }
  return Eigen::Map<const Eigen::VectorXd>(a.data(), size);
}

py::array_t<double> ToArray(const Eigen::VectorXd& v) {
  py::array_t<double> out(v.size());
  for (Eigen::Index i = 0; i < v.size(); ++i) out.mutable_data()[i] = v[i];
  return out;
}

py::array_t<double> ToArray(const Eigen::MatrixXd& a) {
  py::array_t<double> out({a.rows(), a.cols()});
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    for (Eigen::Index j = 0; j < a.cols(); ++j) out.mutable_data()[i * a.cols() + j] = a(i, j);
  }
  return out;
}

// Settings from keyword arguments named like the fields of srmpc::qp::Settings.
qp::Settings SettingsFromDict(const py::dict& d) {
  qp::Settings s;
  const std::map<std::string, int qp::Settings::*> ints = {
      {"max_iter", &qp::Settings::max_iter},
      {"scaling_iters", &qp::Settings::scaling_iters},
      {"max_prox_iter", &qp::Settings::max_prox_iter}};
  const std::map<std::string, double qp::Settings::*> doubles = {
      {"time_limit_s", &qp::Settings::time_limit_s},
      {"eps_primal", &qp::Settings::eps_primal},
      {"eps_dual", &qp::Settings::eps_dual},
      {"eps_zero", &qp::Settings::eps_zero},
      {"proximal_rho", &qp::Settings::proximal_rho},
      {"strict_convexity_tol", &qp::Settings::strict_convexity_tol},
      {"nonconvex_tol", &qp::Settings::nonconvex_tol},
      {"eps_prox", &qp::Settings::eps_prox},
      {"eps_unbounded", &qp::Settings::eps_unbounded},
      {"elastic_weight", &qp::Settings::elastic_weight},
      {"infinity", &qp::Settings::infinity}};
  for (const auto& [key, value] : d) {
    const std::string k = py::cast<std::string>(key);
    if (auto it = ints.find(k); it != ints.end()) {
      s.*(it->second) = py::cast<int>(value);
    } else if (auto jt = doubles.find(k); jt != doubles.end()) {
      s.*(jt->second) = py::cast<double>(value);
    } else if (k == "warm_start") {
      s.warm_start = py::cast<bool>(value);
    } else {
      throw py::type_error("unknown QP setting '" + k +
                           "' (the fields of srmpc::qp::Settings: "
                           "max_iter, time_limit_s, eps_primal, eps_dual, eps_zero, scaling_iters, "
                           "proximal_rho, strict_convexity_tol, nonconvex_tol, max_prox_iter, "
                           "eps_prox, eps_unbounded, warm_start, elastic_weight, infinity)");
    }
  }
  std::string error;
  if (!s.IsValid(&error)) throw py::value_error("QP settings: " + error);
  return s;
}

py::dict Solve(const DoubleArray& P, const DoubleArray& q, const DoubleArray& A,
               const DoubleArray& l, const DoubleArray& u, const std::vector<int>& soft_rows,
               const py::dict& settings) {
  if (q.ndim() != 1) throw py::value_error("q must be 1-D");
  const std::int64_t n = q.shape(0);
  if (A.ndim() != 2) throw py::value_error("A must be 2-D (use shape (0, n) for no constraints)");
  const std::int64_t m = A.shape(0);
  const Eigen::MatrixXd Pm = ToMatrix(P, n, n, "P");
  const Eigen::MatrixXd Am = ToMatrix(A, m, n, "A");
  const Eigen::VectorXd qv = ToVector(q, n, "q"), lv = ToVector(l, m, "l"),
                        uv = ToVector(u, m, "u");
  const qp::Settings s = SettingsFromDict(settings);
  qp::Solver solver;
  {
    py::gil_scoped_release release;
    solver.Setup(Pm, qv, Am, lv, uv, s, std::span<const int>(soft_rows.data(), soft_rows.size()));
    solver.Solve();
  }
  const qp::Info& info = solver.info();
  const qp::Solution& sol = solver.solution();
  py::dict out;
  out["status"] = std::string(qp::ToString(info.status));
  out["message"] = std::string(info.message);
  out["usable"] = qp::IsSolutionUsable(info.status);
  out["x"] = ToArray(sol.x);
  out["y"] = ToArray(sol.y);
  out["elastic_slack"] = ToArray(sol.elastic_slack);
  std::vector<int> ws;
  for (qp::RowState r : sol.working_set) ws.push_back(static_cast<int>(r));
  out["working_set"] = ws;
  out["iterations"] = info.iterations;
  out["prox_iterations"] = info.prox_iterations;
  out["objective"] = info.objective;
  out["elastic_penalty"] = info.elastic_penalty;
  out["primal_residual"] = info.primal_residual;
  out["dual_residual"] = info.dual_residual;
  out["solve_time"] = info.solve_time_s;
  out["setup_time"] = info.setup_time_s;
  out["proximal"] = info.proximal;
  out["primal_certificate"] = info.status == qp::Status::kPrimalInfeasible
                                  ? py::object(ToArray(info.primal_certificate))
                                  : py::none();
  out["dual_certificate"] = info.status == qp::Status::kDualInfeasible
                                ? py::object(ToArray(info.dual_certificate))
                                : py::none();
  return out;
}

py::dict ReadProblem(const std::string& path) {
  const qp::Problem p = qp::ReadProblemJson(path);
  py::dict d;
  d["name"] = p.name;
  d["P"] = ToArray(p.P);
  d["q"] = ToArray(p.q);
  d["r"] = p.r;
  d["A"] = ToArray(p.A);
  d["l"] = ToArray(p.l);
  d["u"] = ToArray(p.u);
  d["reference_objective"] =
      p.reference_objective ? py::object(py::float_(*p.reference_objective)) : py::none();
  return d;
}

}  // namespace

void BindQp(py::module_& m) {
  m.def("solve_qp", &Solve, py::arg("P"), py::arg("q"), py::arg("A"), py::arg("l"), py::arg("u"),
        py::arg("soft_rows") = std::vector<int>{}, py::arg("settings") = py::dict(),
        "Solves min 1/2 x'Px + q'x s.t. l <= Ax <= u with srmpc::qp::Solver (dense).");
  m.def("read_qp_problem", &ReadProblem, py::arg("path"),
        "Reads a QP problem JSON file (docs/formats.md) into dense arrays; +-inf for null bounds.");
  m.def(
      "scaled_constraint_violation",
      [](const DoubleArray& A, const DoubleArray& l, const DoubleArray& u, const DoubleArray& x) {
        if (A.ndim() != 2) throw py::value_error("A must be 2-D");
        const std::int64_t m = A.shape(0), n = A.shape(1);
        return qp::ScaledConstraintViolation(ToMatrix(A, m, n, "A"), ToVector(l, m, "l"),
                                             ToVector(u, m, "u"), ToVector(x, n, "x"));
      },
      py::arg("A"), py::arg("l"), py::arg("u"), py::arg("x"));
}

}  // namespace srmpc::python
