#include "srmpc/qp/problem_io.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "srmpc/common/error.h"
#include "srmpc/common/json_io.h"

namespace srmpc::qp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

int RequireInt(const nlohmann::json& j, const std::string& key, const std::string& where) {
  if (!j.contains(key)) throw Error(where + ": field '" + key + "' is missing");
  // Unsigned: a negative integer is is_number_integer but not unsigned; the range check keeps a
  // value like 2^32 from wrapping to a small int.
  if (!j[key].is_number_unsigned() ||
      j[key].get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<int>::max())) {
    throw Error(where + ": field '" + key + "' is not a nonnegative integer (at most " +
                std::to_string(std::numeric_limits<int>::max()) + ")");
  }
  return static_cast<int>(j[key].get<std::uint64_t>());
}

// A vector of `size` numbers; null entries become `null_value` (NaN: nulls not allowed).
Eigen::VectorXd ReadVector(const nlohmann::json& j, const std::string& key, int size,
                           double null_value, const std::string& where) {
  if (!j.contains(key)) throw Error(where + ": field '" + key + "' is missing");
  const auto& a = j[key];
  if (!a.is_array()) throw Error(where + ": field '" + key + "' is not an array");
  if (static_cast<int>(a.size()) != size) {
    throw Error(where + ": field '" + key + "' has " + std::to_string(a.size()) +
                " entries, expected " + std::to_string(size));
  }
  Eigen::VectorXd v(size);
  for (int i = 0; i < size; ++i) {
    const std::string item = key + "[" + std::to_string(i) + "]";
    if (a[i].is_null()) {
      if (std::isnan(null_value)) throw Error(where + ": field '" + item + "' is null");
      v[i] = null_value;
    } else if (a[i].is_number()) {
      v[i] = a[i].get<double>();
      if (!std::isfinite(v[i])) throw Error(where + ": field '" + item + "' is not finite");
    } else {
      throw Error(where + ": field '" + item + "' is not a number");
    }
  }
  return v;
}

// Triplets {i, j, x} into a dense rows x cols matrix; `symmetric` mirrors entries and rejects
// entries below the diagonal (the format stores the upper triangle).
Eigen::MatrixXd ReadTriplets(const nlohmann::json& j, const std::string& key, int rows, int cols,
                             bool symmetric, const std::string& where) {
  if (!j.contains(key)) throw Error(where + ": field '" + key + "' is missing");
  const auto& t = j[key];
  if (!t.is_object()) throw Error(where + ": field '" + key + "' is not an object");
  for (const char* f : {"i", "j", "x"}) {
    if (!t.contains(f) || !t[f].is_array()) {
      throw Error(where + ": field '" + key + "." + f + "' is missing or not an array");
    }
  }
  const auto &ti = t["i"], &tj = t["j"], &tx = t["x"];
  if (ti.size() != tj.size() || ti.size() != tx.size()) {
    throw Error(where + ": fields '" + key + ".i', '" + key + ".j' and '" + key +
                ".x' have different lengths");
  }
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(rows, cols);
  for (size_t k = 0; k < ti.size(); ++k) {
    const std::string at = key + "[" + std::to_string(k) + "]";
    if (!ti[k].is_number_integer() || !tj[k].is_number_integer() || !tx[k].is_number()) {
      throw Error(where + ": field '" + at + "' is not an (integer, integer, number) triplet");
    }
    const long long r = ti[k].get<long long>(), c = tj[k].get<long long>();
    const double x = tx[k].get<double>();
    if (r < 0 || r >= rows || c < 0 || c >= cols) {
      throw Error(where + ": field '" + at + "' has index (" + std::to_string(r) + ", " +
                  std::to_string(c) + ") outside " + std::to_string(rows) + "x" +
                  std::to_string(cols));
    }
    if (!std::isfinite(x)) throw Error(where + ": field '" + at + "' is not finite");
    if (symmetric) {
      if (r > c) throw Error(where + ": field '" + at + "' is below the diagonal");
      M(r, c) += x;
      if (r != c) M(c, r) += x;
    } else {
      M(r, c) += x;
    }
  }
  return M;
}

}  // namespace

Problem ReadProblemJson(const std::filesystem::path& path) {
  Problem p = ProblemFromJson(ReadJsonFile(path), path.string());
  if (p.name.empty()) p.name = path.stem().string();
  return p;
}

Problem ProblemFromJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw Error(where + ": the top level is not an object");
  Problem p;
  if (j.contains("name") && j["name"].is_string()) p.name = j["name"].get<std::string>();
  const int n = RequireInt(j, "n", where);
  const int m = RequireInt(j, "m", where);
  if (n < 0 || n > kMaxProblemVariables || m < 0 || m > kMaxProblemConstraints ||
      static_cast<long long>(n) * (n + m) > kMaxProblemMatrixEntries) {
    throw Error(where + ": fields 'n' = " + std::to_string(n) + " and 'm' = " + std::to_string(m) +
                " are outside the limits (0 <= n <= " + std::to_string(kMaxProblemVariables) +
                ", 0 <= m <= " + std::to_string(kMaxProblemConstraints) +
                ", n (n + m) <= " + std::to_string(kMaxProblemMatrixEntries) + ")");
  }
  if (j.contains("index_base") && j["index_base"] != 0) {
    throw Error(where + ": field 'index_base' must be 0");
  }
  p.P = ReadTriplets(j, "P", n, n, /*symmetric=*/true, where);
  p.q = ReadVector(j, "q", n, std::nan(""), where);
  p.r = JsonReader(j, where).FiniteNumber("r", 0.0);
  p.A = ReadTriplets(j, "A", m, n, /*symmetric=*/false, where);
  p.l = ReadVector(j, "l", m, -kInf, where);
  p.u = ReadVector(j, "u", m, kInf, where);
  for (int i = 0; i < m; ++i) {
    if (p.l[i] > p.u[i]) {
      throw Error(where + ": fields 'l[" + std::to_string(i) + "]' > 'u[" + std::to_string(i) +
                  "]'");
    }
  }
  if (j.contains("reference_objective") && !j["reference_objective"].is_null()) {
    p.reference_objective = JsonReader(j, where).FiniteNumber("reference_objective");
  }
  return p;
}

double ScaledConstraintViolation(const Eigen::MatrixXd& A, const Eigen::VectorXd& l,
                                 const Eigen::VectorXd& u, const Eigen::VectorXd& x) {
  double worst = 0.0;
  for (int i = 0; i < A.rows(); ++i) {
    const double ax = A.row(i).dot(x);
    const double mag = (A.row(i).transpose().array() * x.array()).abs().sum();
    if (ax < l[i]) worst = std::max(worst, (l[i] - ax) / std::max({1.0, std::abs(l[i]), mag}));
    if (ax > u[i]) worst = std::max(worst, (ax - u[i]) / std::max({1.0, std::abs(u[i]), mag}));
  }
  return worst;
}

}  // namespace srmpc::qp
