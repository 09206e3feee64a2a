// Vectorisable sine and cosine for the batched interpreter. The libm versions are called one
// element at a time and dominate search time on trigonometric problems; these use a
// three-part Cody-Waite reduction by pi/2 and the classic fdlibm minimax kernels, branch-free
// so that the compiler vectorises the loops. Accuracy: within a few ulp of libm for
// |x| <= 1e5; larger arguments (rare, and meaningless for a model) fall back to libm.
#pragma once

#include <cmath>

namespace srmpc::sr::fast {

inline constexpr double kFastTrigLimit = 1e5;

namespace detail {
inline constexpr double kInvPio2 = 6.36619772367581382433e-01;
inline constexpr double kPio2_1 = 1.57079632673412561417e+00;
inline constexpr double kPio2_2 = 6.07710050650619224932e-11;
inline constexpr double kPio2_3 = 2.02226624871116645580e-21;
inline constexpr double kRound = 6755399441055744.0;  // 1.5 * 2^52

// sin and cos of r in [-pi/4, pi/4].
inline void Kernels(double r, double* s, double* c) {
  const double z = r * r;
  const double ps = -1.66666666666666324348e-01 +
                    z * (8.33333333332248946124e-03 +
                         z * (-1.98412698298579493134e-04 +
                              z * (2.75573137070700676789e-06 +
                                   z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10))));
  *s = r + r * z * ps;
  const double pc = 4.16666666666666019037e-02 +
                    z * (-1.38888888888741095749e-03 +
                         z * (2.48015872894767294178e-05 +
                              z * (-2.75573143513906633035e-07 +
                                   z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11))));
  *c = 1.0 - 0.5 * z + z * z * pc;
}

// Reduced argument and quadrant (0..3, as a double).
inline double Reduce(double x, double* q) {
  const double k = (x * kInvPio2 + kRound) - kRound;  // nearest integer
  const double r = ((x - k * kPio2_1) - k * kPio2_2) - k * kPio2_3;
  *q = k - 4.0 * std::floor(k * 0.25);
  return r;
}
}  // namespace detail

// a[i] = sin(a[i]) (cos when `cosine`), in place, m values.
inline void SinCosInPlace(double* a, int m, bool cosine) {
  double big[256];
  int nbig = 0;
  int where[256];
  for (int i0 = 0; i0 < m; i0 += 256) {
    const int n = m - i0 < 256 ? m - i0 : 256;
    double* v = a + i0;
    nbig = 0;
    for (int i = 0; i < n; ++i) {
      if (!(std::fabs(v[i]) <= kFastTrigLimit)) {
        where[nbig] = i;
        big[nbig++] = v[i];
      }
    }
    for (int i = 0; i < n; ++i) {
      double q;
      const double r = detail::Reduce(v[i], &q);
      double s, c;
      detail::Kernels(r, &s, &c);
      const double qq = cosine ? q + 1.0 : q;  // cos(x) = sin(x + pi/2)
      const double q4 = qq >= 4.0 ? qq - 4.0 : qq;
      const double mag = (q4 == 1.0 || q4 == 3.0) ? c : s;
      v[i] = q4 >= 2.0 ? -mag : mag;
    }
    for (int k = 0; k < nbig; ++k) v[where[k]] = cosine ? std::cos(big[k]) : std::sin(big[k]);
  }
}

}  // namespace srmpc::sr::fast
