// std::round, std::fmin and std::fmax without the libm calls (issue 13: ~20 instructions a round,
// 36 rounds and ~70 fmin/fmax per CANopen cycle). The same results for every double, NaN and the
// sign of zero included (tests/drives/test_fast_math.cc compares them bit for bit with libm's).
#pragma once

#include <cmath>
#include <cstdint>

namespace rapr::drives {

/// Rounds half away from zero, exactly as std::round: |x| >= 2^52, infinities and NaN are returned
/// as they are (already integral, or NaN); otherwise the integer part is exact in int64 and the
/// fraction x - trunc(x) is exact, so comparing it with ±0.5 decides as std::round does.
inline double RoundHalfAway(double x) noexcept {
  if (!(std::fabs(x) < 4503599627370496.0)) return x;  // 2^52
  double t = static_cast<double>(static_cast<int64_t>(x));
  const double frac = x - t;
  if (frac >= 0.5)
    t += 1.0;
  else if (frac <= -0.5)
    t -= 1.0;
  return std::copysign(t, x);  // -0.3 -> -0.0, as std::round
}

/// libm's fmin: the other operand when one is NaN; otherwise a < b ? a : b (x86-64's minsd:
/// fmin(-0.0, +0.0) is +0.0; GCC's own inline expansion of std::fmin gives -0.0 there, the only
/// case where the two differ).
inline double FMin(double a, double b) noexcept {
  if (std::isnan(a)) return b;
  if (std::isnan(b)) return a;
  return a < b ? a : b;
}

/// libm's fmax: the other operand when one is NaN; otherwise a > b ? a : b (x86-64's maxsd).
inline double FMax(double a, double b) noexcept {
  if (std::isnan(a)) return b;
  if (std::isnan(b)) return a;
  return a > b ? a : b;
}

/// FMax(lo, FMin(hi, RoundHalfAway(x))) for integral bounds lo < hi, both nonzero: inside
/// (lo, hi) the rounded value is already within [lo, hi] (rounding is monotonic and keeps
/// integers), so the clamps are skipped; NaN, infinities and everything else take the full path.
inline double RoundClamped(double x, double lo, double hi) noexcept {
  if (x > lo && x < hi) return RoundHalfAway(x);
  return FMax(lo, FMin(hi, RoundHalfAway(x)));
}

/// static_cast<int64_t>(RoundClamped(x, lo, hi)) for integral bounds lo < hi, both nonzero and
/// within ±2^52 (issue 13: every caller converts the rounded value to an integer). Inside (lo, hi)
/// |x| < 2^52, so RoundHalfAway's range test is skipped, and so is its copysign (the sign of a zero
/// does not survive the conversion) and the integer part's conversion back to double; the rest
/// takes RoundClamped's path (tests/drives/test_fast_math.cc compares the two).
inline int64_t RoundClampedToInt(double x, double lo, double hi) noexcept {
  if (x > lo && x < hi) {
    const int64_t t = static_cast<int64_t>(x);  // exact: |x| < 2^52
    const double frac = x - static_cast<double>(t);
    return t + (frac >= 0.5 ? 1 : 0) - (frac <= -0.5 ? 1 : 0);
  }
  return static_cast<int64_t>(FMax(lo, FMin(hi, RoundHalfAway(x))));
}

}  // namespace rapr::drives
