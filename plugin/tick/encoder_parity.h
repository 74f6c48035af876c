// The parity test of the encoder consistency monitor (ControllerSide::Monitor, the formulas of
// control::DegradedConfig): 9 encoders for 6 DoF leave a 3-dimensional parity space. Over one
// window, dq = q(now) - q(old) and Jm = (J(now) + J(old)) / 2 (the trapezoid: dq = integral of
// J(x) t dt ~ Jm dx); the least-squares motion dx = (Jm^T Jm)^-1 Jm^T dq and the parity residual
// r = dq - Jm dx = (I - Jm (Jm^T Jm)^-1 Jm^T) dq. Header-only, noexcept, no allocation.
// Computed once per tick: the lower triangle of Jm^T Jm (21 dot products of contiguous
// 9-columns, two at a time), a fixed-size Cholesky factor (cholesky6.h) and one solve, reused for r
// and the linearisation term. The sums are taken in the order Eigen's fixed-size expressions take
// them with SSE2 (2-wide packets); only the Cholesky factor (its inner sums' order, products by
// the pivots' reciprocals) differs from Eigen::LLT's in the last bits. tests/tick/test_tick.cc
// checks the values against the straightforward Eigen form (Eigen::LLT, the solve written twice),
// and `rapr faults` meets every assertion of its matrix (ctest faults.matrix).
#pragma once

#include <cmath>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "plugin/robot/types.h"
#include "plugin/robot/cholesky6.h"

namespace rapr::tick {

using robot::Cholesky6;
using robot::Unrolled;

struct EncoderParity {
  /// Evaluates the window (J_now, J_old, dq = q(now) - q(old), rad). Returns false when Jm^T Jm is
  /// not positive definite (the other members are then meaningless). Sets:
  ///  - residual_rad = |r|;
  ///  - threshold_rad = threshold0_rad + relative * |dq| + |(J_now - J_old) dx|: the floor, a
  ///    share of the motion and the linearisation's own error (how differently the two ends' J
  ///    map the fitted motion dx; near a leg's singular configuration J changes within the window
  ///    and this term, not a fault, dominates the residual).
  bool Evaluate(const robot::Matrix96d& J_now, const robot::Matrix96d& J_old,
                const robot::Vector9d& dq, double threshold0_rad, double relative) noexcept {
    // Jm = (J_now + J_old) * 0.5, unrolled (Eigen's assignment loops over the 27 packets).
#if defined(__SSE2__)
    const __m128d half = _mm_set1_pd(0.5);
    Unrolled<0, 27>([&](auto p) {
      constexpr int i = 2 * decltype(p)::value;
      _mm_storeu_pd(Jm.data() + i,
                    _mm_mul_pd(_mm_add_pd(_mm_loadu_pd(J_now.data() + i),
                                          _mm_loadu_pd(J_old.data() + i)),
                               half));
    });
#else
    Jm = (J_now + J_old) * 0.5;
#endif
    // Jm^T Jm (its lower triangle: Cholesky6 reads no more) and Jm^T dq: 27 dot products of
    // contiguous 9-columns.
    const double* jm = Jm.data();
    robot::Matrix6d G;
    robot::Vector6d rhs;
    Unrolled<0, 6>([&](auto c) {
      // Rows c..5 of column c, two at a time (a last odd one alone).
      constexpr int cc = decltype(c)::value;
      Unrolled<0, (7 - cc) / 2>([&](auto h) {
        constexpr int r = cc + 2 * decltype(h)::value;
        if constexpr (r + 1 < 6)
          Dot9x2(jm + 9 * r, jm + 9 * (r + 1), jm + 9 * cc, &G.coeffRef(r, cc));
        else
          G(r, cc) = Dot9(jm + 9 * r, jm + 9 * cc);
      });
    });
    Unrolled<0, 3>([&](auto h) {
      constexpr int c = 2 * decltype(h)::value;
      Dot9x2(jm + 9 * c, jm + 9 * (c + 1), dq.data(), &rhs.coeffRef(c));
    });
    if (!chol.Factor(G)) return false;
    const robot::Vector6d dx = chol.Solve(rhs);
    // r = dq - Jm dx and lin = (J_now - J_old) dx in one pass over the rows.
    robot::Vector9d lin;
    ResidualAndLinearisation(J_now.data(), J_old.data(), dq.data(), dx.data(), r.data(),
                             lin.data());
    double rr_dqdq[2];
    Dot9x2(r.data(), dq.data(), r.data(), dq.data(), rr_dqdq);
    residual_rad = std::sqrt(rr_dqdq[0]);
    threshold_rad = threshold0_rad + relative * std::sqrt(rr_dqdq[1]) +
                    std::sqrt(Dot9(lin.data(), lin.data()));
    return true;
  }

