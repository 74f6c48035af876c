// The one log schema of a HIL run: what one tick produced (TickRow) and the per-tick log's columns,
// with their units in their names. `rapr run`, the split processes (`rapr plant`, `rapr
// controller`) and the split reference run all write their rows through LogWriter (log_writer.h)
// with these columns; fitting, reports and `rapr split compare` read them through ReadLog
// (log_reader.h).
//
// Columns (units in the names; J = each of the robot file's nine joint names, robot order;
// pose P = P_x_m, P_y_m, P_z_m, P_qw, P_qx, P_qy, P_qz, position of the platform centre in the
// base frame W and the quaternion of R_WB, w >= 0):
//
// | column | side | meaning |
// |---|---|---|
// | time_s, tick, phase | all | bench time before the tick's step (s), tick number from 1, phase
// index | | mode | controller | active control mode (control::ControlMode value) | |
// controller_flags | controller | control::kFlag* bits of the tick | | drive_fault_mask |
// controller | bit k: joint k's feedback is stale or its drive reports Fault | | saturation_scale |
// controller | torque saturation scale of the tick (1 = none) | | q_meas_J_rad | controller | joint
// angle from the encoder counts | | qdot_est_J_rad_per_s | controller | filtered differentiated
// joint velocity | | tau_cmd_J_Nm | controller | joint torque the controller commanded | | p_est_*
// | controller | FK of q_meas (pose) | | p_target_* | controller | the target pose of the tick | |
// master_state | controller | drives::MasterState value (-1: ideal drive, no master) | | all_fresh
// | controller | 1: every drive's feedback arrived for this cycle | | tau_applied_J_Nm | drives |
// joint torque the drives apply during the tick's step | | drive_state_fault_mask | drives | bit k:
// joint k's drive is in Fault / Fault reaction active | | sync_seen | drives | 1: a SYNC reached
// the drives this cycle (always 1 in-process) | | q_true_J_rad | plant | MuJoCo's joint angle the
// encoders sampled (validation only) | | p_true_* | plant | MuJoCo's platform pose at the step
// (validation only) | | ft_fx_N .. ft_tz_Nm | plant | handle F/T: force and torque the operator
// puts through the handle, W | | op_fx_N, op_fy_N, op_fz_N | plant | operator force applied at the
// handle, W | | closure_violation_m | plant | largest connect-equality violation of the step's last
// forward pass |
//
// Twist order everywhere in the bench: [v; ω] (linear first), as plugin/robot/types.h; MuJoCo's own
// [ω; v] (mj_objectVelocity) is converted where it is read.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "plugin/robot/types.h"

namespace rapr::sim {

using robot::Pose;
using robot::Vector3d;
using robot::Vector6d;

/// Everything one HIL tick saw and did: the controller's view, the drives', the plant's truth.
/// A side that does not run in a process (split runs) leaves its fields at their defaults.
struct TickRow {
  // Identity.
  uint64_t tick = 0;        ///< from 1
  double time_s = 0;        ///< bench time before the tick's step
  uint32_t phase = 0;       ///< phase index
  double phase_time_s = 0;  ///< time since the phase began (before the step); not logged
  // Controller side.
  int mode = 0;
  uint32_t controller_flags = 0;
  uint32_t drive_fault_mask = 0;
  double saturation_scale = 0;
  std::array<double, 9> q_meas_rad{}, qdot_est_rad_per_s{}, tau_cmd_Nm{};
  Pose pose_est, pose_target;
  int master_state = -1;
  bool all_fresh = false;
  double spring_energy_J = 0;  ///< 1/2 ζᵀKζ when the virtual wall's spring acts; not logged
  // Drives side.
  std::array<double, 9> tau_applied_Nm{};
  uint32_t drive_state_fault_mask = 0;
  bool sync_seen = false;
  // Plant side (validation data: never fed back to the controller).
  std::array<double, 9> q_true_rad{};
  Pose pose_true;
  Vector3d ft_force_N = Vector3d::Zero(), ft_torque_Nm = Vector3d::Zero();  ///< W
  Vector3d op_force_N = Vector3d::Zero(), op_torque_Nm = Vector3d::Zero();  ///< W
  double closure_violation_m = 0;
  // Plant side, not logged (metrics).
  double time_after_s = 0;             ///< bench time after the tick's step
  Vector6d V_WH_W = Vector6d::Zero();  ///< handle twist [v; ω], W
  Vector6d V_WP_W = Vector6d::Zero();  ///< platform twist [v; ω], W (MuJoCo's)
  Vector6d A_WP_W = Vector6d::Zero();  ///< platform acceleration [a; α], W (qacc)
  double kinetic_energy_J = 0;
};

/// Which sides' columns a log holds.
enum class LogSides : uint8_t {
  kController = 1,  ///< identity + controller columns (`rapr controller`)
  kPlant = 2,       ///< identity + drives + plant columns (`rapr plant`)
  kAll = 3,         ///< every column (in-process runs)
};

/// Number formatting of a log.
enum class LogPrecision : uint8_t {
  kCompact,  ///< per-column significant digits (4-9: below the sensors' resolution), smaller files
  kExact,    ///< shortest text that reads back to the same double (round trip): bitwise comparisons
};

/// The column names of a log with `sides`, file order. `joints`: the robot file's joint names.
std::vector<std::string> LogColumnNames(const std::array<std::string, 9>& joints, LogSides sides);

/// Writes one row's cells (comma-separated, then '\n') for `sides` into buf[0, capacity).
/// @return the characters written; 0 when `capacity` < LogRowMaxChars(sides) (nothing written).
/// noexcept and allocation-free (the tick path); a NaN is written as "nan", infinities as "inf".
size_t FormatLogRow(const TickRow& row, LogSides sides, LogPrecision precision, char* buf,
                    size_t capacity) noexcept;
/// An upper bound of one formatted row's length, newline included.
size_t LogRowMaxChars(LogSides sides);

}  // namespace rapr::sim
