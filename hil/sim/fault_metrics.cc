#include "hil/sim/fault_metrics.h"

#include <bitset>
#include <cmath>
#include <cstdio>

#include "drives/canopen_drive_system.h"
#include "hil/sim/controller_half.h"
#include "hil/sim/faults.h"
#include "plugin/tick/controller_side.h"

namespace rapr::sim {

void DegradedFigures::Update(bool degraded, int64_t dt, const tick::ControllerSide* cs) noexcept {
  if (degraded && first_cycles < 0) first_cycles = dt;
  at_end = degraded;
  if (!cs) return;
  dropped_actuators = cs->dropped_actuators();
  dropped_sensors = cs->dropped_sensors();
  named_joint = cs->inconsistent_joint();
  parity_peak_ratio = cs->parity_peak_ratio();
}

bool FormatControllerReaction(char* out, size_t n, const drives::Master* master,
                              const tick::ControllerSide* cs, bool side_stopped,
                              uint32_t controller_flags) noexcept {
  const bool operational = master && master->state() == drives::MasterState::kOperational;
  if (operational && master->isolated_mask() != 0)
    std::snprintf(out, n, "master degraded: %s", master->error());
  else if (cs && cs->degraded() && !side_stopped && cs->inconsistent_joint() >= 0)
    std::snprintf(out, n, "degraded: encoder monitor names joint %d, dropped; pose held",
                  cs->inconsistent_joint());
  else if (cs && cs->degraded() && !side_stopped)
    std::snprintf(out, n, "degraded: actuators 0x%03X dropped", cs->dropped_actuators());
  else if (master && !operational)
    std::snprintf(out, n, "master %s: %s", drives::MasterStateName(master->state()),
                  master->error());
  else if (side_stopped)
    std::snprintf(out, n, "controller stopped: %s",
                  (controller_flags & tick::kFlagEncoderImplausible) ? "implausible encoder step"
                                                                     : "non-finite input");
  else
    return false;
  return true;
}

void FormatDriveReaction(char* out, size_t n, const drives::DriveBank& bank, int k) noexcept {
  if (!bank.powered(k)) {
    std::snprintf(out, n, "drive %d: no supply", k);
    return;
  }
  const drives::Sgd7sNode& d = bank.drive(k);
  std::snprintf(out, n, "drive %d: %s, 0x603F = 0x%04X", k, cia402::StateName(d.state()),
                d.error_code());
}

FaultMetrics::FaultMetrics(const FaultInjection& faults)
    : inj_(faults), ticks_100ms_(std::llround(0.1 / (faults.scenario().period_us * 1e-6))) {}

void FaultMetrics::OnTick(Session& session, const TickRow& row) noexcept {
  const uint64_t t0 = inj_.first_fault_tick();
  if (t0 == 0 || row.tick < t0) return;
  const int64_t dt = static_cast<int64_t>(row.tick - t0);
  if (!started_) {
    started_ = true;
    p0_ = row.pose_true.p_WP_W;
  }
  drives::CanopenDriveSystem* c = inj_.canopen();
  const int operational = static_cast<int>(drives::MasterState::kOperational);
  const bool side = (row.controller_flags & tick::kFlagSideStopped) != 0;
  bool reacted = side;
  int drive_out = -1;
  bool all_safe = true, zero = true;
  const auto& limit = inj_.scenario().controller.torque_limit_Nm;
  for (int k = 0; k < drives::kNumJoints; ++k) {
    const double tau = std::abs(row.tau_applied_Nm[k]);
    peak_tau_ = std::max(peak_tau_, tau);
    peak_tau_ratio_ = std::max(peak_tau_ratio_, tau / limit[static_cast<size_t>(k)]);
    zero &= tau < 1e-3;
  }
  // The specified degraded mode: the controller side holds the pose with what it has left.
  ControllerHalf* ch = session.driver().controller();
  const tick::ControllerSide* cs = ch ? &ch->side() : nullptr;
  const uint32_t dropped = cs ? cs->dropped_actuators() : 0;
  bool degraded = (row.controller_flags & tick::kFlagDegradedHold) != 0 && !side &&
                  (row.controller_flags & control::kFlagFault) == 0;
  reacted |= (row.controller_flags & tick::kFlagDegradedHold) != 0;
  for (int k = 0; k < drives::kNumJoints; ++k)
    if (dropped & (1u << k)) degraded &= std::abs(row.tau_applied_Nm[k]) < 1e-3;
  if (c) {
    const drives::MasterState ms = c->master().state();
    reacted |= row.master_state != operational || c->master().isolated_mask() != 0;
    degraded &= ms == drives::MasterState::kOperational;
    safe_stop_ |= ms == drives::MasterState::kSafeStop;
    for (int k = 0; k < drives::kNumJoints; ++k) {
      const bool powered = c->drive_bank().powered(k);
      const cia402::State s = c->drive(k).state();
      const bool enabled = powered && s == cia402::State::kOperationEnabled;
      if (powered && (s == cia402::State::kFault || s == cia402::State::kFaultReactionActive))
        faulted_mask_ |= 1u << k;
      if (!enabled && drive_out < 0) drive_out = k;
      reacted |= !enabled;
      all_safe &= !enabled;
      if (dropped & (1u << k)) degraded &= !enabled;
    }
  } else {
    all_safe = zero;
  }
  if (reacted && detect_ < 0) {
    detect_ = dt;
    if (!FormatControllerReaction(reaction_, sizeof reaction_, c ? &c->master() : nullptr, cs, side,
                                  row.controller_flags) &&
        c && drive_out >= 0)
      FormatDriveReaction(reaction_, sizeof reaction_, c->drive_bank(), drive_out);
  }
  degraded_.Update(degraded, dt, cs);
  if ((all_safe || degraded) && safe_ < 0) safe_ = dt;
  if (zero && zero_ < 0) zero_ = dt;
  const double travel = (row.pose_true.p_WP_W - p0_).norm();
  travel_ = std::max(travel_, travel);
  if (dt <= ticks_100ms_) travel_100ms_ = std::max(travel_100ms_, travel);
  speed_ = std::max(speed_, row.V_WP_W.head<3>().norm());
}

std::map<std::string, double> FaultMetrics::Finish() const {
  return {{"fault_detected", detect_ >= 0 ? 1.0 : 0.0},
          {"fault_detect_cycles", static_cast<double>(detect_)},
          {"fault_safe", safe_ >= 0 ? 1.0 : 0.0},
          {"fault_safe_cycles", static_cast<double>(safe_)},
          {"fault_zero_torque_cycles", static_cast<double>(zero_)},
          {"fault_travel_m", travel_},
          {"fault_travel_100ms_m", travel_100ms_},
          {"fault_peak_speed_mps", speed_},
          {"fault_master_safe_stop", safe_stop_ ? 1.0 : 0.0},
          {"fault_drives_faulted", static_cast<double>(std::bitset<32>(faulted_mask_).count())},
          {"fault_peak_torque_after_Nm", peak_tau_},
          {"fault_peak_torque_ratio", peak_tau_ratio_},
          {"fault_degraded", degraded_.at_end ? 1.0 : 0.0},
          {"fault_degraded_cycles", static_cast<double>(degraded_.first_cycles)},
          {"fault_dropped_actuators",
           static_cast<double>(std::bitset<32>(degraded_.dropped_actuators).count())},
          {"fault_dropped_sensors",
           static_cast<double>(std::bitset<32>(degraded_.dropped_sensors).count())},
          {"fault_encoder_named_joint", static_cast<double>(degraded_.named_joint)},
          {"fault_parity_peak_ratio", degraded_.parity_peak_ratio}};
}

}  // namespace rapr::sim
