// The controller's joint-velocity estimate: backward difference of the encoder angles with a
// first-order low-pass. noexcept, no allocation.
#pragma once

#include <array>
#include <cmath>

namespace rapr::tick {

/// Backward-difference velocity with a first-order low-pass (cutoff_hz <= 0: no filter).
/// Discretised exactly for a constant sample period: y += a (x - y), a = 1 - exp(-2 pi fc T).
template <int N>
class VelocityEstimator {
 public:
  void Configure(double period_s, double cutoff_hz) noexcept {
    period_s_ = period_s;
    alpha_ = cutoff_hz > 0 ? 1.0 - std::exp(-2.0 * M_PI * cutoff_hz * period_s) : 1.0;
  }
  void Reset() noexcept {
    primed_ = false;
    v_.fill(0.0);
  }
  /// Feeds one sample; returns the filtered velocity estimate.
  const std::array<double, N>& Update(const std::array<double, N>& q) noexcept {
    if (!primed_) {
      prev_ = q;
      primed_ = true;
      v_.fill(0.0);
      return v_;
    }
    for (int k = 0; k < N; ++k) {
      double raw = (q[k] - prev_[k]) / period_s_;
      v_[k] += alpha_ * (raw - v_[k]);
      prev_[k] = q[k];
    }
    return v_;
  }
  const std::array<double, N>& value() const noexcept { return v_; }

 private:
  double period_s_ = 5e-4;
  double alpha_ = 1.0;
  bool primed_ = false;
  std::array<double, N> prev_{}, v_{};
};

}  // namespace rapr::tick
