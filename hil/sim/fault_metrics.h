// The metrics of a fault run (the `fault_*` names of KnownMetrics()), measured tick by tick from
// the session's rows and the drives' own states, from the first injected fault on:
//
//   fault_detected / fault_detect_cycles   the bench reacted: the master left Operational, a drive
//                                          faulted or left Operation enabled, or the controller
//                                          side stopped (tick::kFlagSideStopped); cycles from the
//                                          fault's first tick (0: in that tick), -1 when never
//   fault_safe / fault_safe_cycles         the safe state: every drive out of Operation enabled
//                                          (quick stop active, switch-on disabled, fault, ...) or
//                                          without supply; with the ideal drive, every applied
//                                          torque zero; OR the specified degraded mode: the
//                                          controller side holds the pose (kFlagDegradedHold,
//                                          not stopped), every drive it dropped is out of
//                                          Operation enabled or without supply and applies no
//                                          torque, the master stays Operational; -1 when never
//   fault_degraded                         1 when the run ended in that degraded hold
//   fault_degraded_cycles                  cycles to the degraded hold (-1 when never)
//   fault_dropped_actuators / _sensors     how many actuators / encoders the controller dropped
//   fault_encoder_named_joint              the joint the encoder monitor named (-1: none)
//   fault_parity_peak_ratio                the monitor's largest residual / threshold (< 1: it
//                                          never tripped; its margin on a clean run)
//   fault_peak_torque_ratio                max_k |applied tau_k| / controller limit_k after the
//                                          fault (<= 1: the remaining motors within the limits)
//   fault_zero_torque_cycles               every drive's applied torque below 1 mN·m (joint side)
//   fault_travel_m, fault_peak_speed_mps   platform (MuJoCo) after the fault: the largest distance
//                                          from where it was at the fault, the largest speed
//   fault_travel_100ms_m                   the same within the first 100 ms after the fault (the
//                                          reaction's own motion, before a torque-free robot sinks)
//   fault_master_safe_stop                 1 when the master was in kSafeStop at some tick
//   fault_drives_faulted                   how many drives were in Fault at some tick
//   fault_peak_torque_after_Nm             the largest applied joint torque after the fault
// OnTick: noexcept, no allocation.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>

#include "hil/sim/session.h"

namespace rapr::drives {
class DriveBank;
class Master;
}  // namespace rapr::drives
namespace rapr::tick {
class ControllerSide;
}  // namespace rapr::tick

namespace rapr::sim {

class FaultInjection;

/// The controller side's degraded-mode figures (fault_degraded, fault_degraded_cycles,
/// fault_dropped_actuators / _sensors, fault_encoder_named_joint, fault_parity_peak_ratio), kept
/// by FaultMetrics and by the split controller's recorder (hil/split/split_faults.h).
struct DegradedFigures {
  int64_t first_cycles = -1;  ///< cycles from the fault to the first degraded tick, -1: never
  bool at_end = false;        ///< the last recorded tick was degraded
  uint32_t dropped_actuators = 0, dropped_sensors = 0;  ///< masks, bit k = joint k
  int named_joint = -1;
  double parity_peak_ratio = 0;
  /// Tick `dt` cycles after the fault; `degraded`: the tick is in the specified degraded mode;
  /// `cs` the controller side after it (null: not known). noexcept, no allocation.
  void Update(bool degraded, int64_t dt, const tick::ControllerSide* cs) noexcept;
};

/// What reacted first on the controller's side, into out[n] (noexcept, no allocation), in this
/// order: the master isolating a drive while Operational ("master degraded: ..."), the controller
/// side's degraded hold (the joint the encoder monitor named, or the actuators dropped), the
/// master out of Operational ("master <state>: <reason>"), the controller side stopped
/// (`side_stopped`: why, from `controller_flags`). `master` or `cs` may be null (not known).
/// @return false (out untouched) when none of these reacted.
bool FormatControllerReaction(char* out, size_t n, const drives::Master* master,
                              const tick::ControllerSide* cs, bool side_stopped,
                              uint32_t controller_flags) noexcept;

/// "drive K: no supply" or "drive K: <CiA 402 state>, 0x603F = 0x...." into out[n].
void FormatDriveReaction(char* out, size_t n, const drives::DriveBank& bank, int k) noexcept;

class FaultMetrics final : public SessionObserver {
 public:
  /// `faults`: the run's injection (drive states; the first fault's tick).
  explicit FaultMetrics(const FaultInjection& faults);
  void OnTick(Session& session, const TickRow& row) noexcept override;
  std::map<std::string, double> Finish() const;
  /// What reacted first ("" when nothing did): the master's safe-stop reason, the controller
  /// side's stop, or a drive leaving Operation enabled.
  const char* reaction() const noexcept { return reaction_; }

 private:
  const FaultInjection& inj_;
  bool started_ = false;
  int64_t ticks_100ms_ = 200;
  robot::Vector3d p0_ = robot::Vector3d::Zero();
  int64_t detect_ = -1, safe_ = -1, zero_ = -1;
  double travel_ = 0, travel_100ms_ = 0, speed_ = 0, peak_tau_ = 0;
  bool safe_stop_ = false;
  DegradedFigures degraded_;
  double peak_tau_ratio_ = 0;
  uint32_t faulted_mask_ = 0;
  char reaction_[320] = "";
};

}  // namespace rapr::sim
