// The CANopen master the controller uses (CiA 301 NMT master, SDO client, SYNC producer, heartbeat
// consumer/producer; CiA 402 device control). Per node: wait for boot-up, check identity 0x1018,
// configure PDOs, heartbeat and SYNC monitoring over SDO, NMT start, walk the 402 machine to
// Operation enabled in CST (0x6060 = 10). Then each cycle: RPDOs + SYNC out (BeginCycle), TPDOs in
// (EndCycle). Fault reaction (missing TPDO, drive fault, lost heartbeat, EMCY): quick stop of every
// drive, master to kSafeStop, event logged. Transport-agnostic: frames in through OnFrame, out
// through a FrameSink. After construction nothing allocates or throws.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "drives/canopen/cob_id.h"
#include "drives/canopen/sdo_client.h"

namespace rapr::drives {

using canopen::FrameSink;

/// Expected identity of one node (0x1018); a revision of 0 is not checked.
struct MasterNodeConfig {
  uint8_t node_id = 1;
  uint32_t vendor_id = 0x00000539;
  uint32_t product_code = 0x02200301;
  uint32_t revision = 0;
};

struct MasterConfig {
  std::vector<MasterNodeConfig> nodes;        ///< up to kMaxNodes
  uint8_t master_node_id = 0x7F;              ///< the master's heartbeat COB-ID is 0x700 + this
  uint32_t cycle_period_us = 500;             ///< SYNC period; written to the drives' 0x1006
  uint16_t drive_heartbeat_ms = 10;           ///< written to the drives' 0x1017
  uint16_t drive_heartbeat_timeout_ms = 30;   ///< master's consumer time for the drives
  uint16_t master_heartbeat_ms = 10;          ///< master's own heartbeat period
  uint16_t master_heartbeat_timeout_ms = 50;  ///< written to the drives' 0x1016:1
  uint32_t boot_timeout_us = 2000000;         ///< boot-up to Operation enabled, per node
  uint32_t sdo_timeout_us = 50000;
  int max_missed_tpdo_cycles = 2;        ///< consecutive cycles without TPDO -> fault reaction
  uint16_t max_torque_per_mille = 3000;  ///< written to 0x6072
  int16_t quick_stop_option = 2;         ///< written to 0x605A
  bool compact_pdos = true;  ///< RPDO1 = 6040,6071; TPDO1 = 6041,6064,606C,6077 (remapped over SDO)
  /// false (CiA 301 order, the real robot's): SYNC, then the RPDOs, which the drives actuate at the
  /// next SYNC -> one cycle of command latency. true: RPDOs before SYNC -> actuated at this SYNC.
  bool rpdo_before_sync = false;
  /// Fault reaction to ONE drive's own fault (statusword Fault, its EMCY) or its silence (TPDOs
  /// missing): false (default here) = quick stop of every drive, as before. true = degraded: the
  /// master isolates that node (controlword 0 = disable voltage, torque 0, feedback `fault`), keeps
  /// the others in Operation enabled and stays kOperational; the controller drops the actuator
  /// (plugin/tick ControllerSide). Still a quick stop of every drive: more than
  /// `max_isolated_nodes` isolated, a lost heartbeat of a node not isolated, the master's own
  /// faults, an unexpected boot-up, and the controller's `enable = false` while a node is isolated
  /// (the controller cannot hold with the remaining drives).
  bool degraded_on_drive_fault = false;
  int max_isolated_nodes = 3;  ///< with degraded_on_drive_fault
};

/// Configuration used by the 9-drive robot: nodes 1..9.
MasterConfig DefaultRobotMasterConfig();

enum class MasterState : uint8_t {
  kIdle,
  kBooting,      ///< waiting for boot-up, identity, SDO configuration, 402 walk
  kOperational,  ///< every node in Operation enabled, cyclic exchange running
  kSafeStop,     ///< fault reaction: all drives quick-stopped, commands ignored
  kShuttingDown,
  kStopped,  ///< orderly shutdown done (NMT stopped)
  kFailed,   ///< boot failed (identity mismatch, SDO abort, timeout): see error()
};
const char* MasterStateName(MasterState s) noexcept;

enum class MasterEventKind : uint8_t {
  kBootUp,
  kIdentityOk,
  kIdentityMismatch,
  kSdoFailed,
  kConfigured,
  kNmtStart,
  kEnabled,
  kBootTimeout,
  kEmcy,
  kDriveFault,
  kTpdoMissing,
  kHeartbeatLost,
  kQuickStopAll,
  kRecovery,
  kShutdown,
  kNmtStop,
  kNodeIsolated,  ///< degraded: this node's drive is out of service, the others stay enabled
};
const char* MasterEventName(MasterEventKind k) noexcept;

struct MasterEvent {
  uint64_t cycle = 0;
  uint8_t node_id = 0;
  MasterEventKind kind = MasterEventKind::kBootUp;
  uint32_t value = 0;  ///< EMCY code, SDO abort, statusword, ...
};

/// One log line ("cycle 1234 (t = 0.6170 s) node 3: EMCY 0x8400") into buf; returns snprintf's
/// value.
int FormatMasterEvent(const MasterEvent& e, uint32_t period_us, char* buf, size_t n) noexcept;

/// What the master knows about one node after EndCycle().
struct MasterNodeFeedback {
  uint16_t statusword = 0;
  int64_t position_counts = 0;  ///< unwrapped 0x6064
  int32_t velocity_counts_per_s = 0;
  int16_t torque_actual_per_mille = 0;
  bool fresh = false;  ///< a TPDO arrived for this cycle
  bool fault = false;  ///< in Fault, lost, or missing TPDOs
};

class Master {
 public:
  static constexpr int kMaxNodes = 16;
  static constexpr int kLogSize = 256;

