#include "srmpc/sr_engine/interpreter.h"

#include <cmath>
#include <limits>

#include "target_clones.h"

namespace srmpc::sr {

template <>
SRMPC_CLONES bool EvaluateBatch<double>(const Expression& e, const DataView& x,
                                        const double* constants, double* out,
                                        BatchScratch<double>* scratch) {
  return internal::EvaluateBatchGeneric(e, x, constants, out, scratch);
}

double EvaluateRow(const Expression& e, const double* x) {
  return EvaluateRow<double>(e, x, e.constants.data());
}

double ValueAndGradient(const Expression& e, const double* x, int num_features, double* grad) {
  using J = ceres::Jet<double, 8>;
  std::vector<J> xj(num_features), cj(e.constants.size());
  for (std::size_t k = 0; k < e.constants.size(); ++k) cj[k] = J(e.constants[k]);
  double value = std::numeric_limits<double>::quiet_NaN();
  if (num_features == 0) return EvaluateRow(e, x);
  for (int start = 0; start < num_features; start += 8) {
    for (int f = 0; f < num_features; ++f) {
      xj[f] = J(x[f]);
      if (f >= start && f < start + 8) xj[f].v[f - start] = 1.0;
    }
    const J r = EvaluateRow<J>(e, xj.data(), cj.data());
    value = r.a;
    for (int f = start; f < std::min(num_features, start + 8); ++f) grad[f] = r.v[f - start];
  }
  return value;
}

bool Evaluate(const Expression& e, const DataView& x, std::vector<double>* out) {
  BatchScratch<double> scratch;
  out->resize(x.rows);
  return EvaluateBatch<double>(e, x, nullptr, out->data(), &scratch);
}

double MeanSquaredError(const Expression& e, const DataView& x, const double* y,
                        BatchScratch<double>* scratch, std::vector<double>* scratch_out) {
  if (static_cast<std::int64_t>(scratch_out->size()) < x.rows) scratch_out->resize(x.rows);
  double* p = scratch_out->data();
  if (!EvaluateBatch<double>(e, x, nullptr, p, scratch)) {
    return std::numeric_limits<double>::infinity();
  }
  // Four partial sums: independent dependency chains (the compiler may not reorder one).
  double s4[4] = {0, 0, 0, 0};
  std::int64_t i = 0;
  for (; i + 4 <= x.rows; i += 4) {
    for (int k = 0; k < 4; ++k) {
      const double r = p[i + k] - y[i + k];
      s4[k] += r * r;
    }
  }
  for (; i < x.rows; ++i) {
    const double r = p[i] - y[i];
    s4[0] += r * r;
  }
  const double sum = (s4[0] + s4[1]) + (s4[2] + s4[3]);
  const double mse = sum / static_cast<double>(x.rows);
  return std::isfinite(mse) ? mse : std::numeric_limits<double>::infinity();
}

}  // namespace srmpc::sr