  /// a . b of two 9-vectors, summed as Eigen's fixed-size dot product sums them with 2-wide
  /// packets: ((a0 b0 + a2 b2) + (a4 b4 + a6 b6)) + ((a1 b1 + a3 b3) + (a5 b5 + a7 b7)) + a8 b8.
  static double Dot9(const double* a, const double* b) noexcept {
#if defined(__SSE2__)
    const __m128d p01 = _mm_mul_pd(_mm_loadu_pd(a), _mm_loadu_pd(b));
    const __m128d p23 = _mm_mul_pd(_mm_loadu_pd(a + 2), _mm_loadu_pd(b + 2));
    const __m128d p45 = _mm_mul_pd(_mm_loadu_pd(a + 4), _mm_loadu_pd(b + 4));
    const __m128d p67 = _mm_mul_pd(_mm_loadu_pd(a + 6), _mm_loadu_pd(b + 6));
    const __m128d s = _mm_add_pd(_mm_add_pd(p01, p23), _mm_add_pd(p45, p67));
    return (_mm_cvtsd_f64(s) + _mm_cvtsd_f64(_mm_unpackhi_pd(s, s))) + a[8] * b[8];
#else
    return Dot9Scalar(a, b);
#endif
  }
  /// out[0] = a0 . b, out[1] = a1 . b0 (b1 = b0 if not given): two Dot9, the same sums, one
  /// horizontal add.
  static void Dot9x2(const double* a0, const double* a1, const double* b0, double* out) noexcept {
    Dot9x2(a0, a1, b0, b0, out);
  }
  /// out[0] = a0 . b0, out[1] = a1 . b1.
  static void Dot9x2(const double* a0, const double* a1, const double* b0, const double* b1,
                     double* out) noexcept {
#if defined(__SSE2__)
    auto packets = [](const double* a, const double* b) {
      const __m128d p01 = _mm_mul_pd(_mm_loadu_pd(a), _mm_loadu_pd(b));
      const __m128d p23 = _mm_mul_pd(_mm_loadu_pd(a + 2), _mm_loadu_pd(b + 2));
      const __m128d p45 = _mm_mul_pd(_mm_loadu_pd(a + 4), _mm_loadu_pd(b + 4));
      const __m128d p67 = _mm_mul_pd(_mm_loadu_pd(a + 6), _mm_loadu_pd(b + 6));
      return _mm_add_pd(_mm_add_pd(p01, p23), _mm_add_pd(p45, p67));
    };
    const __m128d s0 = packets(a0, b0), s1 = packets(a1, b1);
    const __m128d h = _mm_add_pd(_mm_unpacklo_pd(s0, s1), _mm_unpackhi_pd(s0, s1));
    const __m128d t = _mm_mul_pd(_mm_set_pd(a1[8], a0[8]), _mm_set_pd(b1[8], b0[8]));
    _mm_storeu_pd(out, _mm_add_pd(h, t));
#else
    out[0] = Dot9Scalar(a0, b0);
    out[1] = Dot9Scalar(a1, b1);
#endif
  }
  /// Dot9 without SIMD, the same sums in the same order.
  static double Dot9Scalar(const double* a, const double* b) noexcept {
    const double lo = (a[0] * b[0] + a[2] * b[2]) + (a[4] * b[4] + a[6] * b[6]);
    const double hi = (a[1] * b[1] + a[3] * b[3]) + (a[5] * b[5] + a[7] * b[7]);
    return (lo + hi) + a[8] * b[8];
  }

