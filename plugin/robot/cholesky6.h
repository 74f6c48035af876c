// A fixed-size Cholesky factorisation A = L L^T of a symmetric positive definite 6x6 matrix and its
// solves, for the 2 kHz tick's normal equations: the controller's J^T J (the twist estimate and
// the distribution of eq. (18), plugin/control) and the encoder consistency monitor's
// (plugin/tick/encoder_parity.h). Eigen::LLT<Matrix6d> runs its generic unblocked code on
// dynamic-size blocks (a general matrix-vector product per column) and computes the matrix's l1
// norm for rcond(), which neither ever asks for (issue 13: 1.2k instructions a factorisation
// against 0.19k here). This is the same algorithm (column by column, the same pivot test) as
// straight-line code: every loop is unrolled at compile time (Unrolled<>); one division per pivot
// (its reciprocal, kept for the solves) where Eigen divides every entry. Tested against Eigen::LLT
// in tests/tick/test_tick.cc. Header-only, noexcept, no allocation.
#pragma once

#include <cmath>
#include <type_traits>

#include "plugin/robot/types.h"

namespace rapr::robot {

/// Calls f(std::integral_constant<int, i>{}) for i = B, B + 1, ..., E - 1, unrolled at compile
/// time (the compiler's own unrolling leaves nested loops with varying bounds rolled). Index an
/// Eigen object with int{i}: Eigen 3.4 reads an integral_constant index as an indexed view.
template <int B, int E, class F>
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
inline void Unrolled(F&& f) noexcept {
  if constexpr (B < E) {
    f(std::integral_constant<int, B>{});
    Unrolled<B + 1, E>(f);
  }
}

class Cholesky6 {
 public:
  /// Factors A = L L^T from the lower triangle of `A` (the strictly upper triangle is not read).
  /// Returns false when a pivot is not positive (Eigen::LLT's NumericalIssue: A is not positive
  /// definite, up to rounding); the factor is then unusable. As Eigen::LLT, a NaN pivot is not
  /// detected (it propagates into the solves).
  bool Factor(const Matrix6d& A) noexcept {
    bool ok = true;
    Unrolled<0, 6>([&](auto kc) {
      constexpr int k = decltype(kc)::value;
      if (!ok) return;
      double d = A(k, k);
      if constexpr (k > 0) {
        double s = L_[k][0] * L_[k][0];
        Unrolled<1, k>([&](auto j) { s += L_[k][j] * L_[k][j]; });
        d -= s;
      }
      if (d <= 0) {
        ok = false;
        return;
      }
      d = std::sqrt(d);
      L_[k][k] = d;
      const double inv_d = 1.0 / d;
      inv_diag_[k] = inv_d;
      Unrolled<k + 1, 6>([&](auto i) {
        double a = A(int{i}, k);
        Unrolled<0, k>([&](auto j) { a -= L_[i][j] * L_[k][j]; });
        L_[i][k] = a * inv_d;
      });
    });
    ok_ = ok;
    return ok;
  }

  /// The last Factor()'s result (false before any).
  bool ok() const noexcept { return ok_; }

  /// x = A^-1 b = L^-T L^-1 b (forward, then back substitution). After a successful Factor().
  Vector6d Solve(const Vector6d& b) const noexcept {
    double y[6];
    Unrolled<0, 6>([&](auto ic) {
      constexpr int i = decltype(ic)::value;
      double a = b[i];
      Unrolled<0, i>([&](auto j) { a -= L_[i][j] * y[j]; });
      y[i] = a * inv_diag_[i];
    });
    Vector6d x;
    Unrolled<0, 6>([&](auto ic) {
      constexpr int i = 5 - decltype(ic)::value;
      double a = y[i];
      Unrolled<i + 1, 6>([&](auto j) { a -= L_[j][i] * x[int{j}]; });
      x[i] = a * inv_diag_[i];
    });
    return x;
  }

  /// L(i, j), j <= i. After a successful Factor().
  double L(int i, int j) const noexcept { return L_[i][j]; }

 private:
  double L_[6][6];  // row-major, the lower triangle only
  // 1 / L(k, k): the divisions of the column updates and of both substitutions become products
  // (issue 13: each substitution is a chain of six steps, and a division's latency is ~3x a
  // product's; the factor and the solves differ from Eigen::LLT's in the last bits, which
  // tests/tick/test_tick.cc bounds).
  double inv_diag_[6];
  bool ok_ = false;
};

}  // namespace rapr::robot
