// The vectorised transcendental kernels against libm. This file is built twice: linked to
// the library (the instruction-set clone this CPU selects) and with the kernels compiled for
// baseline x86-64 only (SRMPC_NO_TARGET_CLONES), so that both code paths are checked here.
#include "srmpc/sr_engine/fast_math.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

// Distinct suite names, so that ctest lists both builds.
#ifdef SRMPC_NO_TARGET_CLONES
#define FAST_MATH_SUITE SrFastMathBaseline
#else
#define FAST_MATH_SUITE SrFastMath
#endif

namespace srmpc::sr {
namespace {

TEST(FAST_MATH_SUITE, SinCosMatchLibm) {
  std::vector<double> xs;
  for (int i = -20000; i <= 20000; ++i) xs.push_back(i * 0.00123);
  for (double x :
       {1e-300, 0.0, -0.0, 1e4, -99999.0, 2e5, 1e300, 3.141592653589793, 1.5707963267948966})
    xs.push_back(x);
  for (bool cosine : {false, true}) {
    std::vector<double> v = xs;
    fast::SinCosInPlace(v.data(), static_cast<int>(v.size()), cosine);
    for (std::size_t i = 0; i < xs.size(); ++i) {
      const double want = cosine ? std::cos(xs[i]) : std::sin(xs[i]);
      EXPECT_NEAR(v[i], want, 4e-16 * std::max(1.0, std::abs(xs[i]) * 1e-5)) << xs[i];
    }
  }
  std::vector<double> nan = {std::nan(""), INFINITY};
  fast::SinCosInPlace(nan.data(), 2, false);
  EXPECT_TRUE(std::isnan(nan[0]));
  EXPECT_TRUE(std::isnan(nan[1]));
}

// Distance in units in the last place of `want` (0 when both are the same NaN/Inf class).
double UlpDistance(double got, double want) {
  if (got == want || (std::isnan(got) && std::isnan(want))) return 0;
  const double a = std::abs(want);
  return std::abs(got - want) / (std::nextafter(a, INFINITY) - a);
}

// Arguments over the whole range a search meets: log-uniform magnitudes of both signs, a
// dense grid, the edges of the fast paths, and the special values.
std::vector<double> TranscendentalArguments(double max_exponent) {
  std::vector<double> xs;
  std::uint64_t state = 12345;
  auto uniform = [&] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) * 0x1.0p-53;
  };
  for (int i = 0; i < 200000; ++i) {
    const double mag = std::exp((2 * uniform() - 1) * max_exponent);
    xs.push_back(uniform() < 0.5 ? -mag : mag);
  }
  for (int i = -10000; i <= 10000; ++i) xs.push_back(i * 0.0731);
  for (double x : {0.0,
                   -0.0,
                   1e-310,
                   -1e-310,
                   2.2250738585072014e-308,
                   707.9,
                   708.0,
                   708.1,
                   709.7,
                   709.8,
                   -708.0,
                   -708.1,
                   -745.2,
                   -746.0,
                   1.0,
                   0.5,
                   2.0,
                   0.7071067811865476,
                   1.4142135623730951,
                   1e308,
                   -1e308}) {
    xs.push_back(x);
  }
  for (double x : {double{INFINITY}, -double{INFINITY}, std::nan("")}) xs.push_back(x);
  return xs;
}

TEST(FAST_MATH_SUITE, ExpLogMatchLibmWithinOneUlp) {
  for (bool is_log : {false, true}) {
    const std::vector<double> xs = TranscendentalArguments(is_log ? 700.0 : 6.6);
    std::vector<double> v = xs;
    // Odd length: the last chunk is partial.
    if (is_log) {
      fast::LogInPlace(v.data(), static_cast<int>(v.size()));
    } else {
      fast::ExpInPlace(v.data(), static_cast<int>(v.size()));
    }
    double worst = 0;
    for (std::size_t i = 0; i < xs.size(); ++i) {
      const double want = is_log ? std::log(xs[i]) : std::exp(xs[i]);
      ASSERT_EQ(std::isnan(v[i]), std::isnan(want)) << (is_log ? "log " : "exp ") << xs[i];
      ASSERT_EQ(std::isinf(v[i]), std::isinf(want)) << (is_log ? "log " : "exp ") << xs[i];
      if (!std::isnan(want)) {
        ASSERT_EQ(std::signbit(v[i]), std::signbit(want)) << xs[i];
      }
      worst = std::max(worst, UlpDistance(v[i], want));
    }
    EXPECT_LE(worst, 1.0) << (is_log ? "log" : "exp");
  }
}

}  // namespace
}  // namespace srmpc::sr
