// Split conformal prediction on exchangeable scores (Vovk et al.; Angelopoulos & Bates, "A
// gentle introduction to conformal prediction", 2021): for n calibration scores s_1..s_n and a
// fresh score s drawn exchangeably with them, P(s <= q) >= 1 - risk when q is the
// ceil((n + 1)(1 - risk))-th smallest calibration score. When that rank exceeds n, no finite q
// carries the guarantee (too few scores for the risk asked).
#pragma once

#include <vector>

namespace srmpc::selection {

// The rank ceil((n + 1)(1 - risk)) (1-based), for n >= 1 and risk in (0, 1); it may be n + 1 or
// more (no finite quantile). Computed with a tolerance so that exact products such as
// (19 + 1)(1 - 0.05) = 19 are not rounded up by floating-point error.
int ConformalRank(int n, double risk);

// The ConformalRank-th smallest of `scores` (NaN scores count as +infinity: a failed episode is
// the worst case); +infinity when the rank exceeds n or `scores` is empty. Throws srmpc::Error
// for a risk outside (0, 1).
double ConformalQuantile(std::vector<double> scores, double risk);

}  // namespace srmpc::selection
