#include "srmpc/selection/conformal.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "srmpc/common/error.h"

namespace srmpc::selection {

int ConformalRank(int n, double risk) {
  if (!(risk > 0 && risk < 1)) throw Error("conformal: risk must be in (0, 1)");
  if (n < 1) throw Error("conformal: need at least one score");
  const double r = (n + 1) * (1 - risk);
  return static_cast<int>(std::ceil(r - 1e-9 * (n + 1)));
}

double ConformalQuantile(std::vector<double> scores, double risk) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (!(risk > 0 && risk < 1)) throw Error("conformal: risk must be in (0, 1)");
  if (scores.empty()) return kInf;
  for (double& s : scores) {
    if (std::isnan(s)) s = kInf;
  }
  const int n = static_cast<int>(scores.size());
  const int rank = ConformalRank(n, risk);
  if (rank > n) return kInf;
  std::nth_element(scores.begin(), scores.begin() + (rank - 1), scores.end());
  return scores[rank - 1];
}

}  // namespace srmpc::selection
