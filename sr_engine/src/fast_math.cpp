#include "srmpc/sr_engine/fast_math.h"

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

#include "target_clones.h"

namespace srmpc::sr::fast {
namespace {

using u64 = std::uint64_t;

constexpr int kChunk = 256;                        // values processed per pass
constexpr double kRound = 6755399441055744.0;      // 1.5 * 2^52: x + kRound rounds x to an integer
constexpr u64 kRoundBits = 0x4338000000000000ULL;  // its bit pattern

// Copies the arguments that the vector loop cannot handle (`bad(x)` true) and patches them
// with libm afterwards. Most blocks have none, so the check is one vectorised OR-reduction.
template <typename Bad, typename Kernel, typename Libm>
inline void Chunked(double* a, int m, Bad bad, Kernel kernel, Libm libm) {
  double saved[kChunk];
  int where[kChunk];
  for (int i0 = 0; i0 < m; i0 += kChunk) {
    const int n = m - i0 < kChunk ? m - i0 : kChunk;
    double* v = a + i0;
    int any = 0;
    for (int i = 0; i < n; ++i) any |= bad(v[i]) ? 1 : 0;
    int nbad = 0;
    if (any) {
      for (int i = 0; i < n; ++i) {
        if (bad(v[i])) {
          where[nbad] = i;
          saved[nbad++] = v[i];
        }
      }
    }
    kernel(v, n);
    for (int k = 0; k < nbad; ++k) v[where[k]] = libm(saved[k]);
  }
}

// --- sin / cos ----------------------------------------------------------------------------

inline void SinCosKernel(double* v, int n, u64 quadrant_shift) {
  constexpr double kInvPio2 = 6.36619772367581382433e-01;
  constexpr double kPio2_1 = 1.57079632673412561417e+00;
  constexpr double kPio2_2 = 6.07710050650619224932e-11;
  constexpr double kPio2_3 = 2.02226624871116645580e-21;
  for (int i = 0; i < n; ++i) {
    const double x = v[i];
    const double t = x * kInvPio2 + kRound;
    const double k = t - kRound;  // nearest integer to x / (pi/2)
    const double r = ((x - k * kPio2_1) - k * kPio2_2) - k * kPio2_3;
    // The low mantissa bits of t hold 2^51 + k, so its two lowest bits are k mod 4 (also for
    // negative k); cos(x) = sin(x + pi/2) shifts the quadrant by one.
    const u64 q = (std::bit_cast<u64>(t) + quadrant_shift) & 3;
    const double z = r * r;
    const double ps =
        -1.66666666666666324348e-01 +
        z * (8.33333333332248946124e-03 +
             z * (-1.98412698298579493134e-04 +
                  z * (2.75573137070700676789e-06 +
                       z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10))));
    const double s = r + r * z * ps;
    const double pc =
        4.16666666666666019037e-02 +
        z * (-1.38888888888741095749e-03 +
             z * (2.48015872894767294178e-05 +
                  z * (-2.75573143513906633035e-07 +
                       z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11))));
    const double c = 1.0 - 0.5 * z + z * z * pc;
    // Odd quadrants take the cosine kernel, quadrants 2 and 3 flip the sign: bit operations,
    // so that the loop has no branch.
    const u64 pick_c = u64{0} - (q & 1);
    const u64 bits = (std::bit_cast<u64>(s) & ~pick_c) | (std::bit_cast<u64>(c) & pick_c);
    v[i] = std::bit_cast<double>(bits ^ ((q & 2) << 62));
  }
}

// --- exp ----------------------------------------------------------------------------------

