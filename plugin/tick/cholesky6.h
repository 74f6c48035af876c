// A fixed-size Cholesky factorisation A = L L^T of a symmetric positive definite 6x6 matrix and its
// solves, for the encoder consistency monitor's normal equations (encoder_parity.h).
// Eigen::LLT<Matrix6d> runs its generic unblocked code on dynamic-size blocks (a general
// matrix-vector product per column) and computes the matrix's l1 norm for rcond(), which the
// monitor never asks for. This is the same algorithm (column by column, the same pivot test, a
// division by the pivot) with every size known at compile time. Tested against Eigen::LLT in
// tests/tick/test_tick.cc. Header-only, noexcept, no allocation.
#pragma once

#include <cmath>

#include "plugin/robot/types.h"

namespace rapr::tick {

class Cholesky6 {
 public:
  /// Factors A = L L^T from the lower triangle of `A` (the strictly upper triangle is not read).
  /// Returns false when a pivot is not positive (Eigen::LLT's NumericalIssue: A is not positive
  /// definite, up to rounding); the factor is then unusable. As Eigen::LLT, a NaN pivot is not
  /// detected (it propagates into the solves).
  bool Factor(const robot::Matrix6d& A) noexcept {
    for (int k = 0; k < 6; ++k) {
      double d = A(k, k);
      if (k > 0) {
        double s = L_[k][0] * L_[k][0];
        for (int j = 1; j < k; ++j) s += L_[k][j] * L_[k][j];
        d -= s;
      }
      if (d <= 0) return false;
      d = std::sqrt(d);
      L_[k][k] = d;
      for (int i = k + 1; i < 6; ++i) {
        double a = A(i, k);
        for (int j = 0; j < k; ++j) a -= L_[i][j] * L_[k][j];
        L_[i][k] = a / d;
      }
    }
    return true;
  }

  /// x = A^-1 b = L^-T L^-1 b (forward, then back substitution). After a successful Factor().
  robot::Vector6d Solve(const robot::Vector6d& b) const noexcept {
    double y[6];
    for (int i = 0; i < 6; ++i) {
      double a = b[i];
      for (int j = 0; j < i; ++j) a -= L_[i][j] * y[j];
      y[i] = a / L_[i][i];
    }
    robot::Vector6d x;
    for (int i = 5; i >= 0; --i) {
      double a = y[i];
      for (int j = i + 1; j < 6; ++j) a -= L_[j][i] * x[j];
      x[i] = a / L_[i][i];
    }
    return x;
  }

  /// L(i, j), j <= i. After a successful Factor().
  double L(int i, int j) const noexcept { return L_[i][j]; }

 private:
  double L_[6][6];  // row-major, the lower triangle only
};

}  // namespace rapr::tick
