// SinCos: sin x and cos x of an angle, and SinCos9 of nine at once, for the crank tips of the
// 2 kHz tick (issue 13: glibc's sincos cost ~110 instructions a call, nine calls a tick, ~4 % of
// the CANopen HIL tick; SinCos9 takes ~65 an angle, two angles per SSE2 packet).
//
// Method (textbook, e.g. J.-M. Muller, "Elementary Functions", ch. 11 and 14):
//  - reduction by pi/2: n = round(x 2/pi), x = n pi/2 + (y + t), with pi/2 split into three
//    parts (Cody and Waite) -- the first two of 33 significant bits, so that n times each is
//    exact for |n| < 2^20 -- and t the rounding error of y (one Fast2Sum);
//  - on |y| <= pi/4 (+ a few ulp): the Taylor polynomials of sin to degree 17 and of cos to
//    degree 18 (the first omitted terms are < 1e-19 there), by Estrin's scheme, plus the
//    first-order tail terms t cos y and -t sin y;
//  - the quadrant n mod 4 by swapping and negating.
// Beyond |x| = 2^19 (no joint of this robot gets there) and for a non-finite x: std::sin and
// std::cos. SinCos and SinCos9 do the same IEEE operations in the same order (SSE2 packets are
// lane-wise the scalar operations; no contraction into FMA on x86-64 without -mfma), so they agree
// bit for bit; a build that contracts (-mfma with -ffp-contract=fast) may differ in the last bit,
// which test_sincos reports. The kinematics take every tip of one evaluation from SinCos9 (FK and
// EvaluateFromJoints alike). Accuracy against glibc and the bitwise agreement:
// tests/robot/test_sincos.cc.
#pragma once

#include <cmath>
#include <cstdint>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace rapr::robot {

namespace sincos_detail {
constexpr double kLimit = 0x1p19;  // |x| beyond: std::sin / std::cos
constexpr double kTwoOverPi = 0x1.45f306dc9c883p-1;
constexpr double kPio2Hi = 0x1.921fb544p0;         // pi/2's first 33 significant bits
constexpr double kPio2Mid = 0x1.0b4611a6p-34;      // its next 33
constexpr double kPio2Lo = 0x1.3198a2e037073p-69;  // the rest, rounded to nearest
constexpr double kShift = 0x1.8p52;                // (v + shift) - shift = round(v), |v| < 2^51
// 1/k! for the Taylor coefficients (exact constant expressions, rounded once).
constexpr double S1 = -1.0 / 6, S2 = 1.0 / 120, S3 = -1.0 / 5040, S4 = 1.0 / 362880,
                 S5 = -1.0 / 39916800, S6 = 1.0 / 6227020800, S7 = -1.0 / 1307674368000,
                 S8 = 1.0 / 355687428096000;
constexpr double C1 = 1.0 / 24, C2 = -1.0 / 720, C3 = 1.0 / 40320, C4 = -1.0 / 3628800,
                 C5 = 1.0 / 479001600, C6 = -1.0 / 87178291200, C7 = 1.0 / 20922789888000,
                 C8 = -1.0 / 6402373705728000;
#if defined(__SSE2__)
// SinCos9's constants as aligned pairs (a packet operand straight from memory, no broadcast).
enum Pair { kPTwoOverPi, kPShift, kPPio2Hi, kPPio2Mid, kPPio2Lo, kPHalf, kPOne, kPLimit,
            kPS1, kPS2, kPS3, kPS4, kPS5, kPS6, kPS7, kPS8,
            kPC1, kPC2, kPC3, kPC4, kPC5, kPC6, kPC7, kPC8, kPairs };
// Defined in sincos.cc, out of sight of SinCos9's translation units: GCC 12 (-mtune=generic) would
// rebuild a known {v, v} from a scalar constant with movsd + unpcklpd for every use (two
// instructions, 24 a packet); an unknown one is an operand straight from memory.
alignas(16) extern const double kPair[kPairs][2];
inline __m128d K(Pair i) noexcept { return _mm_load_pd(kPair[i]); }
#endif
}  // namespace sincos_detail

