// The project's one seeded random generator: xoshiro256** (Blackman and Vigna 2018), seeded by
// splitmix64, with our own transforms on top. Every random process in the libraries draws from
// it, because the standard distributions and std::shuffle are implementation-defined: the same
// seed must give the same result with any standard library. Its state is four integers, so it
// fits in a checkpoint. Independent streams come from DeriveSeed (named purposes) or from the
// `stream` argument of the constructor (numbered streams, e.g. one per island or worker), so
// results do not depend on thread counts.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string_view>
#include <utility>
#include <vector>

namespace srmpc {

// SplitMix64 finaliser (Steele, Lea and Flood 2014): a bijective 64-bit mixer.
inline std::uint64_t Mix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// A seed for the stream `purpose` of a run seeded with `seed` (e.g. "lhs/zone1"). Streams with
// different purposes are statistically independent; the result does not depend on the platform.
inline std::uint64_t DeriveSeed(std::uint64_t seed, std::string_view purpose) {
  // FNV-1a over the purpose, then mixed with the seed.
  std::uint64_t h = 0xCBF29CE484222325ULL;
  for (const char c : purpose) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001B3ULL;
  }
  return Mix64(Mix64(seed) ^ h);
}

// The generator's name as data files record it (their "rng" field).
inline constexpr const char* kRngName = "xoshiro256**";

class Rng {
 public:
  using State = std::array<std::uint64_t, 4>;

  // The four state words are successive splitmix64 outputs from seed ^ (golden * (stream + 1)).
  explicit Rng(std::uint64_t seed = 0, std::uint64_t stream = 0) { Seed(seed, stream); }
  // A generator in exactly this state (e.g. a published reference state, or a checkpoint).
  static Rng FromState(const State& s) {
    Rng r;
    r.set_state(s);
    return r;
  }

  void Seed(std::uint64_t seed, std::uint64_t stream) {
    std::uint64_t z = seed ^ (0x9E3779B97F4A7C15ULL * (stream + 1));
    for (auto& s : s_) s = SplitMix(z);
  }
  // The next 64 random bits (the reference xoshiro256** step).
  std::uint64_t Next() {
    const std::uint64_t result = Rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = Rotl(s_[3], 45);
    return result;
  }
  // Uniform in [0, 1) from the top 53 bits.
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  // Uniform integer in [0, n), n >= 1, by a multiply-shift of the top 32 bits (one draw, tiny
  // bias for n far below 2^32; the SR engine's operator and node choices use it).
  int Int(int n) {
    return static_cast<int>(((Next() >> 32) * static_cast<std::uint64_t>(n)) >> 32);
  }
  // Uniform integer in [0, n) by rejection (no modulo bias); 0 for n <= 1.
  std::uint64_t Below(std::uint64_t n) {
    if (n <= 1) return 0;
    // Largest multiple of n that fits; reject draws at or above it.
    constexpr std::uint64_t kMax = std::numeric_limits<std::uint64_t>::max();
    const std::uint64_t limit = kMax - kMax % n;
    std::uint64_t r;
    do {
      r = Next();
    } while (r >= limit);
    return r % n;
  }
  bool Bernoulli(double p) { return Uniform() < p; }
  // Standard normal (Box-Muller; one value per call, the second is discarded for simplicity).
  double Normal() {
    double u1 = Uniform();
    while (u1 <= 0) u1 = Uniform();
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  // Fisher-Yates shuffle of v in place.
  template <typename T>
  void Shuffle(std::vector<T>* v) {
    for (std::size_t i = v->size(); i > 1; --i) {
      const auto j = static_cast<std::size_t>(Below(i));
      std::swap((*v)[i - 1], (*v)[j]);
    }
  }

  const State& state() const { return s_; }
  void set_state(const State& s) { s_ = s; }

 private:
  static std::uint64_t Rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  static std::uint64_t SplitMix(std::uint64_t& z) {
    std::uint64_t r = (z += 0x9E3779B97F4A7C15ULL);
    r = (r ^ (r >> 30)) * 0xBF58476D1CE4E5B9ULL;
    r = (r ^ (r >> 27)) * 0x94D049BB133111EBULL;
    return r ^ (r >> 31);
  }
  State s_{};
};

}  // namespace srmpc
