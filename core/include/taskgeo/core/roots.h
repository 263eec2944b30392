#pragma once
// Root bracketing shared by the layers: Illinois regula falsi.
#include <algorithm>
#include <cmath>

namespace taskgeo {

// A root of f inside [lo, hi], given f_lo = f(lo) < 0 < f_hi = f(hi) (f_hi
// may be +infinity: "certainly above"; the step is then a bisection).
// Illinois regula falsi (the retained end's value is halved when the same
// end is kept twice, so convergence stays superlinear). Stops when
// |f| <= f_tolerance, returning that point, or when the bracket is narrower
// than x_relative * max(|lo|, |hi|) + x_absolute, returning the end with the
// smaller finite |f| (f may jump there).
template <class F>
double IllinoisRoot(const F& f, double lo, double hi, double f_lo, double f_hi, double f_tolerance, double x_relative,
                    double x_absolute) {
  int side = 0;
  for (;;) {
    if (hi - lo <= x_relative * std::max(std::abs(lo), std::abs(hi)) + x_absolute)
      return std::isfinite(f_hi) && std::abs(f_hi) < std::abs(f_lo) ? hi : lo;
    double u = std::isfinite(f_hi) ? (lo * f_hi - hi * f_lo) / (f_hi - f_lo) : 0.5 * (lo + hi);
    if (!(u > lo && u < hi)) u = 0.5 * (lo + hi);
    const double fu = f(u);
    if (std::abs(fu) <= f_tolerance) return u;
    if (fu < 0) {
      lo = u;
      f_lo = fu;
      if (side == -1 && std::isfinite(f_hi)) f_hi *= 0.5;
      side = -1;
    } else {
      hi = u;
      f_hi = fu;
      if (side == 1) f_lo *= 0.5;
      side = 1;
    }
  }
}

}  // namespace taskgeo