  /// r = dq - Jm dx (Jm = this->Jm) and lin = (J_now - J_old) dx, column-major 9x6 J, summed as
  /// Eigen's fixed-size lazy product sums them: the rows in 2-wide packets, the columns in order
  /// 0..5; a row left over (row 8 with SSE2, every row without) as the pairwise
  /// (t0 + (t1 + t2)) + (t3 + (t4 + t5)).
  void ResidualAndLinearisation(const double* J_now, const double* J_old, const double* dq,
                                const double* dx, double* r_out, double* lin_out) const noexcept {
    const double* jm = Jm.data();
    int i = 0;
#if defined(__SSE2__)
    __m128d x[6];
    Unrolled<0, 6>([&](auto j) { x[j] = _mm_set1_pd(dx[j]); });
    Unrolled<0, 4>([&](auto p) {
      constexpr int i = 2 * decltype(p)::value;
      __m128d m = _mm_mul_pd(_mm_loadu_pd(jm + i), x[0]);
      __m128d l = _mm_mul_pd(_mm_sub_pd(_mm_loadu_pd(J_now + i), _mm_loadu_pd(J_old + i)), x[0]);
      Unrolled<1, 6>([&](auto j) {
        m = _mm_add_pd(m, _mm_mul_pd(_mm_loadu_pd(jm + 9 * j + i), x[j]));
        l = _mm_add_pd(l, _mm_mul_pd(_mm_sub_pd(_mm_loadu_pd(J_now + 9 * j + i),
                                                _mm_loadu_pd(J_old + 9 * j + i)),
                                     x[j]));
      });
      _mm_storeu_pd(r_out + i, _mm_sub_pd(_mm_loadu_pd(dq + i), m));
      _mm_storeu_pd(lin_out + i, l);
    });
    i = 8;
#endif
    for (; i < 9; ++i) {
      double m[6], l[6];
      Unrolled<0, 6>([&](auto j) {
        m[j] = jm[9 * j + i] * dx[j];
        l[j] = (J_now[9 * j + i] - J_old[9 * j + i]) * dx[j];
      });
      r_out[i] = dq[i] - ((m[0] + (m[1] + m[2])) + (m[3] + (m[4] + m[5])));
      lin_out[i] = (l[0] + (l[1] + l[2])) + (l[3] + (l[4] + l[5]));
    }
  }

  /// Isolation, after a successful Evaluate(): a fault f in joint m gives r = P e_m f
  /// (P = I - Jm (Jm^T Jm)^-1 Jm^T, symmetric, idempotent); the joint whose P e_m explains most of
  /// r has the largest |r_m| / sqrt(P_mm). Joints with P_mm <= 1e-9 (the others cannot check them)
  /// are skipped; -1 when none is left.
  int Isolate() const noexcept {
    int best = -1;
    double best_score = -1;
    for (int m = 0; m < 9; ++m) {
      const robot::Vector6d Jr = Jm.row(m).transpose();
      const double Pmm = 1.0 - Jr.dot(chol.Solve(Jr));
      if (!(Pmm > 1e-9)) continue;
      const double score = std::abs(r[m]) / std::sqrt(Pmm);
      if (score > best_score) {
        best_score = score;
        best = m;
      }
    }
    return best;
  }

  robot::Matrix96d Jm;  ///< (J_now + J_old) / 2
  robot::Vector9d r;    ///< the parity residual, rad
  Cholesky6 chol;       ///< of Jm^T Jm
  double residual_rad = 0, threshold_rad = 0;
};

}  // namespace rapr::tick
