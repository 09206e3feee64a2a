// Latin hypercube sampling (McKay, Beckman and Conover 1979): n points in the unit cube
// [0, 1)^d such that, on every dimension, each of the n equal strata [i/n, (i+1)/n) holds exactly
// one point. Seeded and deterministic (see srmpc/common/random.h).
#pragma once

#include <cstdint>

#include <Eigen/Core>

namespace srmpc::narx {

enum class LhsJitter {
  kRandom,    // a uniform position inside each stratum (the classical design)
  kCentered,  // the stratum midpoint (i + 0.5) / n
};

// Returns an n x d matrix; row i is point i, every entry in [0, 1). n >= 1, d >= 1 (throws
// srmpc::Error otherwise). Each column is an independent random permutation of the strata.
Eigen::MatrixXd LatinHypercube(int n, int d, std::uint64_t seed,
                               LhsJitter jitter = LhsJitter::kRandom);

}  // namespace srmpc::narx