/// Sets *s = sin x and *c = cos x (radians). |error| <= 1 ulp of glibc's result for |x| <= 2^19
/// (tests/robot/test_sincos.cc); std::sin/std::cos beyond (NaN for NaN or Inf). sin(-0) is +0
/// (glibc: -0). noexcept, no allocation, no errno.
inline void SinCos(double x, double* s, double* c) noexcept {
  using namespace sincos_detail;
  if (!(std::abs(x) <= kLimit)) {  // also NaN and +-Inf
    *s = std::sin(x);
    *c = std::cos(x);
    return;
  }
  const double fn = (x * kTwoOverPi + kShift) - kShift;
  const int64_t n = static_cast<int64_t>(fn);
  // Exact: fn kPio2Hi is (|fn| < 2^20), and for n != 0 x lies within a factor 2 of it (Sterbenz).
  const double r = x - fn * kPio2Hi;
  const double w = fn * kPio2Mid;  // exact
  const double y = r - w;
  const double t = ((r - y) - w) - fn * kPio2Lo;  // Fast2Sum (|r| >= |w|): the reduced x is y + t
  const double z = y * y, z2 = z * z, z4 = z2 * z2;
  // sin y = y - y^3/3! + ... + y^17/17! = y + y z P(z); cos y = 1 - z/2 + z^2 Q(z); P and Q of
  // degree 7 by Estrin's scheme (a shorter dependency chain than Horner's).
  const double p = ((S1 + z * S2) + z2 * (S3 + z * S4)) + z4 * ((S5 + z * S6) + z2 * (S7 + z * S8));
  const double q = ((C1 + z * C2) + z2 * (C3 + z * C4)) + z4 * ((C5 + z * C6) + z2 * (C7 + z * C8));
  const double hz = 0.5 * z;
  const double one_minus_hz = 1.0 - hz;
  const double sin_y = y + ((y * z) * p + t * one_minus_hz);
  // 1 - z/2 and its rounding error ((1 - (1 - hz)) - hz, exact), then the small terms.
  const double cos_y = one_minus_hz + (((1.0 - one_minus_hz) - hz) + (z2 * q - y * t));
  // Quadrant: sin x = (sin y, cos y, -sin y, -cos y) and cos x = (cos y, -sin y, -cos y, sin y)
  // for n = 0, 1, 2, 3 (mod 4): swap when n is odd; sin's sign flips when bit 1 of n is set,
  // cos's when bit 1 of n + 1 is.
  const bool swap = (n & 1) != 0;
  const double a = swap ? cos_y : sin_y;
  const double b = swap ? sin_y : cos_y;
  *s = (n & 2) != 0 ? -a : a;
  *c = ((n + 1) & 2) != 0 ? -b : b;
}

