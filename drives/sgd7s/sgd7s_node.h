// An emulated Yaskawa SGD7S servopack as a CANopen node (CiA 301 + CiA 402): its object dictionary,
// NMT, SDO server, SYNC consumer, PDOs, EMCY, heartbeat, the 402 state machine and the CST/CSV/CSP
// modes with the SGMCS-05B motor model. See drives/README.md for the OD, the PDO maps and the fault
// reactions. Every method after construction is noexcept and allocates nothing.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include "drives/canopen/emcy.h"
#include "drives/canopen/heartbeat.h"
#include "drives/canopen/nmt.h"
#include "drives/canopen/od.h"
#include "drives/canopen/pdo.h"
#include "drives/canopen/sdo_server.h"
#include "drives/canopen/sync.h"
#include "drives/cia402/state_machine.h"
#include "drives/fast_math.h"
#include "drives/sgd7s/motor_model.h"

namespace rapr::drives {

/// Identity 0x1018 and device type 0x1000.
struct DriveIdentity {
  uint32_t device_type = 0x00020192;   ///< 0x1000: CiA 402 servo drive
  uint32_t vendor_id = 0x00000539;     ///< 0x1018:1 Yaskawa
  uint32_t product_code = 0x02200301;  ///< 0x1018:2 SGD7S (EtherCAT servopack's code)
  uint32_t revision = 0x00010001;      ///< 0x1018:3
  uint32_t serial_base = 0x52000000;   ///< 0x1018:4 = serial_base + node-ID
};

/// Default PDO maps after power-on / reset communication (drives/README.md "PDO maps").
enum class PdoProfile : uint8_t {
  kFd,       ///< CAN FD (default): RPDO1 15 B (16 on the wire), TPDO1 9 B (12 on the wire)
  kClassic,  ///< classic CAN, every default PDO <= 8 B: RPDO1 6040+6071 (CST), RPDO2 6040+607A
             ///< (CSP), RPDO3 6040+60FF (CSV), TPDO1 6041+6064+6077 (8 B); TPDO2 6041+606C (off)
};
/// "fd" / "classic".
const char* PdoProfileName(PdoProfile p) noexcept;
/// Parses "fd" / "classic"; false for anything else.
bool ParsePdoProfile(const char* name, PdoProfile* out) noexcept;

struct Sgd7sConfig {
  DriveIdentity identity;
  PdoProfile pdo_profile = PdoProfile::kFd;  ///< default PDO maps
  MotorConfig motor;
  bool main_power_on = true;  ///< statusword bit 4 (voltage enabled)
  /// Time in Fault reaction active (torque off, coasting) before Fault, µs.
  uint32_t fault_reaction_time_us = 2000;
  /// SYNCs the drive may miss in a row before its SYNC-loss fault (0x8100): the window is
  /// (1.5 + this) × 0x1006. 0 (default): 1.5 periods. A drive parameter, not in the OD.
  uint8_t sync_missing_tolerated = 0;
};

/// Modes of operation (0x6060 / 0x6061); bus values.
enum class OpMode : int8_t { kNone = 0, kCsp = 8, kCsv = 9, kCst = 10 };

class Sgd7sNode {
 public:
  /// @throws std::logic_error on an invalid node-ID (1..127) (construction only).
  Sgd7sNode(uint8_t node_id, const Sgd7sConfig& config);
  Sgd7sNode(const Sgd7sNode&) = delete;
  Sgd7sNode& operator=(const Sgd7sNode&) = delete;