inline void ExpKernel(double* v, int n) {
  constexpr double kInvLn2 = 1.44269504088896338700e+00;
  constexpr double kLn2Hi = 6.93147180369123816490e-01;
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  for (int i = 0; i < n; ++i) {
    const double x = v[i];
    const double t = x * kInvLn2 + kRound;
    const double k = t - kRound;
    const double r = (x - k * kLn2Hi) - k * kLn2Lo;  // |r| <= ln2 / 2
    // exp(r) by its Taylor series to r^13 (truncation < 2e-17 relative on |r| <= 0.347).
    double p = 1.0 / 6227020800.0;
    p = p * r + 1.0 / 479001600.0;
    p = p * r + 1.0 / 39916800.0;
    p = p * r + 1.0 / 3628800.0;
    p = p * r + 1.0 / 362880.0;
    p = p * r + 1.0 / 40320.0;
    p = p * r + 1.0 / 5040.0;
    p = p * r + 1.0 / 720.0;
    p = p * r + 1.0 / 120.0;
    p = p * r + 1.0 / 24.0;
    p = p * r + 1.0 / 6.0;
    p = p * r + 0.5;
    p = p * r * r + r;  // exp(r) - 1
    // 2^k from the integer held in t's mantissa; |k| <= 1022 because |x| <= kFastExpLimit.
    const u64 ki = std::bit_cast<u64>(t) - kRoundBits;
    const double scale = std::bit_cast<double>((ki + 1023) << 52);
    v[i] = scale + scale * p;
  }
}

// --- log ----------------------------------------------------------------------------------

inline void LogKernel(double* v, int n) {
  constexpr double kLn2Hi = 6.93147180369123816490e-01;
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  // Subtracting the bits of sqrt(1/2) moves the exponent boundary there: z = x / 2^k then
  // lies in [sqrt(1/2), sqrt(2)), where log1p(z - 1) converges fastest.
  constexpr u64 kOff = 0x3fe6a09e667f3bcdULL;
  for (int i = 0; i < n; ++i) {
    const u64 ix = std::bit_cast<u64>(v[i]);
    const u64 tmp = ix - kOff;
    // k = tmp >> 52 (arithmetic), converted to double without an int64 -> double conversion
    // (AVX2 has neither a vector arithmetic 64-bit shift nor that conversion): offset by 2^63,
    // shift logically (k + 2048), and read the integer back through the kRound trick.
    const u64 kb = ((tmp + 0x8000000000000000ULL) >> 52) + kRoundBits;
    const double k = (std::bit_cast<double>(kb) - kRound) - 2048.0;
    const double z = std::bit_cast<double>(ix - (tmp & 0xfff0000000000000ULL));
    const double f = z - 1.0;
    const double s = f / (2.0 + f);
    const double s2 = s * s;
    const double s4 = s2 * s2;
    const double t1 = s4 * (3.999999999940941908e-01 +
                            s4 * (2.222219843214978396e-01 + s4 * 1.531383769920937332e-01));
    const double t2 = s2 * (6.666666666666735130e-01 +
                            s4 * (2.857142874366239149e-01 +
                                  s4 * (1.818357216161805012e-01 + s4 * 1.479819860511658591e-01)));
    const double r = t1 + t2;
    const double hfsq = 0.5 * f * f;
    const double y = k * kLn2Hi - ((hfsq - (s * (hfsq + r) + k * kLn2Lo)) - f);
    // Negative arguments (also -Inf and negative subnormals) give NaN and zero gives -Inf,
    // as in libm, without leaving the vector loop: they are common in a search.
    const double x = v[i];
    v[i] = x < 0 ? std::numeric_limits<double>::quiet_NaN()
                 : (x == 0 ? -std::numeric_limits<double>::infinity() : y);
  }
}

}  // namespace

SRMPC_CLONES void SinCosInPlace(double* a, int m, bool cosine) {
  const u64 shift = cosine ? 1 : 0;
  Chunked(
      a, m, [](double x) { return !(std::fabs(x) <= kFastTrigLimit); },
      [shift](double* v, int n) { SinCosKernel(v, n, shift); },
      [cosine](double x) { return cosine ? std::cos(x) : std::sin(x); });
}

SRMPC_CLONES void ExpInPlace(double* a, int m) {
  Chunked(
      a, m, [](double x) { return !(std::fabs(x) <= kFastExpLimit); },
      [](double* v, int n) { ExpKernel(v, n); }, [](double x) { return std::exp(x); });
}

SRMPC_CLONES void LogInPlace(double* a, int m) {
  // The kernel handles normal positive numbers, zeros and negative numbers; libm takes
  // positive subnormals, +Inf and NaN.
  Chunked(
      a, m,
      [](double x) {
        const u64 e = (std::bit_cast<u64>(x) >> 52) & 0x7ff;
        return (e == 0x7ff && !(x < 0)) || (e == 0 && x > 0);
      },
      [](double* v, int n) { LogKernel(v, n); }, [](double x) { return std::log(x); });
}

}  // namespace srmpc::sr::fast