/// SinCos of x[0..8] into s[0..8] and c[0..8], bitwise equal to nine SinCos calls: with SSE2 two
/// angles per packet (the ninth with a zero beside it), a packet with an angle beyond 2^19 or not
/// finite by SinCos. noexcept, no allocation.
inline void SinCos9(const double* x, double* s, double* c) noexcept {
#if defined(__SSE2__)
  using namespace sincos_detail;
  const __m128d sign = _mm_set1_pd(-0.0);
  for (int i = 0; i < 9; i += 2) {
    // Angles i and i + 1 (the ninth with a zero beside it, whose results are not stored).
    const __m128d xv = i < 8 ? _mm_loadu_pd(x + i) : _mm_set_sd(x[8]);
    if (_mm_movemask_pd(_mm_cmple_pd(_mm_andnot_pd(sign, xv), K(kPLimit))) != 3) {
      SinCos(x[i], s + i, c + i);
      if (i < 8) SinCos(x[i + 1], s + i + 1, c + i + 1);
      continue;
    }
    const __m128d shifted = _mm_add_pd(_mm_mul_pd(xv, K(kPTwoOverPi)), K(kPShift));
    const __m128d fn = _mm_sub_pd(shifted, K(kPShift));
    // n mod 4 in the low bits of shifted's significand (two's complement for n < 0).
    const __m128i nbits = _mm_castpd_si128(shifted);
    const __m128d r = _mm_sub_pd(xv, _mm_mul_pd(fn, K(kPPio2Hi)));
    const __m128d w = _mm_mul_pd(fn, K(kPPio2Mid));
    const __m128d y = _mm_sub_pd(r, w);
    const __m128d t =
        _mm_sub_pd(_mm_sub_pd(_mm_sub_pd(r, y), w), _mm_mul_pd(fn, K(kPPio2Lo)));
    const __m128d z = _mm_mul_pd(y, y), z2 = _mm_mul_pd(z, z), z4 = _mm_mul_pd(z2, z2);
    auto lin = [&](Pair a, Pair b) { return _mm_add_pd(K(a), _mm_mul_pd(z, K(b))); };
    // ((a1 + z a2) + z2 (a3 + z a4)) + z4 ((a5 + z a6) + z2 (a7 + z a8)), as SinCos.
    auto estrin = [&](Pair a1) {
      const auto a = [a1](int k) { return static_cast<Pair>(a1 + k); };
      return _mm_add_pd(
          _mm_add_pd(lin(a(0), a(1)), _mm_mul_pd(z2, lin(a(2), a(3)))),
          _mm_mul_pd(z4, _mm_add_pd(lin(a(4), a(5)), _mm_mul_pd(z2, lin(a(6), a(7))))));
    };
    const __m128d p = estrin(kPS1), q = estrin(kPC1);
    const __m128d hz = _mm_mul_pd(K(kPHalf), z);
    const __m128d one_minus_hz = _mm_sub_pd(K(kPOne), hz);
    const __m128d sin_y = _mm_add_pd(
        y, _mm_add_pd(_mm_mul_pd(_mm_mul_pd(y, z), p), _mm_mul_pd(t, one_minus_hz)));
    const __m128d cos_y = _mm_add_pd(
        one_minus_hz,
        _mm_add_pd(_mm_sub_pd(_mm_sub_pd(K(kPOne), one_minus_hz), hz),
                   _mm_sub_pd(_mm_mul_pd(z2, q), _mm_mul_pd(y, t))));
    // The quadrant as SinCos takes it: swap where n is odd (a lane mask 0 - (n & 1)), then the
    // sign bits ((n & 2) << 62 for sin, ((n + 1) & 2) << 62 for cos).
    const __m128i one = _mm_set1_epi64x(1), two = _mm_set1_epi64x(2);
    const __m128d swap =
        _mm_castsi128_pd(_mm_sub_epi64(_mm_setzero_si128(), _mm_and_si128(nbits, one)));
    const __m128d a = _mm_or_pd(_mm_and_pd(swap, cos_y), _mm_andnot_pd(swap, sin_y));
    const __m128d b = _mm_or_pd(_mm_and_pd(swap, sin_y), _mm_andnot_pd(swap, cos_y));
    const __m128d sign_s = _mm_castsi128_pd(_mm_slli_epi64(_mm_and_si128(nbits, two), 62));
    const __m128d sign_c = _mm_castsi128_pd(
        _mm_slli_epi64(_mm_and_si128(_mm_add_epi64(nbits, one), two), 62));
    const __m128d sv = _mm_xor_pd(a, sign_s), cv = _mm_xor_pd(b, sign_c);
    if (i < 8) {
      _mm_storeu_pd(s + i, sv);
      _mm_storeu_pd(c + i, cv);
    } else {
      _mm_store_sd(s + 8, sv);
      _mm_store_sd(c + 8, cv);
    }
  }
#else
  for (int i = 0; i < 9; ++i) SinCos(x[i], s + i, c + i);
#endif
}

}  // namespace rapr::robot
