#include "hil/split/split_faults.h"

#include <bitset>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "hil/sim/faults.h"
#include "hil/sim/plant_half.h"
#include "plugin/tick/controller_side.h"
#include "plugin/tick/drive_config.h"

namespace rapr::split {

using json = nlohmann::json;

PlantFaultRecorder::PlantFaultRecorder(uint64_t first_fault_tick, uint32_t period_us)
    : t0_(first_fault_tick), ticks_100ms_(std::llround(0.1 / (period_us * 1e-6))) {}

void PlantFaultRecorder::Record(const sim::TickRow& row, const drives::DriveBank& bank) noexcept {
  if (t0_ == 0 || row.tick < t0_) return;
  const int64_t dt = static_cast<int64_t>(row.tick - t0_);
  if (!started_) {
    started_ = true;
    p0_ = row.pose_true.p_WP_W;
  }
  bool zero = true, all_safe = true, reacted = false;
  int drive_out = -1;
  for (int k = 0; k < drives::kNumJoints; ++k) {
    const double tau = std::abs(row.tau_applied_Nm[k]);
    peak_tau_ = std::max(peak_tau_, tau);
    zero &= tau < 1e-3;
    const bool powered = bank.powered(k);
    const cia402::State s = bank.drive(k).state();
    const bool enabled = powered && s == cia402::State::kOperationEnabled;
    if (powered && (s == cia402::State::kFault || s == cia402::State::kFaultReactionActive))
      faulted_mask_ |= 1u << k;
    if (!enabled && drive_out < 0) drive_out = k;
    reacted |= !enabled;
    all_safe &= !enabled;
  }
  if (reacted && detect_ < 0) {
    detect_ = dt;
    sim::FormatDriveReaction(reaction_, sizeof reaction_, bank, drive_out);
  }
  if (all_safe && safe_ < 0) safe_ = dt;
  if (zero && zero_ < 0) zero_ = dt;
  const double travel = (row.pose_true.p_WP_W - p0_).norm();
  travel_ = std::max(travel_, travel);
  if (dt <= ticks_100ms_) travel_100ms_ = std::max(travel_100ms_, travel);
  speed_ = std::max(speed_, row.V_WP_W.head<3>().norm());
}

namespace {
std::string WriteJson(const std::string& path, const json& j) {
  std::ofstream f(path);
  f << std::setprecision(17) << j.dump(2) << "\n";
  f.close();
  if (!f) return path + ": cannot be written";
  return "";
}
}  // namespace

std::string PlantFaultRecorder::Write(const std::string& path) const {
  return WriteJson(path, json{{"detect_cycles", detect_},
                              {"safe_cycles", safe_},
                              {"zero_torque_cycles", zero_},
                              {"travel_m", travel_},
                              {"travel_100ms_m", travel_100ms_},
                              {"peak_speed_mps", speed_},
                              {"peak_torque_after_Nm", peak_tau_},
                              {"drives_faulted", std::bitset<32>(faulted_mask_).count()},
                              {"reaction", reaction_}});
}

ControllerFaultRecorder::ControllerFaultRecorder(uint64_t first_fault_tick)
    : t0_(first_fault_tick) {}

void ControllerFaultRecorder::Record(const sim::TickRow& row, const drives::Master& master,
                                     const tick::ControllerSide* cs) noexcept {
  if (t0_ == 0 || row.tick < t0_) return;
  const int64_t dt = static_cast<int64_t>(row.tick - t0_);
  const bool side = (row.controller_flags & tick::kFlagSideStopped) != 0;
  const bool hold = (row.controller_flags & tick::kFlagDegradedHold) != 0;
  const bool operational = master.state() == drives::MasterState::kOperational;
  const bool master_out = row.master_state != static_cast<int>(drives::MasterState::kOperational);
  safe_stop_ |= master.state() == drives::MasterState::kSafeStop;
  // As FaultMetrics: the degraded hold is a reaction, and the specified degraded mode a safe state.
  if ((side || master_out || hold || master.isolated_mask() != 0) && detect_ < 0) {
    detect_ = dt;
    sim::FormatControllerReaction(reaction_, sizeof reaction_, &master, cs, side,
                                  row.controller_flags);
  }
  const bool degraded =
      hold && !side && (row.controller_flags & control::kFlagFault) == 0 && operational;
  degraded_.Update(degraded, dt, cs);
}

std::string ControllerFaultRecorder::Write(const std::string& path) const {
  return WriteJson(path,
                   json{{"detect_cycles", detect_},
                        {"master_safe_stop", safe_stop_},
                        {"degraded", degraded_.at_end},
                        {"degraded_cycles", degraded_.first_cycles},
                        {"dropped_actuators", std::bitset<32>(degraded_.dropped_actuators).count()},
                        {"dropped_sensors", std::bitset<32>(degraded_.dropped_sensors).count()},
                        {"encoder_named_joint", degraded_.named_joint},
                        {"parity_peak_ratio", degraded_.parity_peak_ratio},
                        {"reaction", reaction_}});
}

void MakePlantFaults(const sim::Scenario& sc, const sim::PlantHalf& plant, drives::DriveBank* bank,
                     uint8_t master_node_id, std::unique_ptr<sim::FaultInjection>* faults,
                     std::unique_ptr<PlantFaultRecorder>* recorder) {
  if (sc.faults.empty()) return;
  *faults = std::make_unique<sim::FaultInjection>(sc, plant.platform_body(), plant.handle_body());
  (*faults)->AttachDrives(bank, master_node_id, tick::JointEncoders(plant.robot()));
  *recorder = std::make_unique<PlantFaultRecorder>((*faults)->first_fault_tick(), sc.period_us);
}

bus::FaultInjector* WireFaults(sim::FaultInjection* faults) noexcept {
  return faults && faults->Has(sim::FaultInjection::Side::kWire) ? &faults->wire() : nullptr;
}

std::string MergeSplitFaultMetrics(const std::string& dir, std::map<std::string, double>* M,
                                   std::string* reaction) {
  json p, c;
  for (auto [name, j] : {std::pair{kPlantFaultFile, &p}, std::pair{kControllerFaultFile, &c}}) {
    const std::string path = dir + "/" + name;
    std::ifstream f(path);
    if (!f) return path + ": missing (the side did not finish its run)";
    try {
      f >> *j;
    } catch (const std::exception& e) {
      return path + ": malformed: " + e.what();
    }
  }
  try {
    const int64_t pd = p.at("detect_cycles").get<int64_t>();
    const int64_t cd = c.at("detect_cycles").get<int64_t>();
    // The controller's reaction wins a tie (FaultMetrics names the master, then the controller
    // side, then a drive).
    int64_t d = -1;
    reaction->clear();
    if (cd >= 0 && (pd < 0 || cd <= pd)) {
      d = cd;
      *reaction = c.at("reaction").get<std::string>();
    } else if (pd >= 0) {
      d = pd;
      *reaction = p.at("reaction").get<std::string>();
    }
    const int64_t plant_safe = p.at("safe_cycles").get<int64_t>();
    const int64_t degraded = c.at("degraded_cycles").get<int64_t>();
    const int64_t safe =
        (plant_safe >= 0 && (degraded < 0 || plant_safe <= degraded)) ? plant_safe : degraded;
    *M = {{"fault_detected", d >= 0 ? 1.0 : 0.0},
          {"fault_detect_cycles", static_cast<double>(d)},
          {"fault_safe", safe >= 0 ? 1.0 : 0.0},
          {"fault_safe_cycles", static_cast<double>(safe)},
          {"fault_zero_torque_cycles", p.at("zero_torque_cycles").get<double>()},
          {"fault_travel_m", p.at("travel_m").get<double>()},
          {"fault_travel_100ms_m", p.at("travel_100ms_m").get<double>()},
          {"fault_peak_speed_mps", p.at("peak_speed_mps").get<double>()},
          {"fault_master_safe_stop", c.at("master_safe_stop").get<bool>() ? 1.0 : 0.0},
          {"fault_drives_faulted", p.at("drives_faulted").get<double>()},
          {"fault_peak_torque_after_Nm", p.at("peak_torque_after_Nm").get<double>()},
          {"fault_degraded", c.at("degraded").get<bool>() ? 1.0 : 0.0},
          {"fault_degraded_cycles", static_cast<double>(degraded)},
          {"fault_dropped_actuators", c.at("dropped_actuators").get<double>()},
          {"fault_dropped_sensors", c.at("dropped_sensors").get<double>()},
          {"fault_encoder_named_joint", c.at("encoder_named_joint").get<double>()},
          {"fault_parity_peak_ratio", c.at("parity_peak_ratio").get<double>()}};
  } catch (const std::exception& e) {
    return dir + ": fault metrics files malformed: " + e.what();
  }
  return "";
}

}  // namespace rapr::split