  /// Power-on reset: all OD values to their defaults, NMT initialising (boot-up on next Process).
  void PowerOn() noexcept;
  /// A frame from the bus. Answers (SDO) go to tx at once; others wait for Process.
  void OnFrame(const canopen::Frame& f, canopen::FrameSink& tx) noexcept;
  /// True when OnFrame would do anything with `f` in the present configuration (NMT, this node's
  /// SYNC, SDO and RPDO COB-IDs, the heartbeats of the nodes 0x1016 monitors, and malformed frames,
  /// which are counted): the rest (other nodes' PDOs, SDOs, EMCYs) is "nothing to do". Follows
  /// COB-ID changes made over SDO.
  bool WantsFrame(const canopen::Frame& f) const noexcept;
  /// WantsFrame as a canopen::MemoryBus acceptance filter (ctx = the node):
  /// `bus.port(k).SetAcceptance(&Sgd7sNode::AcceptFrame, &node)`.
  static bool AcceptFrame(void* node, int from_port, const canopen::Frame& f) noexcept {
    (void)from_port;
    return static_cast<const Sgd7sNode*>(node)->WantsFrame(f);
  }
  /// Incremented whenever WantsFrame's answer may change (an SDO write, an NMT reset, power-on,
  /// mutable access to the OD): the epoch of a cached acceptance filter,
  /// `bus.port(k).SetAcceptance(&Sgd7sNode::AcceptFrame, &node, node.acceptance_epoch())`.
  const uint32_t* acceptance_epoch() const noexcept { return epoch_; }
  /// Counts the epoch in `*shared` (which must outlive the node) instead of the node's own: nodes
  /// sharing one epoch let a MemoryBus check it once per frame. Any node's change moves it, so
  /// the cached routes of all are recomputed then (conservative, never stale). The counter is
  /// moved at once (a new epoch for the caches).
  void ShareAcceptanceEpoch(uint32_t* shared) noexcept {
    epoch_ = shared != nullptr ? shared : &accept_epoch_;
    ++*epoch_;
    RebuildPlan();  // plan_epoch_ refers to the new counter from now on
  }
  /// One drive cycle of `elapsed_us`: boot-up, timers (SDO, heartbeat, SYNC), the 402 machine, the
  /// mode's loop and the motor model. EMCY frames go out here.
  void Process(uint32_t elapsed_us, canopen::FrameSink& tx) noexcept;
  /// Encoder sampling with the plant's motor-side state (0x6064, 0x606C; overspeed check).
  /// Inline (issue 13: every drive every cycle, from DriveBank).
  void SamplePlant(double motor_angle_rad, double motor_velocity_rad_per_s) noexcept {
    motor_angle_rad_ = motor_angle_rad;
    motor_velocity_ = motor_velocity_rad_per_s;
    counts_ = motor_.Counts(motor_angle_rad);
    position_actual_ =
        static_cast<int32_t>(static_cast<uint32_t>(static_cast<uint64_t>(counts_)));
    // Rounded and clamped to INT32; NaN / infinite -> 0 (round(x) is finite exactly when x is).
    const double v = motor_velocity_rad_per_s * motor_.counts_per_rad();
    velocity_actual_ =
        std::isfinite(v) ? static_cast<int32_t>(RoundClampedToInt(v, -2147483648.0, 2147483647.0))
                         : 0;
  }
  /// Sends the synchronous TPDOs due since the last SYNC (call after SamplePlant). Inline (issue
  /// 13: every drive every cycle, from DriveBank).
  void SendSyncTpdos(canopen::FrameSink& tx) noexcept {
    if (!tpdo_due_) return;
    tpdo_due_ = false;
    if (nmt_.state() != canopen::NmtState::kOperational) return;
    // tpdo_sync: valid() and synchronous() (PdoPlan), so OnSync's test is skipped.
    for (uint8_t m = Plan().tpdo_sync; m; m &= static_cast<uint8_t>(m - 1))
      tpdo_[static_cast<size_t>(__builtin_ctz(m))].OnSyncValid(tx);
  }

