// Motor encoders as the controller sees them: 20-bit absolute multi-turn encoders on the motor side
// of the belt, and the velocity estimate by differentiation with a first-order low-pass filter.
// noexcept, no allocation.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

namespace rapr::plugin {

/// Counts <-> joint angle for one joint: motor angle = belt_ratio * joint angle.
struct EncoderModel {
  int64_t counts_per_motor_turn = int64_t{1} << 20;  ///< SGMCS: 20 bit
  double belt_ratio = 72.0 / 34.0;                   ///< motor turns per joint turn

  double counts_per_joint_rad() const noexcept {
    return static_cast<double>(counts_per_motor_turn) * belt_ratio / (2.0 * M_PI);
  }
  /// What the encoder reads at a joint angle (rounded to the nearest count).
  int64_t Sample(double joint_angle_rad) const noexcept {
    return static_cast<int64_t>(std::llround(joint_angle_rad * counts_per_joint_rad()));
  }
  double ToJointAngle(int64_t counts) const noexcept {
    return static_cast<double>(counts) / counts_per_joint_rad();
  }
  /// One count, in joint radians.
  double resolution_rad() const noexcept { return 1.0 / counts_per_joint_rad(); }
};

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

}  // namespace rapr::plugin
