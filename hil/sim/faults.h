// Fault injection for a scenario's `faults:` list (fault_spec.h), in the in-process run. Each
// fault acts where the real one would:
//
//   fault                      where (never a special case in the controller)
//   drive_fault                the drive's OD 0x2F00 (what an SDO download of it does): the drive's
//                              own fault path (Fault reaction active, EMCY, statusword bit 3)
//   drive_power_loss           drives::DriveBank::SetPowered: no frames, no torque; back = boot-up
//   encoder_*                  the joint state the drive's encoder samples (its quantiser, 0x6064,
//                              0x606C and its overspeed check see it); the plant is untouched
//   frame_loss / corruption,   hil/bus/fault_transport.h's FaultInjector where each receiver takes
//   bus_off, sync_loss,        the frame off the bus (CanopenDriveSystem::SetWireTap), bus = the
//   heartbeat_loss             leg of the drive sending or receiving it
//   sync_jitter                the time the drives get between SYNCs (their SYNC monitor, torque
//                              loop and timers): t_k = k T + e_k, e_k uniform in +-jitter
//   overrun                    the controller's result does not reach the drives for `ticks`
//                              ticks (the master repeats the last RPDOs) and the controller's
//                              feedback is stale meanwhile
//   torque_limit               the drives' 0x6072 (what an SDO write of it does)
//   payload                    MuJoCo body_mass of the platform (and the subtree masses) at run
//   time impulse                    a force on the handle (xfrc_applied, after the operator's) nan
//   the drive's encoder sample (NaN position and velocity), or the
//                              controller's target (its input)
//
// Not on the tick path: construction. BeginTick and everything the tick calls: noexcept, no
// allocation.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include <mujoco/mujoco.h>

#include "drives/encoder.h"
#include "drives/joint_io.h"
#include "hil/bus/fault_transport.h"
#include "hil/sim/scenario.h"
#include "plugin/mujoco/hil_plugin.h"

namespace rapr::drives {
class CanopenDriveSystem;
}

namespace rapr::sim {

class FaultInjection {
 public:
  /// `platform_body` / `handle_body`: MuJoCo body ids (payload, impulse; -1: absent).
  FaultInjection(const Scenario& scenario, int platform_body, int handle_body);
  ~FaultInjection();
  FaultInjection(const FaultInjection&) = delete;
  FaultInjection& operator=(const FaultInjection&) = delete;

  /// Wraps the plant's drive system (the plugin's); `canopen`: the CANopen drives inside it
  /// (null for the ideal drive); `encoders`: the plant's encoders (their resolution scales the
  /// encoder faults' counts). Installs the wire tap on the CANopen drives.
  /// @throws std::length_error / std::invalid_argument from bus::FaultInjector::AddRule.
  std::unique_ptr<drives::DriveSystem> Wrap(
      std::unique_ptr<drives::DriveSystem> inner, drives::CanopenDriveSystem* canopen,
      const std::array<drives::JointEncoder, drives::kNumJoints>& encoders);
  /// The controller's target source through the injection (NaN targets).
  plugin::TargetSource* WrapTarget(plugin::TargetSource* inner) noexcept;

  /// Tick `tick` (the row's tick, 1-based) begins, after the operator's wrench is set: faults
  /// start and end; the drive events, the wire's time, the plant's mass and the impulse.
  void BeginTick(uint64_t tick, mjModel* m, mjData* d, robot::Vector3d* op_force_N) noexcept;

  /// The first tick any fault acts on.
  uint64_t first_fault_tick() const noexcept { return first_tick_; }
  const Scenario& scenario() const noexcept { return sc_; }
  drives::CanopenDriveSystem* canopen() const noexcept { return canopen_; }
  const bus::FaultInjector& wire() const noexcept { return wire_; }

  // What the drive-system decorator consults (state of the present tick).
  struct JointFaults {
    bool freeze = false, nan = false;
    double offset_counts = 0, sigma_counts = 0;
  };
  struct TickState {
    std::array<JointFaults, drives::kNumJoints> joint{};
    bool overrun = false, nan_target = false;
    double jitter_us = 0;
  };
  const TickState& state() const noexcept { return st_; }
  double Gaussian() noexcept { return gauss_(rng_); }
  double Uniform() noexcept { return uni_(rng_); }

 private:
  static bool Tap(void* ctx, int port, canopen::Frame* f) noexcept;
  void Start(const FaultSpec& f, mjModel* m) noexcept;
  void End(const FaultSpec& f, mjModel* m) noexcept;
  void WriteDriveOd(int joint, uint16_t index, uint16_t value) noexcept;

  const Scenario& sc_;
  int platform_body_, handle_body_;
  uint64_t first_tick_ = 0;
  drives::CanopenDriveSystem* canopen_ = nullptr;
  std::array<int8_t, 128> leg_of_node_{};
  bus::FaultInjector wire_;
  TickState st_;
  std::array<uint16_t, drives::kNumJoints> torque_limit_before_{};
  std::mt19937_64 rng_;
  std::normal_distribution<double> gauss_{0.0, 1.0};
  std::uniform_real_distribution<double> uni_{-1.0, 1.0};
  class TargetWrap;
  std::unique_ptr<TargetWrap> target_;
};

}  // namespace rapr::sim