  /// Mean motor-side torque over the last Process step, N·m (what the plant gets).
  double applied_torque_Nm() const noexcept { return applied_torque_Nm_; }
  uint8_t node_id() const noexcept { return node_id_; }
  canopen::NmtState nmt_state() const noexcept { return nmt_.state(); }
  cia402::State state() const noexcept { return sm_.state(); }
  uint16_t statusword() const noexcept { return statusword_; }
  uint16_t error_code() const noexcept { return error_code_; }
  int last_transition() const noexcept { return last_transition_; }
  const MotorModel& motor() const noexcept { return motor_; }
  /// Mutable OD access: WantsFrame may change with it (acceptance_epoch() is incremented).
  canopen::ObjectDictionary& od() noexcept {
    ++*epoch_;
    return od_;
  }
  const canopen::ObjectDictionary& od() const noexcept { return od_; }
  /// Frames ignored: wrong COB-ID, 29-bit, NMT for others, bad SDO length, ...
  uint32_t ignored_frames() const noexcept;
  uint32_t emcy_sent() const noexcept { return emcy_.sent(); }

  /// Emulator-only test hook (also 0x2F00 over SDO): raise a fault with this EMCY code.
  void InjectFault(uint16_t code) noexcept { injected_fault_ = code; }

 private:
  void BuildOd();
  void ResetCommunication() noexcept;
  void ResetApplication() noexcept;
  static void Written(void* ctx, uint16_t index, uint8_t sub);
  void RaiseFault(uint16_t code, uint8_t reg) noexcept;
  /// OnFrame's NMT command (`st`: the NMT state before it) and heartbeat cases.
#if defined(__GNUC__)
  __attribute__((noinline))
#endif
  void OnNmtFrame(const canopen::Frame& f, canopen::NmtState st) noexcept;
#if defined(__GNUC__)
  __attribute__((noinline))
#endif
  void OnHeartbeatFrame(const canopen::Frame& f) noexcept;
  double Demand(double dt_s) noexcept;
  void UpdateStatusword() noexcept;
  /// CiA 301 error register: communication condition `bit` (kComm*) is present / has gone. When
  /// no communication condition is left (and no latched fault holds the communication bit), the
  /// bit clears; the register at 0 sends EMCY 0x0000 (error reset).
  void RaiseComm(uint8_t bit, uint16_t code) noexcept;
  void ClearComm(uint8_t bits) noexcept {
    if ((comm_conditions_ & bits) != 0) ClearPresentComm(bits);  // none present: nothing (inline)
  }
  void ClearPresentComm(uint8_t bits) noexcept;

  /// Which PDOs the cycle has to look at (issue 13: four RPDOs and four TPDOs asked every cycle,
  /// one or two of them in use). A bit per PDO number; skipping the others changes nothing (their
  /// OnSync/ApplySync/ProcessTimer/ProcessDeadline/OnFrame return at once without side effects).
  /// Recomputed whenever the acceptance epoch has moved: every way a PDO's COB-ID, transmission
  /// type, event timer or mapping can change moves it (SDO writes, resets, mutable OD access).
  struct PdoPlan {
    uint8_t rpdo_valid = 0;     ///< valid()
    uint8_t rpdo_deadline = 0;  ///< valid() and an event timer (deadline monitoring)
    uint8_t tpdo_sync = 0;      ///< valid() and synchronous()
    uint8_t tpdo_timer = 0;     ///< valid(), event-driven, with an event timer
  };
  /// (The constructor computes the first plan: one test per call, issue 13.)
  const PdoPlan& Plan() noexcept {
    if (plan_epoch_ != *epoch_) RebuildPlan();
    return plan_;
  }
  void RebuildPlan() noexcept;

  uint8_t node_id_;
  Sgd7sConfig cfg_;
  canopen::ObjectDictionary od_;
  canopen::NmtSlave nmt_;
  canopen::SdoServer sdo_;
  canopen::SyncConsumer sync_;
  canopen::EmcyProducer emcy_;
  canopen::HeartbeatProducer hb_producer_;
  canopen::HeartbeatConsumer hb_consumer_;
  std::array<canopen::Rpdo, 4> rpdo_;
  std::array<canopen::Tpdo, 4> tpdo_;
  cia402::StateMachine sm_;
  MotorModel motor_;
  canopen::NmtState nmt_cache_ = canopen::NmtState::kInitialising;

