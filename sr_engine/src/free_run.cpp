#include "srmpc/sr_engine/free_run.h"

#include <cmath>
#include <limits>

namespace srmpc::sr {

std::vector<int> NarxFeedbackFeatures(const std::vector<std::string>& features,
                                      const std::string& target) {
  std::vector<int> out;
  if (target.size() < 4 || target.compare(target.size() - 3, 3, "_t0") != 0) return out;
  const std::string base = target.substr(0, target.size() - 3);
  for (int lag = 1;; ++lag) {
    const std::string name = base + "_t" + std::to_string(lag);
    int found = -1;
    for (int f = 0; f < static_cast<int>(features.size()); ++f) {
      if (features[f] == name) found = f;
    }
    if (found < 0) break;
    out.push_back(found);
  }
  return out;
}

double FreeRunMse(const Expression& e, const DataView& x, const double* y,
                  const std::vector<int>& lags, int horizon, const std::int64_t* starts,
                  std::int64_t nstarts, FreeRunScratch* s) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (horizon < 1 || x.rows < horizon) return kInf;
  const std::int64_t n = starts ? nstarts : x.rows - horizon + 1;
  if (n < 1) return kInf;
  const int nf = x.features;
  s->xs.resize(static_cast<std::size_t>(nf) * n);
  s->preds.resize(static_cast<std::size_t>(horizon) * n);
  std::vector<int> lag_of(nf, -1);  // lag_of[f] = j when feature f holds y(t-1-j)
  for (int j = 0; j < static_cast<int>(lags.size()); ++j) lag_of[lags[j]] = j;
  double sum = 0;
  for (int step = 0; step < horizon; ++step) {
    for (int f = 0; f < nf; ++f) {
      double* col = s->xs.data() + static_cast<std::size_t>(f) * n;
      const int j = lag_of[f];
      if (j >= 0 && step - 1 - j >= 0) {
        const double* p = s->preds.data() + static_cast<std::size_t>(step - 1 - j) * n;
        for (std::int64_t i = 0; i < n; ++i) col[i] = p[i];
      } else {
        const double* src = x.column(f) + step;
        if (starts) {
          for (std::int64_t i = 0; i < n; ++i) col[i] = src[starts[i]];
        } else {
          for (std::int64_t i = 0; i < n; ++i) col[i] = src[i];
        }
      }
    }
    double* p = s->preds.data() + static_cast<std::size_t>(step) * n;
    if (!EvaluateBatch<double>(e, DataView{s->xs.data(), n, nf, n}, nullptr, p, &s->batch))
      return kInf;
    const double* ys = y + step;
    for (std::int64_t i = 0; i < n; ++i) {
      const double r = p[i] - ys[starts ? starts[i] : i];
      sum += r * r;
    }
  }
  const double mse = sum / (static_cast<double>(n) * horizon);
  return std::isfinite(mse) ? mse : kInf;
}

}  // namespace srmpc::sr
