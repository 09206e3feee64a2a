// Brent's method (Brent 1973, "Algorithms for Minimization without Derivatives", ch. 4) for a
// bracketed root of a continuous scalar function: inverse quadratic interpolation and secant
// steps, falling back to bisection, so it never leaves the bracket and converges superlinearly.
#pragma once

#include <cmath>
#include <limits>
#include <utility>

namespace srmpc::esp::internal {

struct BrentResult {
  double x = 0;
  double fx = 0;
  int iterations = 0;
  bool converged = false;
};

// Requires fa, fb of opposite sign (or one of them zero). Stops when the bracket is below
// 2 (4 eps |x| + xtol) or f(x) == 0.
template <typename F>
BrentResult BrentRoot(const F& f, double a, double b, double fa, double fb, double xtol = 0.0,
                      int max_iterations = 200) {
  BrentResult r;
  if (fa == 0) return {a, fa, 0, true};
  if (fb == 0) return {b, fb, 0, true};
  if ((fa > 0) == (fb > 0)) return {b, fb, 0, false};
  constexpr double eps = std::numeric_limits<double>::epsilon();
  double c = a, fc = fa, d = b - a, e = d;
  for (int it = 1; it <= max_iterations; ++it) {
    if ((fb > 0) == (fc > 0)) {  // keep the root between b and c
      c = a;
      fc = fa;
      d = e = b - a;
    }
    if (std::abs(fc) < std::abs(fb)) {  // b is the best estimate
      a = b;
      b = c;
      c = a;
      fa = fb;
      fb = fc;
      fc = fa;
    }
    const double tol = 2 * eps * std::abs(b) + 0.5 * xtol;
    const double m = 0.5 * (c - b);
    if (std::abs(m) <= tol || fb == 0) return {b, fb, it, true};
    if (std::abs(e) >= tol && std::abs(fa) > std::abs(fb)) {
      double p, q;
      const double s = fb / fa;
      if (a == c) {  // secant
        p = 2 * m * s;
        q = 1 - s;
      } else {  // inverse quadratic interpolation
        const double qa = fa / fc, rb = fb / fc;
        p = s * (2 * m * qa * (qa - rb) - (b - a) * (rb - 1));
        q = (qa - 1) * (rb - 1) * (s - 1);
      }
      if (p > 0) {
        q = -q;
      } else {
        p = -p;
      }
      if (2 * p < std::min(3 * m * q - std::abs(tol * q), std::abs(e * q))) {
        e = d;
        d = p / q;
      } else {
        d = m;
        e = m;
      }
    } else {
      d = m;
      e = m;
    }
    a = b;
    fa = fb;
    b += std::abs(d) > tol ? d : (m > 0 ? tol : -tol);
    fb = f(b);
  }
  return {b, fb, max_iterations, false};
}

// Scans [lo, hi] on `n` equal intervals and returns the first subinterval whose end values
// change sign, as {x_left, x_right, f_left, f_right}; `found` is false when there is none.
struct Bracket {
  double a = 0, b = 0, fa = 0, fb = 0;
  bool found = false;
};

template <typename F>
Bracket FirstSignChange(const F& f, double lo, double hi, int n) {
  Bracket br;
  double x_prev = lo, f_prev = f(lo);
  for (int i = 1; i <= n; ++i) {
    const double x = lo + (hi - lo) * static_cast<double>(i) / n;
    const double fx = f(x);
    if (std::isfinite(f_prev) && std::isfinite(fx) && (f_prev > 0) != (fx > 0)) {
      return {x_prev, x, f_prev, fx, true};
    }
    if (f_prev == 0) return {x_prev, x_prev, f_prev, f_prev, true};
    x_prev = x;
    f_prev = fx;
  }
  return br;
}

}  // namespace srmpc::esp::internal
