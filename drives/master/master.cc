#include "drives/master/master.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "drives/canopen/emcy.h"
#include "drives/canopen/heartbeat.h"
#include "drives/canopen/nmt.h"
#include "drives/canopen/pdo.h"
#include "drives/cia402/state_machine.h"
#include "drives/fast_math.h"

namespace rapr::drives {

using namespace rapr::canopen;
using cia402::State;

namespace {
// MakeFrame(0x080, nullptr, 0): the SYNC without counter, built once.
constexpr Frame kSyncFrame = [] {
  Frame f;
  f.can_id = 0x080;
  return f;
}();
}  // namespace

MasterConfig DefaultRobotMasterConfig() {
  MasterConfig c;
  for (uint8_t n = 1; n <= 9; ++n) c.nodes.push_back(MasterNodeConfig{n});
  return c;
}

const char* MasterStateName(MasterState s) noexcept {
  switch (s) {
    case MasterState::kIdle:
      return "idle";
    case MasterState::kBooting:
      return "booting";
    case MasterState::kOperational:
      return "operational";
    case MasterState::kSafeStop:
      return "safe stop";
    case MasterState::kShuttingDown:
      return "shutting down";
    case MasterState::kStopped:
      return "stopped";
    case MasterState::kFailed:
      return "failed";
  }
  return "?";
}

int FormatMasterEvent(const MasterEvent& e, uint32_t period_us, char* buf, size_t n) noexcept {
  return std::snprintf(buf, n, "cycle %llu (t = %.4f s) node %u: %s 0x%X",
                       static_cast<unsigned long long>(e.cycle), e.cycle * period_us * 1e-6,
                       e.node_id, MasterEventName(e.kind), e.value);
}

const char* MasterEventName(MasterEventKind k) noexcept {
  switch (k) {
    case MasterEventKind::kBootUp:
      return "boot-up";
    case MasterEventKind::kIdentityOk:
      return "identity ok";
    case MasterEventKind::kIdentityMismatch:
      return "identity mismatch";
    case MasterEventKind::kSdoFailed:
      return "SDO failed";
    case MasterEventKind::kConfigured:
      return "configured";
    case MasterEventKind::kNmtStart:
      return "NMT start";
    case MasterEventKind::kEnabled:
      return "operation enabled";
    case MasterEventKind::kBootTimeout:
      return "boot timeout";
    case MasterEventKind::kEmcy:
      return "EMCY";
    case MasterEventKind::kDriveFault:
      return "drive fault";
    case MasterEventKind::kTpdoMissing:
      return "TPDO missing";
    case MasterEventKind::kHeartbeatLost:
      return "heartbeat lost";
    case MasterEventKind::kQuickStopAll:
      return "quick stop all";
    case MasterEventKind::kRecovery:
      return "recovery";
    case MasterEventKind::kShutdown:
      return "shutdown";
    case MasterEventKind::kNmtStop:
      return "NMT stop";
    case MasterEventKind::kNodeIsolated:
      return "node isolated (degraded)";
  }
  return "?";
}

Master::Master(const MasterConfig& config) : cfg_(config) {
  if (cfg_.nodes.empty() || cfg_.nodes.size() > kMaxNodes)
    throw std::invalid_argument("master: need 1.." + std::to_string(kMaxNodes) + " nodes");
  num_nodes_ = static_cast<int>(cfg_.nodes.size());
  tpdo_len_ = cfg_.compact_pdos ? 12 : 9;
  for (int i = 0; i < num_nodes_; ++i) {
    uint8_t id = cfg_.nodes[i].node_id;
    if (id < 1 || id > 127 || id == cfg_.master_node_id)
      throw std::invalid_argument("master: bad node-ID " + std::to_string(id));
    for (int j = 0; j < i; ++j)
      if (cfg_.nodes[j].node_id == id)
        throw std::invalid_argument("master: duplicate node-ID " + std::to_string(id));
    nodes_[i].cfg = cfg_.nodes[i];
    node_index_[id] = static_cast<int8_t>(i);
    nodes_[i].sdo.SetServer(id);
    nodes_[i].sdo.timeout_us = cfg_.sdo_timeout_us;
    // RPDO1: compact 6040,6071 (4 bytes); else 6040, 607A, 60FF, 6071, 6072, 6060 (15 bytes, FD 16)
    // with 0x6060 = 10 (CST) and 0x607A, 0x60FF = 0. SendRpdo fills in the rest.
    const uint8_t zeros[16] = {};
    nodes_[i].rpdo =
        MakeFrame(static_cast<uint16_t>(0x200 + id), zeros, cfg_.compact_pdos ? 4 : 15);
    if (!cfg_.compact_pdos) nodes_[i].rpdo.data[14] = 10;
  }
  if (cfg_.cycle_period_us == 0) throw std::invalid_argument("master: cycle period must be > 0");
  BuildSteps();
}

void Master::BuildSteps() {
  auto w = [&](uint16_t i, uint8_t s, uint8_t len, uint32_t v, bool rel = false) {
    steps_.push_back({i, s, len, v, rel});
  };
  if (cfg_.compact_pdos) {
    w(0x1400, 1, 4, 0x80000200, true);  // RPDO1 invalid while remapping
    w(0x1600, 0, 1, 0);
    w(0x1600, 1, 4, PdoMapEntry(0x6040, 0, 16));
    w(0x1600, 2, 4, PdoMapEntry(0x6071, 0, 16));
    w(0x1600, 0, 1, 2);
    w(0x1400, 2, 1, 1);
    w(0x1400, 1, 4, 0x200, true);
    w(0x1401, 1, 4, 0x80000300, true);
    w(0x1800, 1, 4, 0x80000180, true);
    w(0x1A00, 0, 1, 0);
    w(0x1A00, 1, 4, PdoMapEntry(0x6041, 0, 16));
    w(0x1A00, 2, 4, PdoMapEntry(0x6064, 0, 32));
    w(0x1A00, 3, 4, PdoMapEntry(0x606C, 0, 32));
    w(0x1A00, 4, 4, PdoMapEntry(0x6077, 0, 16));
    w(0x1A00, 0, 1, 4);
    w(0x1800, 2, 1, 1);
    w(0x1800, 1, 4, 0x180, true);
    w(0x1801, 1, 4, 0x80000280, true);
  }
  w(0x1006, 0, 4, cfg_.cycle_period_us);
  w(0x1017, 0, 2, cfg_.drive_heartbeat_ms);
  w(0x1016, 1, 4,
    (static_cast<uint32_t>(cfg_.master_node_id) << 16) | cfg_.master_heartbeat_timeout_ms);
  w(0x6060, 0, 1, 10);  // cyclic synchronous torque
  w(0x6072, 0, 2, cfg_.max_torque_per_mille);
  w(0x605A, 0, 2, static_cast<uint16_t>(cfg_.quick_stop_option));
  if (cfg_.cycle_period_us % 100 == 0 && cfg_.cycle_period_us / 100 <= 255) {
    w(0x60C2, 1, 1, cfg_.cycle_period_us / 100);
    w(0x60C2, 2, 1, static_cast<uint8_t>(-4));
  }
}

void Master::Log(uint8_t node, MasterEventKind k, uint32_t v) noexcept {
  MasterEvent& e = log_[(log_head_ + log_count_) % kLogSize];
  if (log_count_ == kLogSize)
    log_head_ = (log_head_ + 1) % kLogSize;
  else
    ++log_count_;
  e.cycle = cycle_;
  e.node_id = node;
  e.kind = k;
  e.value = v;
}

int Master::event_count() const noexcept { return log_count_; }
const MasterEvent& Master::event(int i) const noexcept { return log_[(log_head_ + i) % kLogSize]; }
bool Master::HasEvent(MasterEventKind k, uint8_t node_id) const noexcept {
  for (int i = 0; i < log_count_; ++i) {
    const MasterEvent& e = event(i);
    if (e.kind == k && (node_id == 0 || e.node_id == node_id)) return true;
  }
  return false;
}

int Master::Find(uint8_t node_id) const noexcept {
  for (int i = 0; i < num_nodes_; ++i)
    if (nodes_[i].cfg.node_id == node_id) return i;
  return -1;
}

void Master::Start(FrameSink& tx) noexcept {
  for (int i = 0; i < num_nodes_; ++i) {
    Node& n = nodes_[i];
    MasterNodeConfig c = n.cfg;
    uint32_t to = n.sdo.timeout_us;
    n.sdo.Reset();
    n.phase = NodePhase::kWaitBootUp;
    n.step = 0;
    n.phase_us = 0;
    n.hb_since_us = 0;
    n.hb_seen = n.hb_lost = false;
    n.tpdo_this_cycle = false;
    n.missed = 0;
    n.have_pos = false;
    n.controlword = 0;
    n.target_torque = 0;
    n.emcy_pending = false;
    n.fault_reported = false;
    n.isolated = false;
    n.fb = MasterNodeFeedback{};
    n.cfg = c;
    n.sdo.timeout_us = to;
  }
  error_[0] = 0;
  sync_on_ = false;
  sync_counter_ = 0;
  enable_ = true;
  saw_disable_in_safe_ = false;
  isolated_mask_ = 0;
  cycle_ = 0;  // a restart is a fresh boot: cycle count and heartbeat timer from zero
  hb_us_ = 0;
  state_ = MasterState::kBooting;
  tx.Send(MakeNmtFrame(NmtCommand::kResetCommunication, 0));
}

void Master::OnFrame(const Frame& f, FrameSink& tx) noexcept {
  if ((f.can_id & 0xE0000000u) || !IsValidLength(f.len, f.is_fd())) {
    ++ignored_;
    return;
  }
  const uint16_t id = f.cob_id();
  // TPDO1 first: the cyclic traffic (the ranges below are disjoint, so the order changes nothing).
  if (id >= 0x181 && id <= 0x1FF) {         // TPDO1
    const int i = node_index_[id - 0x180];  // Find(id - 0x180), by table
    if (i < 0) return;
    Node& n = nodes_[i];
    if (f.len < tpdo_len_) {
      ++ignored_;
      return;
    }
    n.fb.statusword = GetU16(f.data);
    int32_t raw = static_cast<int32_t>(GetU32(f.data + 2));
    if (!n.have_pos) {
      n.fb.position_counts = raw;
      n.have_pos = true;
    } else {
      n.fb.position_counts +=
          static_cast<int32_t>(static_cast<uint32_t>(raw) - static_cast<uint32_t>(n.last_raw_pos));
    }
    n.last_raw_pos = raw;
    if (cfg_.compact_pdos) {
      n.fb.velocity_counts_per_s = static_cast<int32_t>(GetU32(f.data + 6));
      n.fb.torque_actual_per_mille = static_cast<int16_t>(GetU16(f.data + 10));
    } else {
      n.fb.torque_actual_per_mille = static_cast<int16_t>(GetU16(f.data + 6));
    }
    n.tpdo_this_cycle = true;
    return;
  }
  OnOtherFrame(f, tx);
}

// Out of line (issue 13): OnFrame's TPDO path then saves fewer registers.
void Master::OnOtherFrame(const Frame& f, FrameSink& tx) noexcept {
  const uint16_t id = f.cob_id();
  uint8_t hb_node;
  NmtState hb_state;
  if (DecodeHeartbeat(f, &hb_node, &hb_state)) {
    int i = Find(hb_node);
    if (i < 0) return;
    Node& n = nodes_[i];
    if (hb_state == NmtState::kInitialising) {
      Log(hb_node, MasterEventKind::kBootUp, 0);
      if (n.phase == NodePhase::kWaitBootUp) {
        n.phase = NodePhase::kIdentity;
        n.step = 0;
        n.sdo.Reset();
      } else if (state_ == MasterState::kOperational && !n.isolated) {
        // (An isolated node that boots again stays out of service.)
        EnterSafeStop("unexpected boot-up (node reset)", hb_node, 0);
      }
    }
    n.hb_since_us = 0;
    n.hb_seen = true;
    n.hb_lost = false;
    return;
  }
  EmcyMessage em;
  if (DecodeEmcy(f, &em)) {
    int i = Find(em.node_id);
    if (i < 0) return;
    Log(em.node_id, MasterEventKind::kEmcy, em.code);
    if (em.code != 0) {
      nodes_[i].emcy_pending = true;
      nodes_[i].emcy_code = em.code;
    }
    return;
  }
  if (id >= 0x581 && id <= 0x5FF) {
    int i = Find(static_cast<uint8_t>(id - 0x580));
    if (i >= 0) nodes_[i].sdo.OnFrame(f, tx);
    return;
  }
}

void Master::RunBootStep(Node& n, FrameSink& tx) noexcept {
  const uint8_t id = n.cfg.node_id;
  if (n.sdo.busy()) return;
  SdoClient::Status st = n.sdo.status();
  if (st == SdoClient::Status::kAborted || st == SdoClient::Status::kTimeout) {
    uint16_t idx = 0x1018;
    uint8_t sub = static_cast<uint8_t>(n.step + 1);
    if (n.phase == NodePhase::kConfigure && n.step < static_cast<int>(steps_.size())) {
      idx = steps_[n.step].index;
      sub = steps_[n.step].sub;
    } else if (n.step == 3) {
      idx = 0x6076;
      sub = 0;
    }
    n.phase = NodePhase::kFailed;
    std::snprintf(error_, sizeof(error_), "node %u: SDO %s on 0x%04X:%u: 0x%08X (%s)", id,
                  st == SdoClient::Status::kTimeout ? "timeout" : "abort", idx, sub,
                  n.sdo.abort_code(), SdoAbortText(n.sdo.abort_code()));
    Log(id, MasterEventKind::kSdoFailed, n.sdo.abort_code());
    state_ = MasterState::kFailed;
    return;
  }
  if (n.phase == NodePhase::kIdentity) {
    static constexpr uint16_t kIdx[4] = {0x1018, 0x1018, 0x1018, 0x6076};
    static constexpr uint8_t kSub[4] = {1, 2, 3, 0};
    if (st == SdoClient::Status::kDone && n.step < 4) {
      uint32_t v = n.sdo.value_u32();
      if (n.step < 3) {
        n.identity[n.step] = v;
      } else {
        n.rated_mNm = v == 0 ? 5000 : v;
        n.rated_Nm = n.rated_mNm * 1e-3;
      }
      ++n.step;
      n.sdo.Reset();
    }
    if (n.step < 4) {
      n.sdo.StartUpload(kIdx[n.step], kSub[n.step], tx);
      return;
    }
    const MasterNodeConfig& c = n.cfg;
    if (n.identity[0] != c.vendor_id || n.identity[1] != c.product_code ||
        (c.revision != 0 && n.identity[2] != c.revision)) {
      std::snprintf(error_, sizeof(error_),
                    "node %u: identity mismatch (0x1018: vendor 0x%08X product 0x%08X revision "
                    "0x%08X; expected vendor 0x%08X product 0x%08X revision 0x%08X): not enabled",
                    id, n.identity[0], n.identity[1], n.identity[2], c.vendor_id, c.product_code,
                    c.revision);
      Log(id, MasterEventKind::kIdentityMismatch, n.identity[1]);
      n.phase = NodePhase::kFailed;
      state_ = MasterState::kFailed;
      return;
    }
    Log(id, MasterEventKind::kIdentityOk, n.identity[1]);
    n.phase = NodePhase::kConfigure;
    n.step = 0;
    n.sdo.Reset();
    st = SdoClient::Status::kIdle;
  }
  if (n.phase == NodePhase::kConfigure) {
    if (st == SdoClient::Status::kDone) {
      ++n.step;
      n.sdo.Reset();
    }
    if (n.step < static_cast<int>(steps_.size())) {
      const SdoStep& s = steps_[n.step];
      n.sdo.StartDownloadU32(s.index, s.sub, s.value + (s.add_node ? id : 0), s.len, tx);
      return;
    }
    Log(id, MasterEventKind::kConfigured, 0);
    n.phase = NodePhase::kReadyToStart;
  }
}

void Master::Walk402(Node& n) noexcept {
  const uint16_t sw = n.fb.statusword;
  switch (cia402::StateFromStatusword(sw)) {
    case State::kFault:
      n.controlword = (n.controlword & cia402::kCwFaultReset) ? 0x0000 : cia402::kCmdFaultReset;
      break;
    case State::kSwitchOnDisabled:
      n.controlword = cia402::kCmdShutdown;
      break;
    case State::kReadyToSwitchOn:
      n.controlword = cia402::kCmdSwitchOn;
      break;
    case State::kSwitchedOn:
      n.controlword = cia402::kCmdEnableOperation;
      break;
    case State::kOperationEnabled:
      n.controlword = cia402::kCmdEnableOperation;
      if (n.phase != NodePhase::kEnabled) {
        n.phase = NodePhase::kEnabled;
        Log(n.cfg.node_id, MasterEventKind::kEnabled, sw);
      }
      break;
    case State::kQuickStopActive:
      n.controlword = cia402::kCmdDisableVoltage;
      break;
    default:
      n.controlword = 0;
      break;
  }
}

void Master::EnterSafeStop(const char* why, uint8_t node, uint32_t value) noexcept {
  if (state_ == MasterState::kSafeStop) return;
  std::snprintf(error_, sizeof(error_), "node %u: %s (0x%X): quick stop of all drives", node, why,
                value);
  state_ = MasterState::kSafeStop;
  saw_disable_in_safe_ = false;
  Log(node, MasterEventKind::kQuickStopAll, value);
  for (int i = 0; i < num_nodes_; ++i) {
    nodes_[i].controlword = cia402::kCmdQuickStop;
    nodes_[i].target_torque = 0;
  }
}

void Master::IsolateOrStop(int i, const char* why, uint32_t value) noexcept {
  Node& n = nodes_[i];
  if (!cfg_.degraded_on_drive_fault) return EnterSafeStop(why, n.cfg.node_id, value);
  if (n.isolated) return;
  int count = 1;
  for (int j = 0; j < num_nodes_; ++j) count += nodes_[j].isolated ? 1 : 0;
  if (count > cfg_.max_isolated_nodes) return EnterSafeStop(why, n.cfg.node_id, value);
  n.isolated = true;
  isolated_mask_ |= 1u << i;
  n.controlword = cia402::kCmdDisableVoltage;
  n.target_torque = 0;
  n.fb.fault = true;
  Log(n.cfg.node_id, MasterEventKind::kNodeIsolated, value);
  std::snprintf(error_, sizeof(error_), "node %u: %s (0x%X): degraded, node isolated",
                n.cfg.node_id, why, value);
}

void Master::SetCommand(const double* torque, bool enable) noexcept {
  if (state_ == MasterState::kOperational && isolated_mask_ != 0 && !enable) {
    EnterSafeStop("degraded: the controller cannot hold with the remaining drives", 0,
                  isolated_mask_);
  }
  if (state_ == MasterState::kSafeStop) {
    if (!enable) saw_disable_in_safe_ = true;
    if (enable && saw_disable_in_safe_) {  // the controller acknowledged: try to recover
      Log(0, MasterEventKind::kRecovery, 0);
      error_[0] = 0;
      state_ = MasterState::kBooting;
      for (int i = 0; i < num_nodes_; ++i) {
        Node& n = nodes_[i];
        n.phase = NodePhase::kEnabling;
        n.phase_us = 0;
        n.emcy_pending = false;
        n.fault_reported = false;
        n.missed = 0;
        n.isolated = false;
      }
      isolated_mask_ = 0;
    }
    enable_ = enable;
    return;
  }
  enable_ = enable;
  for (int i = 0; i < num_nodes_; ++i) {
    Node& n = nodes_[i];
    double pm = torque[i] / n.rated_Nm * 1000.0;  // rated_Nm = rated_mNm * 1e-3
    if (!std::isfinite(pm)) pm = 0;
    n.target_torque =
        n.isolated ? 0 : static_cast<int16_t>(RoundClampedToInt(pm, -32767.0, 32767.0));
  }
}

void Master::RequestShutdown() noexcept {
  if (state_ == MasterState::kStopped || state_ == MasterState::kIdle) return;
  Log(0, MasterEventKind::kShutdown, 0);
  state_ = MasterState::kShuttingDown;
  shutdown_cycles_ = 0;
  for (int i = 0; i < num_nodes_; ++i) {
    nodes_[i].controlword = cia402::kCmdShutdown;
    nodes_[i].target_torque = 0;
  }
}

// Inline into BeginCycle (issue 13: a call per node and cycle).
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
inline void Master::SendRpdo(Node& n, FrameSink& tx) noexcept {
  uint8_t* d = n.rpdo.data;  // the constant bytes were set by the constructor
  PutU16(d, n.controlword);
  if (cfg_.compact_pdos) {
    PutU16(d + 2, static_cast<uint16_t>(n.target_torque));
  } else {
    // 6040, 607A, 60FF, 6071, 6072, 6060
    PutU16(d + 10, static_cast<uint16_t>(n.target_torque));
    PutU16(d + 12, cfg_.max_torque_per_mille);
  }
  tx.Send(n.rpdo);
}

void Master::BeginCycle(uint32_t elapsed_us, FrameSink& tx) noexcept {
  ++cycle_;
  if (state_ == MasterState::kIdle || state_ == MasterState::kStopped) return;
  // Own heartbeat.
  hb_us_ += elapsed_us;
  if (cfg_.master_heartbeat_ms && hb_us_ >= cfg_.master_heartbeat_ms * 1000u) {
    hb_us_ = 0;
    uint8_t s = static_cast<uint8_t>(NmtState::kOperational);
    tx.Send(MakeFrame(static_cast<uint16_t>(0x700 + cfg_.master_node_id), &s, 1));
  }
  bool all_ready = true, all_enabled = true;
  // A local: the stores into nodes_ would reload it every node (issue 13).
  const uint64_t hb_timeout_us = cfg_.drive_heartbeat_timeout_ms * 1000u;
  for (int i = 0; i < num_nodes_; ++i) {
    Node& n = nodes_[i];
    n.sdo.Process(elapsed_us, tx);
    n.phase_us += elapsed_us;
    if (n.hb_seen && !n.hb_lost) {
      n.hb_since_us += elapsed_us;
      if (n.hb_since_us > hb_timeout_us) {
        n.hb_lost = true;
        n.fb.fault = true;
        Log(n.cfg.node_id, MasterEventKind::kHeartbeatLost, 0);
        if ((state_ == MasterState::kOperational || state_ == MasterState::kBooting) &&
            !n.isolated)  // an isolated node's silence is already handled
          EnterSafeStop("heartbeat lost", n.cfg.node_id, 0);
      }
    }
    if (state_ == MasterState::kBooting) {
      if (n.phase == NodePhase::kIdentity || n.phase == NodePhase::kConfigure) RunBootStep(n, tx);
      // A node ready to start waits for the others: the slow ones are to blame.
      if (n.phase != NodePhase::kEnabled && n.phase != NodePhase::kReadyToStart &&
          n.phase_us > cfg_.boot_timeout_us && state_ == MasterState::kBooting) {
        static const char* kPhase[] = {
            "waiting for boot-up", "reading identity", "configuring", "ready to start",
            "enabling (402)",      "enabled",          "failed"};
        std::snprintf(error_, sizeof(error_), "node %u: boot timeout (%s, statusword 0x%04X)",
                      n.cfg.node_id, kPhase[static_cast<int>(n.phase)], n.fb.statusword);
        Log(n.cfg.node_id, MasterEventKind::kBootTimeout, static_cast<uint32_t>(n.phase));
        state_ = MasterState::kFailed;
      }
    }
    all_ready &= n.phase == NodePhase::kReadyToStart || n.phase == NodePhase::kEnabling ||
                 n.phase == NodePhase::kEnabled;
    all_enabled &= n.phase == NodePhase::kEnabled;
  }
  if (state_ == MasterState::kBooting && all_ready && !sync_on_) {
    tx.Send(MakeNmtFrame(NmtCommand::kStart, 0));
    for (int i = 0; i < num_nodes_; ++i) {
      nodes_[i].phase = NodePhase::kEnabling;
      nodes_[i].controlword = 0;
      Log(nodes_[i].cfg.node_id, MasterEventKind::kNmtStart, 0);
    }
    sync_on_ = true;
  }
  if (state_ == MasterState::kBooting && all_enabled && sync_on_)
    state_ = MasterState::kOperational;
  if (state_ == MasterState::kOperational) {
    // Operational implies sync_on_ (set before it, cleared only by Start and the shutdown, which
    // leave it): the TPDO flags of the cycle are cleared in the same loop (issue 13).
    const uint16_t cw = enable_ ? cia402::kCmdEnableOperation : cia402::kCmdDisableOperation;
    for (int i = 0; i < num_nodes_; ++i) {
      Node& n = nodes_[i];
      n.controlword = n.isolated ? uint16_t{cia402::kCmdDisableVoltage} : cw;
      n.tpdo_this_cycle = false;
    }
  } else {
    if (state_ == MasterState::kShuttingDown) {
      bool all_off = true;
      for (int i = 0; i < num_nodes_; ++i) {
        State s = cia402::StateFromStatusword(nodes_[i].fb.statusword);
        all_off &= s != State::kOperationEnabled && s != State::kQuickStopActive &&
                   s != State::kSwitchedOn;
      }
      if ((all_off && shutdown_cycles_ > 0) || ++shutdown_cycles_ > 200) {
        tx.Send(MakeNmtFrame(NmtCommand::kStop, 0));
        Log(0, MasterEventKind::kNmtStop, 0);
        state_ = MasterState::kStopped;
        sync_on_ = false;
        return;
      }
      ++shutdown_cycles_;
    }
    if (!sync_on_ || state_ == MasterState::kFailed) return;
    for (int i = 0; i < num_nodes_; ++i) nodes_[i].tpdo_this_cycle = false;
  }
  if (!cfg_.rpdo_before_sync) tx.Send(kSyncFrame);  // SYNC (no counter)
  for (int i = 0; i < num_nodes_; ++i) SendRpdo(nodes_[i], tx);
  if (cfg_.rpdo_before_sync) tx.Send(kSyncFrame);
}

void Master::EndCycle() noexcept {
  if (!sync_on_) return;
  // A local: the stores into nodes_ (int missed) would reload it every node (issue 13).
  const int max_missed = cfg_.max_missed_tpdo_cycles;
  for (int i = 0; i < num_nodes_; ++i) {
    Node& n = nodes_[i];
    const uint8_t id = n.cfg.node_id;
    n.fb.fresh = n.tpdo_this_cycle;
    if (n.tpdo_this_cycle)
      n.missed = 0;
    else
      ++n.missed;
    const bool drive_fault = (n.fb.statusword & cia402::kSwFault) != 0 && n.have_pos;
    if (state_ == MasterState::kBooting && n.phase == NodePhase::kEnabling && n.tpdo_this_cycle)
      Walk402(n);
    // | of the four: the same value as ||, without a branch per term (issue 13).
    n.fb.fault = drive_fault | n.hb_lost | (n.missed > max_missed) | n.isolated;
    if (state_ != MasterState::kOperational || n.isolated) {
      n.emcy_pending = false;
      continue;
    }
    if (n.missed > max_missed) {
      Log(id, MasterEventKind::kTpdoMissing, static_cast<uint32_t>(n.missed));
      IsolateOrStop(i, "TPDO missing", static_cast<uint32_t>(n.missed));
    } else if (drive_fault && !n.fault_reported) {
      n.fault_reported = true;
      Log(id, MasterEventKind::kDriveFault, n.fb.statusword);
      IsolateOrStop(i, "drive fault", n.fb.statusword);
    } else if (n.emcy_pending) {
      n.emcy_pending = false;
      IsolateOrStop(i, "EMCY", n.emcy_code);
    }
  }
}

}  // namespace rapr::drives