  /// @throws std::invalid_argument on a bad configuration (no nodes, too many, duplicate IDs).
  explicit Master(const MasterConfig& config);

  /// Starts (or restarts) the boot: NMT reset communication to all nodes, then per-node sequences.
  void Start(FrameSink& tx) noexcept;
  /// A frame from the bus.
  void OnFrame(const canopen::Frame& f, FrameSink& tx) noexcept;
  /// First half of a cycle: timers, boot sequencing, then RPDOs and SYNC.
  void BeginCycle(uint32_t elapsed_us, FrameSink& tx) noexcept;
  /// Second half: checks the TPDOs of this cycle, detects faults and reacts.
  void EndCycle() noexcept;

  /// Motor-side torque demand per configured node (order of MasterConfig::nodes), and enable.
  /// Ignored (zero torque, quick stop) in kSafeStop. enable false -> disable operation (0x07).
  void SetCommand(const double* motor_torque_Nm, bool enable) noexcept;
  /// Disable, then NMT stop (over the following cycles).
  void RequestShutdown() noexcept;

  MasterState state() const noexcept { return state_; }
  int num_nodes() const noexcept { return num_nodes_; }
  const MasterNodeFeedback& feedback(int i) const noexcept { return nodes_[i].fb; }
  /// Rated torque read from each node's 0x6076, N·m.
  double rated_torque_Nm(int i) const noexcept { return nodes_[i].rated_Nm; }
  uint64_t cycle() const noexcept { return cycle_; }
  /// Human-readable reason of kFailed / kSafeStop (static buffer; empty when none).
  const char* error() const noexcept { return error_; }
  /// Events, oldest first: i in [0, event_count()).
  int event_count() const noexcept;
  const MasterEvent& event(int i) const noexcept;
  bool HasEvent(MasterEventKind k, uint8_t node_id = 0) const noexcept;
  uint32_t frames_ignored() const noexcept { return ignored_; }
  /// Degraded mode (MasterConfig::degraded_on_drive_fault): bit i = node i (config order) isolated.
  uint32_t isolated_mask() const noexcept { return isolated_mask_; }

