#include "srmpc/narx/lhs.h"

#include <cmath>
#include <numeric>
#include <string>
#include <vector>

#include "srmpc/common/error.h"
#include "srmpc/common/random.h"

namespace srmpc::narx {

Eigen::MatrixXd LatinHypercube(int n, int d, std::uint64_t seed, LhsJitter jitter) {
  if (n < 1 || d < 1) {
    throw Error("LatinHypercube: need n >= 1 and d >= 1 (got n = " + std::to_string(n) +
                ", d = " + std::to_string(d) + ")");
  }
  Rng rng(seed);
  Eigen::MatrixXd x(n, d);
  std::vector<int> perm(n);
  for (int j = 0; j < d; ++j) {
    std::iota(perm.begin(), perm.end(), 0);
    rng.Shuffle(&perm);
    for (int i = 0; i < n; ++i) {
      const double offset = jitter == LhsJitter::kRandom ? rng.Uniform() : 0.5;
      double v = (perm[i] + offset) / n;
      // (perm + u) / n can round up to the next stratum boundary for u close to 1; keep the
      // point strictly inside its own stratum.
      const double upper = static_cast<double>(perm[i] + 1) / n;
      if (v >= upper) v = std::nextafter(upper, 0.0);
      x(i, j) = v;
    }
  }
  return x;
}

}  // namespace srmpc::narx
