// SGMCS-05B-class motor and SGD7S-class amplifier, motor side of the belt: first-order torque lag,
// torque limit, I²t overload, overspeed and encoder quantisation. The rotor inertia is NOT
// integrated here (MuJoCo's armature holds it): the plant supplies position and velocity, the model
// returns torque.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "drives/encoder.h"

namespace rapr::drives {

/// Motor + amplifier parameters (defaults: SGMCS-05B catalogue values, SGD7S-like loops).
struct MotorConfig {
  double rated_torque_Nm = 5.0;            ///< 0x6076 (mN·m on the bus)
  double peak_torque_Nm = 15.0;            ///< instantaneous maximum
  double max_speed_rpm = 500.0;            ///< catalogue maximum speed
  double overspeed_rpm = 550.0;            ///< overspeed fault threshold (A.510-like)
  double rotor_inertia_kgm2 = 51e-4;       ///< informational (already in MuJoCo's armature)
  double torque_time_constant_s = 250e-6;  ///< first-order torque-loop lag
  int encoder_bits_per_turn = kSgmcsEncoderBitsPerTurn;  ///< drives/encoder.h, multi-turn
  /// I²t overload: thermal state x' = ((τ/τ_rated)² − x)/T; fault when x > ratio².
  /// With T = 35 s, ratio = 1.15: 350 % trips after ~4.0 s, 300 % (peak) after ~5.6 s.
  double overload_time_constant_s = 35.0;
  double overload_continuous_ratio = 1.15;
  double overload_reset_fraction = 0.9;  ///< fault reset allowed when x < fraction * ratio²
  // Drive loops of CSV/CSP (motor side).
  double velocity_kp_Nm_per_rad_s = 3.0;
  double velocity_ki_Nm_per_rad = 150.0;
  double position_kp_per_s = 60.0;
  double standstill_rad_per_s = 0.2;  ///< quick stop is complete below this speed
};

/// Result of one amplifier step.
struct MotorStep {
  double torque_avg_Nm = 0;  ///< mean torque over the step (what the plant gets)
  double torque_end_Nm = 0;  ///< torque at the end of the step (0x6077)
  bool limited = false;      ///< demand exceeded the limit (statusword bit 11)
};

class MotorModel {
 public:
  explicit MotorModel(const MotorConfig& c) noexcept
      : cfg_(c),
        counts_per_rad_(EncoderQuantiser{c.encoder_bits_per_turn}.counts_per_motor_rad()),
        overspeed_rad_per_s_(c.overspeed_rpm * 2 * M_PI / 60) {}
  const MotorConfig& config() const noexcept { return cfg_; }

  /// Advances the torque loop by dt with `demand_Nm`, limited to ±min(limit_Nm, peak). `power`
  /// false: amplifier off, torque 0 at once.
  /// Inline (issue 13: called for every drive every cycle).
  MotorStep Step(double demand_Nm, double limit_Nm, bool power, double dt_s) noexcept {
    MotorStep s;
    if (!std::isfinite(demand_Nm)) demand_Nm = 0;
    const double lim = std::min(std::max(limit_Nm, 0.0), cfg_.peak_torque_Nm);
    if (demand_Nm > lim) {
      demand_Nm = lim;
      s.limited = true;
    } else if (demand_Nm < -lim) {
      demand_Nm = -lim;
      s.limited = true;
    }
    const double t0 = torque_;
    if (dt_s > 0 && dt_s != dt_) UpdateDecay(dt_s);
    if (!power) {
      torque_ = 0;
      s.torque_avg_Nm = 0;
    } else if (dt_s > 0) {
      const double tc = std::max(cfg_.torque_time_constant_s, 1e-9);
      const double e = torque_decay_;  // exp(-dt/τ)
      torque_ = demand_Nm + (t0 - demand_Nm) * e;
      s.torque_avg_Nm = demand_Nm + (t0 - demand_Nm) * tc / dt_s * (1 - e);
    } else {
      s.torque_avg_Nm = t0;
    }
    s.torque_end_Nm = torque_;
    if (dt_s > 0) {
      const double i = s.torque_avg_Nm / cfg_.rated_torque_Nm;
      const double a = thermal_decay_;  // exp(-dt/T)
      thermal_ = i * i + (thermal_ - i * i) * a;
    }
    return s;
  }
  /// Thermal state relative to rated² (1.0 = continuous rated torque).
  double thermal() const noexcept { return thermal_; }
  bool overloaded() const noexcept {
    const double r = cfg_.overload_continuous_ratio;
    return thermal_ > r * r;
  }
  bool overload_cleared() const noexcept;
  bool overspeed(double motor_velocity_rad_per_s) const noexcept {
    // NaN counts as overspeed.
    return !(std::fabs(motor_velocity_rad_per_s) <= overspeed_rad_per_s_);
  }
  /// Encoder counts of a motor angle (drives/encoder.h's EncoderQuantiser: floor, multi-turn).
  int64_t Counts(double motor_angle_rad) const noexcept {
    // EncoderQuantiser::Counts with its counts per radian computed once (the same double), and
    // floor in integers (issue 13: ~20 instructions of std::floor's inline expansion). x and
    // floor(x) pass the range test alike (beyond 2^52 every double is an integer, x = floor(x));
    // inside it the truncation is exact and one below it for a negative non-integer, which is
    // floor (tests/drives/test_fast_math.cc compares with EncoderQuantiser::Counts).
    const double x = motor_angle_rad * counts_per_rad_;
    if (!(x > -9.0e18 && x < 9.0e18)) return 0;
    const int64_t t = static_cast<int64_t>(x);
    return static_cast<double>(t) > x ? t - 1 : t;
  }
  double counts_per_rad() const noexcept { return counts_per_rad_; }
  void Reset() noexcept {
    torque_ = 0;
    thermal_ = 0;
  }
  /// Amplifier off (torque 0); the thermal state is physical and stays.
  void ResetTorque() noexcept { torque_ = 0; }
  double torque_Nm() const noexcept { return torque_; }

 private:
  void UpdateDecay(double dt_s) noexcept;
  MotorConfig cfg_;
  double counts_per_rad_;
  /// cfg_.overspeed_rpm * 2 * M_PI / 60, the threshold as overspeed() computed it every call
  /// (issue 13: twice per cycle; the same operations, the same double).
  double overspeed_rad_per_s_;
  double torque_ = 0;
  double thermal_ = 0;
  // The step's decay factors exp(-dt/τ) and exp(-dt/T) for the last dt (the bus period: computed
  // once, not per cycle). dt_ < 0: none yet.
  double dt_ = -1, torque_decay_ = 0, thermal_decay_ = 0;
};

}  // namespace rapr::drives
