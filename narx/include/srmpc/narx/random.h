// A small deterministic random-number toolkit for the data-curation stage. Everything is built
// on std::mt19937_64 (whose sequence the C++ standard fixes) with our own transforms, because the
// standard distributions and std::shuffle are implementation-defined: the same seed must give the
// same campaign with any standard library.
#pragma once

#include <cstdint>
#include <random>
#include <string_view>
#include <vector>

namespace srmpc::narx {

// SplitMix64 finaliser: a bijective 64-bit mixer used to derive independent stream seeds.
std::uint64_t Mix64(std::uint64_t x);

// A seed for the stream `purpose` of a run seeded with `seed` (e.g. "lhs/zone1"). Streams with
// different purposes are statistically independent; the result does not depend on thread counts.
std::uint64_t DeriveSeed(std::uint64_t seed, std::string_view purpose);

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}
  // Uniform in [0, 1) from the top 53 bits.
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  // Uniform integer in [0, n) by rejection (no modulo bias); n >= 1.
  std::uint64_t Below(std::uint64_t n);
  // Fisher-Yates shuffle of v in place.
  template <typename T>
  void Shuffle(std::vector<T>* v) {
    for (std::size_t i = v->size(); i > 1; --i) {
      const std::size_t j = static_cast<std::size_t>(Below(i));
      std::swap((*v)[i - 1], (*v)[j]);
    }
  }

 private:
  std::mt19937_64 engine_;
};

}  // namespace srmpc::narx
