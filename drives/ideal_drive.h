// The ideal drive: the joint-side torque the controller asked for, clamped at the joint peak
// torque, applied after a fixed number of cycles of latency (default 1, as the real robot's SYNC
// cycle), with the encoders of drives/encoder.h (the SGD7S's quantiser, the same as the emulated
// CANopen drives'). The emulated CANopen drives (canopen_drive_system.h) replace it behind the same
// DriveSystem interface. Every figure comes from the robot file (plugin/tick/drive_config.h builds
// the configuration): no robot defaults here.
// Bench imperfections for robustness sweeps (defaults = the ideal drive): a longer latency (up to
// kMaxLatencyCycles), a torque-constant error per joint (applied = scale * clamp(demand); the drive
// reports clamp(demand), what it believes it applies) and Gaussian encoder noise in counts
// (deterministic for a seed).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>

#include "drives/encoder.h"
#include "drives/joint_io.h"

namespace rapr::drives {

class IdealDriveSystem final : public DriveSystem {
 public:
  struct Config {
    double peak_torque_Nm = 0;  ///< joint side (robot file actuation.joint_peak_torque_Nm), > 0
    std::array<JointEncoder, kNumJoints> encoders;  ///< belt ratio and zero offsets (robot file)
    int latency_cycles = 1;                         ///< 0..kMaxLatencyCycles
    /// Actual / nominal torque constant per joint (1 = exact); applied = scale * clamp(demand).
    std::array<double, kNumJoints> torque_constant_scale{1, 1, 1, 1, 1, 1, 1, 1, 1};
    double encoder_noise_counts = 0;  ///< standard deviation of the added count noise, >= 0
    uint64_t noise_seed = 1;
  };
  static constexpr int kMaxLatencyCycles = 40;
  /// @throws std::invalid_argument on a non-positive peak torque or belt ratio, a latency outside
  ///         0..kMaxLatencyCycles, a non-positive or non-finite torque-constant scale or a
  ///         negative or non-finite encoder noise.
  explicit IdealDriveSystem(const Config& config) : config_(config), rng_(config.noise_seed) {
    if (!(config.peak_torque_Nm > 0))
      throw std::invalid_argument("IdealDriveSystem: peak_torque_Nm must be > 0");
    for (const JointEncoder& e : config.encoders)
      if (!(e.belt_ratio > 0)) throw std::invalid_argument("IdealDriveSystem: belt_ratio <= 0");
    if (config.latency_cycles < 0 || config.latency_cycles > kMaxLatencyCycles)
      throw std::invalid_argument("IdealDriveSystem: latency_cycles must be 0.." +
                                  std::to_string(kMaxLatencyCycles));
    for (double s : config.torque_constant_scale)
      if (!(s > 0) || !std::isfinite(s))
        throw std::invalid_argument("IdealDriveSystem: torque_constant_scale must be > 0");
    if (!(config.encoder_noise_counts >= 0) || !std::isfinite(config.encoder_noise_counts))
      throw std::invalid_argument("IdealDriveSystem: encoder_noise_counts must be >= 0");
  }

  void WriteCommand(const JointCommand& command) noexcept override {
    pending_ = command;
    has_pending_ = true;
  }
  // The command applied in cycle c is the latest one written by cycle c - latency_cycles (a ring
  // of the latched command per cycle; latency 1 = apply, then latch, as before).
  void ProcessCycle(uint32_t /*elapsed_us*/, PlantJointTorque* applied) noexcept override {
    if (has_pending_) Latch();
    history_[head_] = active_;
    const JointCommand& c = history_[(head_ + kRing - config_.latency_cycles) % kRing];
    head_ = (head_ + 1) % kRing;
    for (int k = 0; k < kNumJoints; ++k) {
      double t = c.enable ? c.torque_Nm[k] : 0.0;
      t = std::max(-config_.peak_torque_Nm, std::min(config_.peak_torque_Nm, t));
      last_applied_.torque_Nm[k] = t;
      applied->torque_Nm[k] = config_.torque_constant_scale[k] * t;
    }
  }
  void SampleFeedback(const PlantJointState& state) noexcept override {
    ++cycle_;
    for (int k = 0; k < kNumJoints; ++k) {
      feedback_.motor_position_counts[k] = config_.encoders[k].Counts(state.position_rad[k]);
      if (config_.encoder_noise_counts > 0)
        feedback_.motor_position_counts[k] +=
            static_cast<int64_t>(std::lround(config_.encoder_noise_counts * normal_(rng_)));
      feedback_.torque_actual_Nm[k] = last_applied_.torque_Nm[k];
      feedback_.statusword[k] = 0x0237;  // CiA 402 operation enabled, remote, voltage enabled
    }
    feedback_.fault_mask = 0;
    feedback_.all_fresh = true;
    feedback_.cycle = cycle_;
    fresh_ = true;
  }
  bool ReadFeedback(JointFeedback* feedback) noexcept override {
    *feedback = feedback_;
    bool was_fresh = fresh_;
    fresh_ = false;
    return was_fresh;
  }
  void Reset() noexcept override {
    pending_ = active_ = JointCommand{};
    active_.enable = false;
    history_.fill(active_);
    head_ = 0;
    rng_.seed(config_.noise_seed);
    normal_.reset();
    has_pending_ = fresh_ = false;
    last_applied_ = {};
    feedback_ = {};
    cycle_ = 0;
  }

 private:
  void Latch() noexcept {
    active_ = pending_;
    has_pending_ = false;
  }
  static constexpr int kRing = kMaxLatencyCycles + 1;
  Config config_;
  JointCommand pending_{}, active_{};
  std::array<JointCommand, kRing> history_{};
  int head_ = 0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  bool has_pending_ = false, fresh_ = false;
  PlantJointTorque last_applied_{};
  JointFeedback feedback_{};
  uint64_t cycle_ = 0;
};

}  // namespace rapr::drives