  // --- OD storage (CiA 301) ---
  uint32_t device_type_ = 0;
  uint8_t error_register_ = 0;
  uint8_t identity_count_ = 4;
  uint32_t vendor_ = 0, product_ = 0, revision_ = 0, serial_ = 0;
  char device_name_[32] = {};
  uint16_t device_name_len_ = 0;
  char hw_version_[16] = {};
  uint16_t hw_version_len_ = 0;
  char sw_version_[16] = {};
  uint16_t sw_version_len_ = 0;
  char user_label_[64] = {};  ///< 0x2000 (RW string; exercises segmented download)
  uint16_t user_label_len_ = 0;
  uint8_t hb_consumer_count_ = 4;
  uint8_t history_max_ = 8;
  uint16_t inject_ = 0;  ///< 0x2F00

  // --- OD storage (CiA 402) ---
  uint16_t controlword_ = 0;       ///< 0x6040
  uint16_t statusword_ = 0;        ///< 0x6041
  int16_t quick_stop_option_ = 2;  ///< 0x605A
  int8_t mode_ = 0;                ///< 0x6060
  int8_t mode_display_ = 0;        ///< 0x6061
  int32_t position_actual_ = 0;    ///< 0x6064
  uint32_t following_window_ = 0;  ///< 0x6065
  int32_t velocity_actual_ = 0;    ///< 0x606C counts/s
  int16_t target_torque_ = 0;      ///< 0x6071 ‰ of rated
  uint16_t max_torque_ = 3000;     ///< 0x6072 ‰ of rated
  int16_t torque_demand_ = 0;      ///< 0x6074
  uint32_t rated_torque_mNm_ = 0;  ///< 0x6076
  int16_t torque_actual_ = 0;      ///< 0x6077
  int32_t target_position_ = 0;    ///< 0x607A
  uint32_t quick_stop_decel_ = 0;  ///< 0x6085 counts/s² (stored)
  int16_t torque_offset_ = 0;      ///< 0x60B2
  uint8_t interp_count_ = 2;
  uint8_t interp_period_ = 5;              ///< 0x60C2:1
  int8_t interp_index_ = -4;               ///< 0x60C2:2 (5e-4 s)
  int32_t target_velocity_ = 0;            ///< 0x60FF counts/s
  uint32_t supported_modes_ = 0x00000380;  ///< 0x6502: CSP, CSV, CST

  // --- runtime ---
  bool sync_seen_ = false;
  bool tpdo_due_ = false;
  double motor_angle_rad_ = 0, motor_velocity_ = 0;
  int64_t counts_ = 0;
  double applied_torque_Nm_ = 0;
  double vel_integral_ = 0;
  bool limited_ = false;
  bool following_error_ = false;
  uint16_t error_code_ = 0;  ///< 0x603F
  uint8_t fault_reg_ = 0;
  uint16_t pending_fault_ = 0;
  uint8_t pending_reg_ = 0;
  uint16_t injected_fault_ = 0;
  int last_transition_ = -1;
  bool hb_lost_ = false;
  uint32_t accept_epoch_ = 0;         // the node's own epoch
  uint32_t* epoch_ = &accept_epoch_;  // acceptance_epoch(): own or shared
  PdoPlan plan_;
  uint32_t plan_epoch_ = 0;  // *epoch_ when plan_ was computed (always computed: constructor)
  uint64_t fra_us_ = 0;  ///< time spent in Fault reaction active
  uint32_t malformed_ = 0;
  /// Communication conditions present (kComm* bits): what keeps 0x1001 bit 4 set.
  uint8_t comm_conditions_ = 0;
};

}  // namespace rapr::drives
