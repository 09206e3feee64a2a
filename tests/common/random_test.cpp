// srmpc::Rng against published reference values and its own analytic properties.
#include "srmpc/common/random.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <vector>

#include <gtest/gtest.h>

namespace srmpc {
namespace {

// The first ten outputs of the reference C implementation (xoshiro256starstar.c by Blackman
// and Vigna) from the state {1, 2, 3, 4}, as published in the test vectors of other
// implementations (e.g. the Rust crate rand_xoshiro). The first follows by hand too:
// rotl(2 * 5, 7) * 9 = 1280 * 9 = 11520.
TEST(Rng, MatchesTheReferenceXoshiro256StarStarOutputs) {
  Rng rng = Rng::FromState({1, 2, 3, 4});
  const std::uint64_t expected[] = {11520ULL,
                                    0ULL,
                                    1509978240ULL,
                                    1215971899390074240ULL,
                                    1216172134540287360ULL,
                                    607988272756665600ULL,
                                    16172922978634559625ULL,
                                    8476171486693032832ULL,
                                    10595114339597558777ULL,
                                    2904607092377533576ULL};
  for (const std::uint64_t e : expected) EXPECT_EQ(rng.Next(), e);
}

// Mix64 is one splitmix64 output (Steele, Lea and Flood 2014) from the state x; the published
// splitmix64 outputs from the seed 1234567 are its values at 1234567 + k * golden.
TEST(Rng, Mix64IsTheReferenceSplitMix64) {
  const std::uint64_t expected[] = {6457827717110365317ULL, 3203168211198807973ULL,
                                    9817491932198370423ULL, 4593380528125082431ULL,
                                    16408922859458223821ULL};
  std::uint64_t state = 1234567;
  for (const std::uint64_t e : expected) {
    EXPECT_EQ(Mix64(state), e);
    state += 0x9E3779B97F4A7C15ULL;
  }
}

// Seeding: the state is four successive splitmix64 outputs from seed ^ golden * (stream + 1).
// With seed = golden and stream 0 that start is 0, whose outputs are published
// (0xe220a8397b1dcdaf, ...; also the first draws of Java's SplittableRandom(0)).
TEST(Rng, SeedingIsSplitMix64FromTheMixedSeed) {
  const Rng rng(0x9E3779B97F4A7C15ULL, 0);
  const Rng::State expected = {0xE220A8397B1DCDAFULL, 0x6E789E6AA1B965F4ULL, 0x06C45D188009454FULL,
                               0xF88BB8A8724C81ECULL};
  EXPECT_EQ(rng.state(), expected);
  // The same through Mix64, an independent path to the same numbers.
  Rng::State via_mix{};
  for (int i = 0; i < 4; ++i)
    via_mix[i] = Mix64(static_cast<std::uint64_t>(i) * 0x9E3779B97F4A7C15ULL);
  EXPECT_EQ(rng.state(), via_mix);
}

TEST(Rng, StateRoundTripContinuesTheSequence) {
  Rng a(42, 3);
  for (int i = 0; i < 17; ++i) a.Next();
  Rng b = Rng::FromState(a.state());
  for (int i = 0; i < 100; ++i) ASSERT_EQ(a.Next(), b.Next());
  Rng c(1);
  c.set_state(a.state());
  EXPECT_EQ(c.Next(), a.Next());
}

TEST(Rng, SeedsAndStreamsGiveDifferentSequences) {
  Rng a(7, 0), b(7, 1), c(8, 0), a2(7, 0);
  const std::uint64_t x = a.Next();
  EXPECT_EQ(a2.Next(), x);
  EXPECT_NE(b.Next(), x);
  EXPECT_NE(c.Next(), x);
}

TEST(Rng, UniformIsTheTop53BitsInTheUnitInterval) {
  Rng a(5), b(5);
  for (int i = 0; i < 1000; ++i) {
    const double u = a.Uniform();
    EXPECT_EQ(u, std::ldexp(static_cast<double>(b.Next() >> 11), -53));
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
  }
}

TEST(Rng, IntAndBelowStayInRangeAndCoverIt) {
  Rng rng(11);
  std::vector<int> hits_int(7, 0), hits_below(7, 0);
  for (int i = 0; i < 7000; ++i) {
    const int k = rng.Int(7);
    ASSERT_GE(k, 0);
    ASSERT_LT(k, 7);
    ++hits_int[k];
    const std::uint64_t j = rng.Below(7);
    ASSERT_LT(j, 7u);
    ++hits_below[j];
  }
  // Each of 7 equally likely values expects 1000 hits (sd ~ 29); 850 is > 5 sd away.
  for (int k = 0; k < 7; ++k) {
    EXPECT_GT(hits_int[k], 850) << k;
    EXPECT_GT(hits_below[k], 850) << k;
  }
  EXPECT_EQ(rng.Below(0), 0u);
  EXPECT_EQ(rng.Below(1), 0u);
  EXPECT_EQ(rng.Int(1), 0);
}

// Below rejects the draws at or above the largest multiple of n: for n = 2^63 + 1 that limit is
// 2^63 + 1, so the accepted draw r gives r % n == r. Compared against the raw stream.
TEST(Rng, BelowRejectsTheBiasedTail) {
  const std::uint64_t n = (1ULL << 63) + 1;
  Rng a(3), raw(3);
  for (int i = 0; i < 50; ++i) {
    const std::uint64_t got = a.Below(n);
    std::uint64_t r = raw.Next();
    while (r >= n) r = raw.Next();
    ASSERT_EQ(got, r);
  }
}

TEST(Rng, NormalHasUnitMomentsAndBernoulliItsRate) {
  Rng rng(2024);
  const int n = 200000;
  double sum = 0, sum2 = 0;
  int ones = 0;
  for (int i = 0; i < n; ++i) {
    const double z = rng.Normal();
    ASSERT_TRUE(std::isfinite(z));
    sum += z;
    sum2 += z * z;
    ones += rng.Bernoulli(0.3) ? 1 : 0;
  }
  const double mean = sum / n, var = sum2 / n - mean * mean;
  // Standard errors: mean 1/sqrt(n) = 0.0022, variance sqrt(2/n) = 0.0032, rate 0.001.
  EXPECT_NEAR(mean, 0.0, 0.012);
  EXPECT_NEAR(var, 1.0, 0.016);
  EXPECT_NEAR(static_cast<double>(ones) / n, 0.3, 0.005);
  EXPECT_FALSE(Rng(1).Bernoulli(0.0));
  EXPECT_TRUE(Rng(1).Bernoulli(1.0));
}

TEST(Rng, ShuffleIsASeededPermutation) {
  std::vector<int> v(100), w;
  std::iota(v.begin(), v.end(), 0);
  w = v;
  Rng a(9), b(9), c(10);
  a.Shuffle(&v);
  b.Shuffle(&w);
  EXPECT_EQ(v, w);
  std::vector<int> sorted = v;
  std::sort(sorted.begin(), sorted.end());
  std::vector<int> id(100);
  std::iota(id.begin(), id.end(), 0);
  EXPECT_EQ(sorted, id);
  EXPECT_NE(v, id);
  std::vector<int> x = id;
  c.Shuffle(&x);
  EXPECT_NE(x, v);
}

TEST(Rng, DeriveSeedSeparatesPurposesAndSeeds) {
  EXPECT_EQ(DeriveSeed(1, "lhs/a"), DeriveSeed(1, "lhs/a"));
  EXPECT_NE(DeriveSeed(1, "lhs/a"), DeriveSeed(1, "lhs/b"));
  EXPECT_NE(DeriveSeed(1, "lhs/a"), DeriveSeed(2, "lhs/a"));
  // FNV-1a of the empty string is its offset basis, so the definition gives this value.
  EXPECT_EQ(DeriveSeed(5, ""), Mix64(Mix64(5) ^ 0xCBF29CE484222325ULL));
}

}  // namespace
}  // namespace srmpc
