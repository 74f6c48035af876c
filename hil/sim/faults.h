// Fault injection for a scenario's `faults:` list (fault_spec.h), in the in-process run and (see
// below) in the split processes. Each fault acts where the real one would:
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
//                              time
//   impulse                    a force on the handle (xfrc_applied, after the operator's)
//   nan                        the drive's encoder sample (NaN position and velocity), or the
//                              controller's target (its input)
//
// The split processes (hil/split) inject the same list, each side its share (SideOf): the plant
// (`rapr plant`) the drive-side and plant faults — drive_fault, drive_power_loss, torque_limit
// (the drives' 0x6072), encoder_*, nan into an encoder, sync_jitter (the drives' SYNC timing),
// payload, impulse — the controller (`rapr controller`) overrun and nan into the target, and the
// wire faults go through a bus::FaultTransport on each side's sending endpoint, so each frame
// crosses the injector once, in the process that sends it (SYNC, RPDOs, NMT, the master's
// heartbeat: the controller; TPDOs, EMCYs, the drives' heartbeats: the plant), with the bench time
// the in-process run gives it.
//
// Not on the tick path: construction and the Attach/Wrap calls. BeginTick and everything the tick
// calls: noexcept, no allocation.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include <mujoco/mujoco.h>

#include "drives/drive_bank.h"
#include "drives/encoder.h"
#include "drives/joint_io.h"
#include "hil/bus/fault_transport.h"
#include "hil/sim/scenario.h"
#include "plugin/mujoco/hil_plugin.h"

namespace rapr::drives {
class CanopenDriveSystem;
struct MasterConfig;
}  // namespace rapr::drives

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
  /// start and end; the drive events, the wire's time, the plant's mass and the impulse
  /// (= Advance(tick, m), then ApplyForces(d, op_force_N)).
  void BeginTick(uint64_t tick, mjModel* m, mjData* d, robot::Vector3d* op_force_N) noexcept;

  /// Which process of a split run injects a fault kind (see the file comment).
  enum class Side { kPlant, kController, kWire };
  static Side SideOf(FaultSpec::Kind kind) noexcept;

  // The split processes. The plant: AttachDrives, then per tick Advance(k + 1) before the encoders
  // sample at the end of tick k (the in-process tick k + 1 begins with that sample), ApplyForces
  // after the operator's wrench, JitterElapsed for its drives' Process, FilterSample on what the
  // encoders read. The controller: AttachMaster, Advance(k) when its tick k begins,
  // FilterFeedback / FilterTarget / FilterCommand around its tick. Either side's wire() is the
  // injector of its buses' FaultTransports (send side).

  /// The split plant's drives (drive events, encoder faults) and the wire rules for the master's
  /// node-ID. @throws std::length_error / std::invalid_argument from bus::FaultInjector::AddRule.
  void AttachDrives(drives::DriveBank* bank, uint8_t master_node_id,
                    const std::array<drives::JointEncoder, drives::kNumJoints>& encoders);
  /// The split controller: the wire rules for the master's nodes. @throws as AttachDrives.
  void AttachMaster(const drives::MasterConfig& master);
  /// The faults of tick `tick` start and end (drive events, the plant's mass when m is not null),
  /// the tick's state and the wire's time ((tick - 1) T).
  void Advance(uint64_t tick, mjModel* m) noexcept;
  /// The impulse of the present tick on the handle (xfrc_applied) and *op_force_N (may be null).
  void ApplyForces(mjData* d, robot::Vector3d* op_force_N) noexcept;
  /// The encoder faults of the present tick on the joint state the drives' encoders sample.
  void FilterSample(const drives::PlantJointState& in, drives::PlantJointState* out) noexcept;
  /// The time the drives get for this cycle under SYNC jitter (elapsed_us without it).
  uint32_t JitterElapsed(uint32_t elapsed_us) noexcept;
  /// Overrun: the command that reaches the drives (the last one before the overrun).
  void FilterCommand(drives::JointCommand* command) noexcept;
  /// Overrun: the feedback the controller computes on (stale); returns `fresh` or false.
  bool FilterFeedback(drives::JointFeedback* feedback, bool fresh) noexcept;
  /// NaN target: the controller's target after the target source sampled it.
  void FilterTarget(control::Target* target) const noexcept;
  /// The held command / feedback, frozen encoders and jitter state back to the start (the drive
  /// system's Reset).
  void ResetCycleState() noexcept;
  /// True when the scenario lists a fault that side injects.
  bool Has(Side side) const noexcept;
  bus::FaultInjector& wire() noexcept { return wire_; }
  drives::DriveBank* drive_bank() const noexcept { return bank_; }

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
  void AddWireRules(uint8_t master_node_id, const std::array<uint8_t, drives::kNumJoints>& nodes);

  const Scenario& sc_;
  int platform_body_, handle_body_;
  uint64_t first_tick_ = 0;
  drives::CanopenDriveSystem* canopen_ = nullptr;
  drives::DriveBank* bank_ = nullptr;
  uint64_t tick_ = 0;
  std::array<double, drives::kNumJoints> res_rad_{};  // encoder resolution (counts -> rad)
  // Cycle state: overrun (held command and feedback), frozen encoders, SYNC jitter.
  drives::JointCommand held_cmd_;
  drives::JointFeedback held_fb_;
  std::array<bool, drives::kNumJoints> frozen_{};
  std::array<double, drives::kNumJoints> frozen_q_{}, last_q_{};
  double last_jitter_us_ = 0;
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