 private:
  enum class NodePhase : uint8_t {
    kWaitBootUp,
    kIdentity,
    kConfigure,
    kReadyToStart,
    kEnabling,
    kEnabled,
    kFailed
  };
  struct SdoStep {
    uint16_t index;
    uint8_t sub;
    uint8_t len;
    uint32_t value;
    bool add_node;  ///< value += node-ID (COB-IDs)
  };
  struct Node {
    MasterNodeConfig cfg;
    NodePhase phase = NodePhase::kWaitBootUp;
    canopen::SdoClient sdo;
    int step = 0;
    uint32_t identity[3] = {};
    uint32_t rated_mNm = 5000;
    double rated_Nm = 5000 * 1e-3;  ///< rated_mNm * 1e-3, set with it (issue 13: per cycle twice)
    uint64_t phase_us = 0;
    uint64_t hb_since_us = 0;
    bool hb_seen = false;
    bool hb_lost = false;
    bool tpdo_this_cycle = false;
    int missed = 0;
    int32_t last_raw_pos = 0;
    bool have_pos = false;
    uint16_t controlword = 0;
    int16_t target_torque = 0;
    bool emcy_pending = false;
    uint16_t emcy_code = 0;
    bool fault_reported = false;
    bool reset_phase = false;
    bool isolated = false;  ///< degraded: out of service, not commanded, faults ignored
    MasterNodeFeedback fb;
    /// The node's RPDO1 as SendRpdo sends it: COB-ID, length and the constant bytes are set once
    /// (constructor), SendRpdo writes the controlword and torque bytes (issue 13: no zeroed
    /// 72-byte frame built per node and cycle).
    canopen::Frame rpdo;
  };
  void Log(uint8_t node, MasterEventKind k, uint32_t v) noexcept;
  /// OnFrame's frames other than TPDO1 (heartbeats, EMCY, SDO answers).
#if defined(__GNUC__)
  __attribute__((noinline))
#endif
  void OnOtherFrame(const canopen::Frame& f, FrameSink& tx) noexcept;
  void BuildSteps();
  void RunBootStep(Node& n, FrameSink& tx) noexcept;
  void Walk402(Node& n) noexcept;
  void EnterSafeStop(const char* why, uint8_t node, uint32_t value) noexcept;
  // Degraded reaction to node i's fault; a safe stop instead when that is not enabled or too many
  // nodes are out.
  void IsolateOrStop(int i, const char* why, uint32_t value) noexcept;
  void SendRpdo(Node& n, FrameSink& tx) noexcept;
  int Find(uint8_t node_id) const noexcept;

  MasterConfig cfg_;
  std::array<Node, kMaxNodes> nodes_;
  int num_nodes_ = 0;
  uint8_t tpdo_len_ = 12;  ///< TPDO1's mapped length: 12 (compact_pdos) or 9 bytes
  /// Node-ID -> index in nodes_ (-1: not configured): Find() without the search, for the TPDOs.
  std::array<int8_t, 128> node_index_ = MakeEmptyIndex();
  static constexpr std::array<int8_t, 128> MakeEmptyIndex() noexcept {
    std::array<int8_t, 128> a{};
    for (auto& v : a) v = -1;
    return a;
  }
  std::vector<SdoStep> steps_;  ///< per-node SDO sequence (node-ID relative values fixed per node)
  MasterState state_ = MasterState::kIdle;
  uint64_t cycle_ = 0;
  uint64_t hb_us_ = 0;
  uint8_t sync_counter_ = 0;
  bool sync_on_ = false;
  bool enable_ = true;
  bool saw_disable_in_safe_ = false;
  int shutdown_cycles_ = 0;
  std::array<MasterEvent, kLogSize> log_{};
  int log_head_ = 0, log_count_ = 0;
  char error_[256] = {};
  uint32_t ignored_ = 0;
  uint32_t isolated_mask_ = 0;
};

}  // namespace rapr::drives
