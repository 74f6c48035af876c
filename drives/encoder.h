// The one encoder quantiser of the bench: the SGMCS direct-drive motor's absolute multi-turn
// encoder as the SGD7S reports it in 0x6064 (position actual value), used by the emulated CANopen
// drives and by the ideal drive alike, and its inverse on the controller side.
//
// The encoder sits on the motor side of the belt. With the joint's encoder zero offset q0 (the
// joint angle at which the encoder reads count 0; robot file `encoder_zero_offset_rad`):
//   motor angle   θ = belt_ratio · (q − q0)                        [rad]
//   counts        c = floor(θ · 2^bits / 2π)                       (the SGD7S floors, multi-turn)
//   joint angle   q̂ = c / (2^bits · belt_ratio / 2π) + q0          (controller side)
// so q̂ ∈ (q − 1 count, q]: the reading is at most one count (2π / (2^bits · belt_ratio) rad of
// joint, 2.83 µrad for 20 bits and 72/34) below the true angle. noexcept, no allocation.
#pragma once

#include <cmath>
#include <cstdint>

namespace rapr::drives {

/// The SGMCS's absolute encoder: 2^20 counts per motor turn. The one definition: the emulated
/// drives' MotorConfig, the ideal drive and the controller side all start from it.
inline constexpr int kSgmcsEncoderBitsPerTurn = 20;

/// 2^n as a double: std::ldexp(1.0, n) without the libm call (issue 13: JointAngle and
/// counts_per_joint_rad run for every joint every tick). For 0 <= n <= 62 the integer 2^n converts
/// to the double 2^n exactly, which is ldexp's exact result; other n go to ldexp.
inline double Pow2(int n) noexcept {
  if (n >= 0 && n <= 62) return static_cast<double>(int64_t{1} << n);
  return std::ldexp(1.0, n);
}

/// Counts of one motor encoder (motor side).
struct EncoderQuantiser {
  int bits_per_turn = kSgmcsEncoderBitsPerTurn;

  double counts_per_motor_rad() const noexcept {
    return Pow2(bits_per_turn) / (2 * M_PI);
  }
  /// Counts at a motor angle (floor; 0 for a NaN or an angle beyond the int64 range).
  int64_t Counts(double motor_angle_rad) const noexcept {
    const double c = std::floor(motor_angle_rad * counts_per_motor_rad());
    if (!(c > -9.0e18 && c < 9.0e18)) return 0;
    return static_cast<int64_t>(c);
  }
};

/// One joint's encoder seen from the joint: the quantiser, the belt and the zero offset.
struct JointEncoder {
  EncoderQuantiser quantiser;
  double belt_ratio = 0;       ///< motor turns per joint turn (robot file); must be > 0
  double zero_offset_rad = 0;  ///< q0: joint angle at count 0 (robot file)

  /// Motor angle of a joint angle, rad.
  double MotorAngle(double joint_angle_rad) const noexcept {
    return (joint_angle_rad - zero_offset_rad) * belt_ratio;
  }
  /// What the encoder reads at a joint angle.
  int64_t Counts(double joint_angle_rad) const noexcept {
    return quantiser.Counts(MotorAngle(joint_angle_rad));
  }
  double counts_per_joint_rad() const noexcept {
    return Pow2(quantiser.bits_per_turn) * belt_ratio / (2.0 * M_PI);
  }
  /// The controller's joint angle of a reading.
  double JointAngle(int64_t counts) const noexcept {
    return static_cast<double>(counts) / counts_per_joint_rad() + zero_offset_rad;
  }
  /// One count, in joint radians.
  double resolution_rad() const noexcept { return 1.0 / counts_per_joint_rad(); }
};

}  // namespace rapr::drives
