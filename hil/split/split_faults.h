// The fault metrics of a split run (hil/sim/fault_metrics.h's `fault_*` names, the same
// definitions), measured where the split run has the quantities: the plant process the drives'
// states, the applied torque and the platform's motion; the controller process the master's state
// and the controller side's stop. Each side writes its half next to its log
// (fault_metrics_plant.json, fault_metrics_controller.json); MergeSplitFaultMetrics joins them:
//
//   fault_detect_cycles      the earlier of the two sides' first reactions (a drive out of
//                            Operation enabled / unpowered; the master out of Operational or the
//                            controller side stopped), cycles from the first fault's tick
//   fault_safe_cycles, fault_zero_torque_cycles, fault_travel_m, fault_travel_100ms_m,
//   fault_peak_speed_mps, fault_drives_faulted, fault_peak_torque_after_Nm: the plant's
//   fault_master_safe_stop:  the controller's
//   the specified degraded mode (the controller holds the pose with a drive isolated or an
//   encoder dropped; FaultMetrics): the controller's (fault_degraded, fault_degraded_cycles,
//   fault_dropped_actuators / _sensors, fault_encoder_named_joint, fault_parity_peak_ratio), and
//   fault_safe_cycles is the earlier of the plant's all-drives-safe and the controller's degraded
//   hold. In-process the degraded hold also requires the dropped drives' applied torque ~0 and
//   their drives out of Operation enabled (plant quantities): the split controller sees the
//   master's command of an isolated node, which is 0, and the tests compare the two.
//
// Both sides record a tick's state after the tick (as FaultMetrics does after the in-process
// tick): the plant before the next tick's fault events run (faults.h's Advance). Record():
// noexcept, no allocation.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "drives/drive_bank.h"
#include "drives/master/master.h"
#include "hil/sim/fault_metrics.h"
#include "hil/sim/log_schema.h"
#include "plugin/tick/controller_side.h"

namespace rapr::bus {
class FaultInjector;
}  // namespace rapr::bus
namespace rapr::sim {
class FaultInjection;
class PlantHalf;
struct Scenario;
}  // namespace rapr::sim

namespace rapr::split {

/// The plant's half.
class PlantFaultRecorder {
 public:
  /// `first_fault_tick`: FaultInjection::first_fault_tick(); `period_us` the scenario's.
  PlantFaultRecorder(uint64_t first_fault_tick, uint32_t period_us);
  /// Tick row->tick is done (its plant columns and tau_applied filled); `bank` as after it.
  void Record(const sim::TickRow& row, const drives::DriveBank& bank) noexcept;
  /// Writes `path` (JSON). @return "" or the error.
  std::string Write(const std::string& path) const;

 private:
  uint64_t t0_;
  int64_t ticks_100ms_;
  bool started_ = false;
  robot::Vector3d p0_ = robot::Vector3d::Zero();
  int64_t detect_ = -1, safe_ = -1, zero_ = -1;
  double travel_ = 0, travel_100ms_ = 0, speed_ = 0, peak_tau_ = 0;
  uint32_t faulted_mask_ = 0;
  char reaction_[160] = "";
};

/// The controller's half.
class ControllerFaultRecorder {
 public:
  explicit ControllerFaultRecorder(uint64_t first_fault_tick);
  /// Tick row->tick is done (controller_flags, master_state filled); `master` and the controller
  /// side `cs` (null: not known) as after it.
  void Record(const sim::TickRow& row, const drives::Master& master,
              const tick::ControllerSide* cs = nullptr) noexcept;
  std::string Write(const std::string& path) const;

 private:
  uint64_t t0_;
  int64_t detect_ = -1;
  bool safe_stop_ = false;
  sim::DegradedFigures degraded_;
  char reaction_[320] = "";
};

/// The plant process's fault injection (`rapr plant`, lockstep or for an external master): for a
/// scenario that lists faults, *faults = the injection attached to `bank` (the plant robot file's
/// encoders, the master's heartbeat from `master_node_id`) and *recorder = its PlantFaultRecorder;
/// both stay null when the scenario lists none. @throws what FaultInjection throws.
void MakePlantFaults(const sim::Scenario& sc, const sim::PlantHalf& plant, drives::DriveBank* bank,
                     uint8_t master_node_id, std::unique_ptr<sim::FaultInjection>* faults,
                     std::unique_ptr<PlantFaultRecorder>* recorder);

/// The wire faults for a transport decorator: `faults`' FaultInjector when it has wire faults,
/// else null (no decorator).
bus::FaultInjector* WireFaults(sim::FaultInjection* faults) noexcept;

inline constexpr const char* kPlantFaultFile = "fault_metrics_plant.json";
inline constexpr const char* kControllerFaultFile = "fault_metrics_controller.json";

/// Joins the two halves in `dir` into the `fault_*` metrics; *reaction: what reacted first (as
/// FaultMetrics::reaction(), "" when nothing did). @return "" or the error (a file missing or
/// malformed, naming it). Never throws.
std::string MergeSplitFaultMetrics(const std::string& dir, std::map<std::string, double>* metrics,
                                   std::string* reaction);

}  // namespace rapr::split
