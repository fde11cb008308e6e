#pragma once
// Root finding, one implementation for the tree: bisection of a bracket on a predicate, and Brent's method
// on a sign change. Header-only templates, so the callers' functions inline.
#include <algorithm>
#include <cmath>
#include <utility>

namespace stockline::core {

struct Bracket {
  double lo = 0.0, hi = 0.0;
  double mid() const { return 0.5 * (lo + hi); }
};

// Bisection of [lo, hi] for the point where `below(x)` turns from true (x under the root) to false: each
// step replaces lo by the midpoint m when below(m), hi otherwise. At most `max_halvings` steps, fewer when
// hi - lo <= width_tol first. Returns the last bracket.
template <class Below>
Bracket bisect(Below&& below, double lo, double hi, int max_halvings, double width_tol = 0.0) {
  for (int k = 0; k < max_halvings && hi - lo > width_tol; ++k) {
    const double m = 0.5 * (lo + hi);
    (below(m) ? lo : hi) = m;
  }
  return {lo, hi};
}

struct Root {
  double x = 0.0;
  int iterations = 0;  // evaluations of f inside the loop (the bracket's end values are given)
  bool converged = false;
};

// Brent's method on [a, b] with fa = f(a), fb = f(b) of opposite signs (or one of them within ftol):
// inverse quadratic interpolation, secant or bisection at each step, until |f(x)| <= ftol. Stops
// unconverged after max_iter evaluations or when the bracket is below 1e-15 wide.
template <class F>
Root brent(F&& f, double a, double b, double fa, double fb, double ftol, int max_iter) {
  Root r;
  if (std::abs(fa) <= ftol) return {a, 0, true};
  if (std::abs(fb) <= ftol) return {b, 0, true};
  if (std::abs(fa) < std::abs(fb)) std::swap(a, b), std::swap(fa, fb);
  double c = a, fc = fa, d = b - a;
  bool mflag = true;
  for (r.iterations = 0; r.iterations < max_iter; ++r.iterations) {
    double s;
    if (fa != fc && fb != fc) {
      s = a * fb * fc / ((fa - fb) * (fa - fc)) + b * fa * fc / ((fb - fa) * (fb - fc)) +
          c * fa * fb / ((fc - fa) * (fc - fb));
    } else {
      s = b - fb * (b - a) / (fb - fa);
    }
    const double lo = std::min((3.0 * a + b) / 4.0, b), hi = std::max((3.0 * a + b) / 4.0, b);
    const bool bisect = !(s > lo && s < hi) || (mflag && std::abs(s - b) >= std::abs(b - c) / 2.0) ||
                        (!mflag && std::abs(s - b) >= std::abs(c - d) / 2.0) ||
                        (mflag && std::abs(b - c) < 1e-15) || (!mflag && std::abs(c - d) < 1e-15);
    if (bisect) s = 0.5 * (a + b);
    mflag = bisect;
    const double fs = f(s);
    d = c;
    c = b, fc = fb;
    if (fa * fs < 0.0) {
      b = s, fb = fs;
    } else {
      a = s, fa = fs;
    }
    if (std::abs(fa) < std::abs(fb)) std::swap(a, b), std::swap(fa, fb);
    if (std::abs(fb) <= ftol) {
      r.converged = true;
      ++r.iterations;
      r.x = b;
      return r;
    }
    if (std::abs(b - a) < 1e-15) break;
  }
  r.x = b;
  return r;
}

}  // namespace stockline::core
