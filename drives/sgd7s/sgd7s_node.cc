#include "drives/sgd7s/sgd7s_node.h"

#include "drives/fast_math.h"

#include <cmath>
#include <cstring>
#include <stdexcept>

namespace rapr::drives {

using namespace rapr::canopen;
using cia402::State;

namespace {

uint32_t ModeHook(void*, const OdEntry&, const uint8_t* d, size_t) {
  int8_t m = static_cast<int8_t>(d[0]);
  return (m == 0 || m == 8 || m == 9 || m == 10) ? kAbortNone : kAbortValueRange;
}
uint32_t QuickStopHook(void*, const OdEntry&, const uint8_t* d, size_t) {
  return cia402::IsValidQuickStopOption(static_cast<int16_t>(GetU16(d))) ? kAbortNone
                                                                         : kAbortValueRange;
}
uint32_t HistoryHook(void*, const OdEntry&, const uint8_t* d, size_t) {
  return d[0] == 0 ? kAbortNone : kAbortValueRange;  // only 0 (clear) may be written
}
uint32_t SyncCobHook(void*, const OdEntry&, const uint8_t* d, size_t) {
  uint32_t v = GetU32(d);
  if (v & 0x60000000u) return kAbortValueRange;  // no SYNC producer, no 29-bit
  return kAbortNone;
}
uint32_t SyncOverflowHook(void* ctx, const OdEntry&, const uint8_t* d, size_t) {
  auto* s = static_cast<SyncConsumer*>(ctx);
  if (s->period_us != 0) return kAbortDeviceState;  // CiA 301: only while 0x1006 is 0
  if (d[0] == 1 || d[0] > 240) return kAbortValueRange;
  return kAbortNone;
}
uint32_t EmcyCobHook(void*, const OdEntry&, const uint8_t* d, size_t) {
  return (GetU32(d) & 0x20000000u) ? kAbortValueRange : kAbortNone;
}

constexpr const char* kDeviceName = "SGD7S emulated (rapr-bench)";

// Communication conditions behind 0x1001 bit 4 (each cleared when its cause has gone).
enum CommCondition : uint8_t {
  kCommPdoShort = 0x01,     ///< 0x8210: until an RPDO of the right length
  kCommPdoLong = 0x02,      ///< 0x8220: until an RPDO of the right length
  kCommSyncLength = 0x04,   ///< 0x8240: until a SYNC of the right length
  kCommRpdoTimeout = 0x08,  ///< 0x8250: until the RPDO comes again
  kCommSyncLost = 0x10,     ///< 0x8100 (EMCY only, no fault): until SYNC comes again
  kCommHeartbeat = 0x20,    ///< 0x8130 (EMCY only, no fault): until the heartbeat is back
};

}  // namespace

const char* PdoProfileName(PdoProfile p) noexcept {
  return p == PdoProfile::kClassic ? "classic" : "fd";
}

bool ParsePdoProfile(const char* name, PdoProfile* out) noexcept {
  if (std::strcmp(name, "fd") == 0) {
    *out = PdoProfile::kFd;
    return true;
  }
  if (std::strcmp(name, "classic") == 0) {
    *out = PdoProfile::kClassic;
    return true;
  }
  return false;
}

Sgd7sNode::Sgd7sNode(uint8_t node_id, const Sgd7sConfig& config)
    : node_id_(node_id), cfg_(config), nmt_(node_id), sdo_(&od_, node_id), motor_(config.motor) {
  if (node_id < 1 || node_id > 127) throw std::logic_error("sgd7s: node-ID must be 1..127");
  BuildOd();
  sdo_.SetWrittenCallback(&Sgd7sNode::Written, this);
  sync_.missing_tolerated = cfg_.sync_missing_tolerated;
  PowerOn();
  RebuildPlan();
}

void Sgd7sNode::BuildOd() {
  const uint8_t n = node_id_;
  ObjectDictionary& o = od_;
  o.AddVar(0x1000, "Device type", DataType::kUint32, Access::kConst, &device_type_, false,
           cfg_.identity.device_type);
  o.AddVar(0x1001, "Error register", DataType::kUint8, Access::kRO, &emcy_.error_register, true);
  o.BeginObject(0x1003, ObjectType::kArray, "Pre-defined error field");
  o.AddEntry(0, "Number of errors", DataType::kUint8, Access::kRW, &emcy_.history_count).hook =
      HistoryHook;
  static const char* kErrNames[8] = {"Standard error field 1", "Standard error field 2",
                                     "Standard error field 3", "Standard error field 4",
                                     "Standard error field 5", "Standard error field 6",
                                     "Standard error field 7", "Standard error field 8"};
  for (int i = 0; i < 8; ++i)
    o.AddEntry(static_cast<uint8_t>(i + 1), kErrNames[i], DataType::kUint32, Access::kRO,
               &emcy_.history[i]);
  o.AddVar(0x1005, "COB-ID SYNC message", DataType::kUint32, Access::kRW, &sync_.cob_id, false,
           0x80)
      .hook = SyncCobHook;
  o.AddVar(0x1006, "Communication cycle period", DataType::kUint32, Access::kRW, &sync_.period_us);
  o.BeginObject(0x1008, ObjectType::kVar, "Manufacturer device name");
  o.AddString(0, "Manufacturer device name", DataType::kVisibleString, Access::kConst, device_name_,
              sizeof(device_name_), &device_name_len_, kDeviceName);
  o.BeginObject(0x1009, ObjectType::kVar, "Manufacturer hardware version");
  o.AddString(0, "Manufacturer hardware version", DataType::kVisibleString, Access::kConst,
              hw_version_, sizeof(hw_version_), &hw_version_len_, "emulated");
  o.BeginObject(0x100A, ObjectType::kVar, "Manufacturer software version");
  o.AddString(0, "Manufacturer software version", DataType::kVisibleString, Access::kConst,
              sw_version_, sizeof(sw_version_), &sw_version_len_, "rapr-bench 0.1");
  OdEntry& ec = o.AddVar(0x1014, "COB-ID EMCY", DataType::kUint32, Access::kRW, &emcy_.cob_id,
                         false, 0x80 + n);
  ec.hook = EmcyCobHook;
  ec.node_id_relative = true;
  o.BeginObject(0x1016, ObjectType::kArray, "Consumer heartbeat time");
  o.AddEntry(0, "Highest sub-index supported", DataType::kUint8, Access::kConst,
             &hb_consumer_count_, false, 4);
  static const char* kHbNames[4] = {"Consumer heartbeat time 1", "Consumer heartbeat time 2",
                                    "Consumer heartbeat time 3", "Consumer heartbeat time 4"};
  for (int i = 0; i < 4; ++i)
    o.AddEntry(static_cast<uint8_t>(i + 1), kHbNames[i], DataType::kUint32, Access::kRW,
               &hb_consumer_.entries[i]);
  o.AddVar(0x1017, "Producer heartbeat time", DataType::kUint16, Access::kRW,
           &hb_producer_.period_ms);
  o.BeginObject(0x1018, ObjectType::kRecord, "Identity object");
  o.AddEntry(0, "Highest sub-index supported", DataType::kUint8, Access::kConst, &identity_count_,
             false, 4);
  o.AddEntry(1, "Vendor-ID", DataType::kUint32, Access::kRO, &vendor_, false,
             cfg_.identity.vendor_id);
  o.AddEntry(2, "Product code", DataType::kUint32, Access::kRO, &product_, false,
             cfg_.identity.product_code);
  o.AddEntry(3, "Revision number", DataType::kUint32, Access::kRO, &revision_, false,
             cfg_.identity.revision);
  o.AddEntry(4, "Serial number", DataType::kUint32, Access::kRO, &serial_, false,
             cfg_.identity.serial_base + n);
  OdEntry& so = o.AddVar(0x1019, "Synchronous counter overflow value", DataType::kUint8,
                         Access::kRW, &sync_.counter_overflow);
  so.hook = SyncOverflowHook;
  so.hook_ctx = &sync_;

  // PDOs: defaults after the real drive (README.md).
  for (uint8_t i = 0; i < 4; ++i) {
    rpdo_[i].number = i;
    rpdo_[i].nmt = &nmt_cache_;
    tpdo_[i].number = i;
    tpdo_[i].nmt = &nmt_cache_;
    rpdo_[i].cob_id = DefaultRpdoCobId(i, n) | (i == 0 ? 0 : kCobIdInvalid);
    tpdo_[i].cob_id = DefaultTpdoCobId(i, n) | (i == 0 ? 0 : kCobIdInvalid);
  }
  if (cfg_.pdo_profile == PdoProfile::kClassic) {
    // Every default PDO fits a classic 8-byte frame; the mode (0x6060) is set over SDO.
    rpdo_[1].cob_id = DefaultRpdoCobId(1, n);
    rpdo_[2].cob_id = DefaultRpdoCobId(2, n);
    rpdo_[0].map = {PdoMapEntry(0x6040, 0, 16), PdoMapEntry(0x6071, 0, 16)};
    rpdo_[0].map_count = 2;
    rpdo_[1].map = {PdoMapEntry(0x6040, 0, 16), PdoMapEntry(0x607A, 0, 32)};
    rpdo_[1].map_count = 2;
    rpdo_[2].map = {PdoMapEntry(0x6040, 0, 16), PdoMapEntry(0x60FF, 0, 32)};
    rpdo_[2].map_count = 2;
    tpdo_[0].map = {PdoMapEntry(0x6041, 0, 16), PdoMapEntry(0x6064, 0, 32),
                    PdoMapEntry(0x6077, 0, 16)};
    tpdo_[0].map_count = 3;
    tpdo_[1].map = {PdoMapEntry(0x6041, 0, 16), PdoMapEntry(0x606C, 0, 32)};
    tpdo_[1].map_count = 2;
  } else {
    rpdo_[0].map = {PdoMapEntry(0x6040, 0, 16), PdoMapEntry(0x607A, 0, 32),
                    PdoMapEntry(0x60FF, 0, 32), PdoMapEntry(0x6071, 0, 16),
                    PdoMapEntry(0x6072, 0, 16), PdoMapEntry(0x6060, 0, 8)};
    rpdo_[0].map_count = 6;
    rpdo_[1].map = {PdoMapEntry(0x6040, 0, 16), PdoMapEntry(0x6071, 0, 16)};
    rpdo_[1].map_count = 2;
    tpdo_[0].map = {PdoMapEntry(0x6041, 0, 16), PdoMapEntry(0x6064, 0, 32),
                    PdoMapEntry(0x6077, 0, 16), PdoMapEntry(0x6061, 0, 8)};
    tpdo_[0].map_count = 4;
    tpdo_[1].map = {PdoMapEntry(0x6041, 0, 16), PdoMapEntry(0x6064, 0, 32),
                    PdoMapEntry(0x606C, 0, 32), PdoMapEntry(0x6077, 0, 16)};
    tpdo_[1].map_count = 4;
  }
  for (auto& p : rpdo_) p.Register(o, n);
  for (auto& p : tpdo_) p.Register(o, n);

  // Manufacturer-specific.
  o.BeginObject(0x2000, ObjectType::kVar, "User label");
  o.AddString(0, "User label", DataType::kVisibleString, Access::kRW, user_label_,
              sizeof(user_label_), &user_label_len_, "");
  o.AddVar(0x2F00, "Emulator fault injection", DataType::kUint16, Access::kWO, &inject_);

  // CiA 402.
  o.AddVar(0x603F, "Error code", DataType::kUint16, Access::kRO, &error_code_, true);
  o.AddVar(0x6040, "Controlword", DataType::kUint16, Access::kRW, &controlword_, true);
  o.AddVar(0x6041, "Statusword", DataType::kUint16, Access::kRO, &statusword_, true);
  o.AddVar(0x605A, "Quick stop option code", DataType::kInt16, Access::kRW, &quick_stop_option_,
           false, cia402::kQsQuickStopRamp)
      .hook = QuickStopHook;
  o.AddVar(0x6060, "Modes of operation", DataType::kInt8, Access::kRW, &mode_, true, 0).hook =
      ModeHook;
  o.AddVar(0x6061, "Modes of operation display", DataType::kInt8, Access::kRO, &mode_display_,
           true);
  o.AddVar(0x6064, "Position actual value", DataType::kInt32, Access::kRO, &position_actual_, true);
  o.AddVar(0x6065, "Following error window", DataType::kUint32, Access::kRW, &following_window_,
           false, 1 << 20);
  o.AddVar(0x606C, "Velocity actual value", DataType::kInt32, Access::kRO, &velocity_actual_, true);
  o.AddVar(0x6071, "Target torque", DataType::kInt16, Access::kRW, &target_torque_, true);
  OdEntry& mt = o.AddVar(0x6072, "Max torque", DataType::kUint16, Access::kRW, &max_torque_, true,
                         static_cast<int64_t>(std::lround(1000.0 * cfg_.motor.peak_torque_Nm /
                                                          cfg_.motor.rated_torque_Nm)));
  mt.has_range = true;
  mt.low = 0;
  mt.high = 10000;
  o.AddVar(0x6074, "Torque demand", DataType::kInt16, Access::kRO, &torque_demand_, true);
  o.AddVar(0x6076, "Motor rated torque", DataType::kUint32, Access::kRO, &rated_torque_mNm_, false,
           std::lround(cfg_.motor.rated_torque_Nm * 1000.0));
  o.AddVar(0x6077, "Torque actual value", DataType::kInt16, Access::kRO, &torque_actual_, true);
  o.AddVar(0x607A, "Target position", DataType::kInt32, Access::kRW, &target_position_, true);
  o.AddVar(0x6085, "Quick stop deceleration", DataType::kUint32, Access::kRW, &quick_stop_decel_,
           false, 100000000);
  o.AddVar(0x60B2, "Torque offset", DataType::kInt16, Access::kRW, &torque_offset_, true);
  o.BeginObject(0x60C2, ObjectType::kRecord, "Interpolation time period");
  o.AddEntry(0, "Highest sub-index supported", DataType::kUint8, Access::kConst, &interp_count_,
             false, 2);
  o.AddEntry(1, "Interpolation time period value", DataType::kUint8, Access::kRW, &interp_period_,
             false, 5);
  OdEntry& ii = o.AddEntry(2, "Interpolation time index", DataType::kInt8, Access::kRW,
                           &interp_index_, false, -4);
  ii.has_range = true;
  ii.low = -6;
  ii.high = -3;
  o.AddVar(0x60FF, "Target velocity", DataType::kInt32, Access::kRW, &target_velocity_, true);
  o.AddVar(0x6502, "Supported drive modes", DataType::kUint32, Access::kRO, &supported_modes_,
           false, 0x00000380);
  o.Finish();
}

void Sgd7sNode::Written(void* ctx, uint16_t index, uint8_t) {
  auto* self = static_cast<Sgd7sNode*>(ctx);
  ++*self->epoch_;  // COB-IDs (0x1005, 0x14xx, ...) may have changed: WantsFrame
  if (index >= 0x1400 && index <= 0x1403) self->rpdo_[index - 0x1400].Rebuild();
  if (index >= 0x1600 && index <= 0x1603) self->rpdo_[index - 0x1600].Rebuild();
  if (index >= 0x1800 && index <= 0x1803) self->tpdo_[index - 0x1800].Rebuild();
  if (index >= 0x1A00 && index <= 0x1A03) self->tpdo_[index - 0x1A00].Rebuild();
  if (index == 0x1016) self->hb_consumer_.Reset();
  if (index == 0x1003) self->emcy_.history.fill(0);
  if (index == 0x2F00 && self->inject_ != 0) self->InjectFault(self->inject_);
}

void Sgd7sNode::ResetCommunication() noexcept {
  ++*epoch_;
  od_.RestoreDefaults(0x1000, 0x1FFF);
  sdo_.Reset();
  sync_.Reset();
  uint8_t keep = fault_reg_;
  emcy_.Reset();
  emcy_.error_register = keep;
  comm_conditions_ = 0;  // the communication objects restart
  hb_producer_.Reset();
  hb_consumer_.Reset();
  hb_lost_ = false;
  for (auto& p : rpdo_) p.Rebuild();
  for (auto& p : tpdo_) {
    p.Rebuild();
    p.ResetCounter();
  }
  tpdo_due_ = false;
}

void Sgd7sNode::ResetApplication() noexcept {
  ++*epoch_;
  od_.RestoreDefaults(0x2000, 0xFFFF);
  sm_.PowerOn();
  pending_fault_ = 0;
  injected_fault_ = 0;
  fault_reg_ = 0;
  error_code_ = 0;
  vel_integral_ = 0;
  applied_torque_Nm_ = 0;
  last_transition_ = 0;
  motor_.ResetTorque();  // the thermal state is physical and survives an NMT reset
}

void Sgd7sNode::PowerOn() noexcept {
  nmt_.PowerOn();
  ResetApplication();
  motor_.Reset();
  ResetCommunication();
  emcy_.history_count = 0;
  emcy_.history.fill(0);
  nmt_cache_ = nmt_.state();
  UpdateStatusword();
}

void Sgd7sNode::RebuildPlan() noexcept {
  plan_ = PdoPlan{};
  for (int i = 0; i < 4; ++i) {
    const uint8_t bit = static_cast<uint8_t>(1u << i);
    const Rpdo& r = rpdo_[static_cast<size_t>(i)];
    const Tpdo& t = tpdo_[static_cast<size_t>(i)];
    if (r.valid()) plan_.rpdo_valid |= bit;
    if (r.valid() && r.event_timer_ms != 0) plan_.rpdo_deadline |= bit;
    if (t.valid() && t.synchronous()) plan_.tpdo_sync |= bit;
    if (t.valid() && !t.synchronous() && t.event_timer_ms != 0) plan_.tpdo_timer |= bit;
  }
  plan_epoch_ = *epoch_;
}

uint32_t Sgd7sNode::ignored_frames() const noexcept {
  return nmt_.ignored_frames() + sdo_.ignored_frames() + malformed_;
}

bool Sgd7sNode::WantsFrame(const Frame& f) const noexcept {
  if ((f.can_id & 0xE0000000u) || !IsValidLength(f.len, f.is_fd())) return true;  // counted
  const uint16_t id = f.cob_id();
  if (id == 0x000 || id == sdo_.rx_cob_id() || sync_.Matches(f)) return true;
  // Heartbeats of the nodes the consumer monitors (0x1016); the others change nothing in OnFrame
  // (HeartbeatConsumer::OnHeartbeat matches no entry; no RPDO can sit at 0x7xx).
  if (id > 0x700 && id <= 0x77F) return hb_consumer_.Monitors(static_cast<uint8_t>(id - 0x700));
  for (const auto& p : rpdo_)
    if (p.valid() && p.cob() == id) return true;
  return false;
}

void Sgd7sNode::OnFrame(const Frame& f, FrameSink& tx) noexcept {
  if ((f.can_id & 0xE0000000u) || !IsValidLength(f.len, f.is_fd())) {
    ++malformed_;  // 29-bit, RTR, error frames and impossible lengths: ignored and counted
    return;
  }
  const uint16_t id = f.cob_id();
  const NmtState st = nmt_.state();
  if (id == 0x000) return OnNmtFrame(f, st);
  if (st == NmtState::kInitialising) return;
  if (sync_.Matches(f)) {
    if (st == NmtState::kStopped) return;
    SyncEvent ev = sync_.OnFrame(f);
    if (ev == SyncEvent::kBadLength) {
      RaiseComm(kCommSyncLength, kEmcySyncLength);
      return;
    }
    ClearComm(kCommSyncLength | kCommSyncLost);
    sync_seen_ = true;
    if (st == NmtState::kOperational) {
      for (uint8_t m = Plan().rpdo_valid; m; m &= static_cast<uint8_t>(m - 1))
        rpdo_[static_cast<size_t>(__builtin_ctz(m))].ApplySyncValid();  // valid(): the plan
      tpdo_due_ = true;
    }
    return;
  }
  if (id == sdo_.rx_cob_id()) {
    if (st != NmtState::kStopped) sdo_.OnFrame(f, tx);
    return;
  }
  if (st == NmtState::kOperational) {
    for (uint8_t m = Plan().rpdo_valid; m; m &= static_cast<uint8_t>(m - 1)) {
      Rpdo& p = rpdo_[static_cast<size_t>(__builtin_ctz(m))];
      if (p.cob() != id) continue;
      // valid() (rpdo_valid), on cob() and no RTR (the malformed test above): OnFrame's own
      // tests are skipped (issue 13).
      switch (p.OnMatchedFrame(f)) {
        case Rpdo::Result::kTooShort:
          RaiseComm(kCommPdoShort, kEmcyPdoLength);
          break;
        case Rpdo::Result::kTooLong:
          ClearComm(kCommPdoShort | kCommRpdoTimeout);
          RaiseComm(kCommPdoLong, kEmcyPdoLengthExceeded);
          break;
        case Rpdo::Result::kBuffered:
        case Rpdo::Result::kApplied:
          ClearComm(kCommPdoShort | kCommPdoLong | kCommRpdoTimeout);
          break;
        default:
          break;
      }
      return;
    }
  }
  // Heartbeats after the RPDOs (the cyclic traffic): no RPDO can sit at 0x701..0x77F (COB-IDs
  // 0x181..0x57F only, CommHook), so the order changes nothing.
  OnHeartbeatFrame(f);
}

// Out of line (issue 13): the cyclic SYNC and RPDO path of OnFrame then saves fewer registers.
void Sgd7sNode::OnNmtFrame(const Frame& f, NmtState st) noexcept {
  switch (nmt_.OnFrame(f)) {
    case NmtSlave::ResetRequest::kNode:
      ResetApplication();
      ResetCommunication();
      break;
    case NmtSlave::ResetRequest::kCommunication:
      ResetCommunication();
      break;
    case NmtSlave::ResetRequest::kNone:
      break;
  }
  nmt_cache_ = nmt_.state();
  if (st == NmtState::kOperational && nmt_.state() != NmtState::kOperational &&
      sm_.power_enabled())
    controlword_ = cia402::kCmdQuickStop;  // leaving operational: quick stop (0x6007 = 3)
}

void Sgd7sNode::OnHeartbeatFrame(const Frame& f) noexcept {
  uint8_t hb_node;
  NmtState hb_state;
  if (DecodeHeartbeat(f, &hb_node, &hb_state)) hb_consumer_.OnHeartbeat(hb_node, hb_state);
  // Else not addressed to this node (other nodes' PDOs, SDOs, EMCYs): nothing to do.
}

void Sgd7sNode::RaiseComm(uint8_t bit, uint16_t code) noexcept {
  comm_conditions_ |= bit;
  emcy_.Raise(code, kErrRegCommunication);
}

void Sgd7sNode::ClearPresentComm(uint8_t bits) noexcept {
  comm_conditions_ &= static_cast<uint8_t>(~bits);
  if (comm_conditions_ != 0) return;
  // A latched fault of the communication class (SYNC or heartbeat loss with power on) keeps the
  // bit until its fault reset.
  if ((fault_reg_ | (pending_fault_ ? pending_reg_ : 0)) & kErrRegCommunication) return;
  emcy_.Clear(kErrRegCommunication);
}

void Sgd7sNode::RaiseFault(uint16_t code, uint8_t reg) noexcept {
  if (pending_fault_ == 0) {
    pending_fault_ = code;
    pending_reg_ = reg;
  }
}

// Demand and UpdateStatusword inline into Process (issue 13: calls GCC kept, every drive every
// cycle); both are used in this file only.
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
inline double Sgd7sNode::Demand(double dt) noexcept {
  const double rated = cfg_.motor.rated_torque_Nm;
  const double cpr = motor_.counts_per_rad();
  const MotorConfig& m = cfg_.motor;
  auto velocity_loop = [&](double v_ref) {
    double err = v_ref - motor_velocity_;
    vel_integral_ += err * dt;
    double imax = m.peak_torque_Nm / std::max(m.velocity_ki_Nm_per_rad, 1e-9);
    vel_integral_ = FMax(-imax, FMin(imax, vel_integral_));
    return m.velocity_kp_Nm_per_rad_s * err + m.velocity_ki_Nm_per_rad * vel_integral_;
  };
  following_error_ = false;
  if (sm_.state() == State::kQuickStopActive) {
    if (quick_stop_option_ == cia402::kQsDisable) return 0;
    return velocity_loop(0.0);
  }
  if (sm_.state() != State::kOperationEnabled) {
    vel_integral_ = 0;
    return 0;
  }
  switch (static_cast<OpMode>(mode_display_)) {
    case OpMode::kCst:
      return (target_torque_ + torque_offset_) * rated / 1000.0;
    case OpMode::kCsv:
      return velocity_loop(target_velocity_ / cpr);
    case OpMode::kCsp: {
      int32_t err = static_cast<int32_t>(static_cast<uint32_t>(target_position_) -
                                         static_cast<uint32_t>(position_actual_));
      if (following_window_ != 0 &&
          static_cast<uint32_t>(std::abs(static_cast<int64_t>(err))) > following_window_) {
        following_error_ = true;
        RaiseFault(kEmcyFollowingError, kErrRegProfile);
      }
      return velocity_loop(m.position_kp_per_s * err / cpr);
    }
    default:
      vel_integral_ = 0;
      return 0;
  }
}

void Sgd7sNode::Process(uint32_t elapsed_us, FrameSink& tx) noexcept {
  const double dt = elapsed_us * 1e-6;
  if (nmt_.state() == NmtState::kInitialising) {
    nmt_.Boot(tx);
    nmt_cache_ = nmt_.state();
  }
  nmt_cache_ = nmt_.state();
  sdo_.Process(elapsed_us, tx);
  hb_producer_.Process(elapsed_us, node_id_, nmt_.state(), tx);
  const bool power = sm_.power_enabled();
  if (uint8_t lost = hb_consumer_.Process(elapsed_us)) {
    (void)lost;
    hb_lost_ = true;
    if (power)
      RaiseFault(kEmcyHeartbeat, kErrRegCommunication);
    else
      RaiseComm(kCommHeartbeat, kEmcyHeartbeat);
  } else if (hb_lost_ && !hb_consumer_.any_lost()) {
    hb_lost_ = false;
    ClearComm(kCommHeartbeat);
  }
  if (nmt_.state() == NmtState::kOperational) {
    const PdoPlan& plan = Plan();
    for (uint8_t m = plan.rpdo_deadline; m; m &= static_cast<uint8_t>(m - 1))
      if (rpdo_[static_cast<size_t>(__builtin_ctz(m))].ProcessDeadline(elapsed_us))
        RaiseComm(kCommRpdoTimeout, kEmcyRpdoTimeout);
    for (uint8_t m = plan.tpdo_timer; m; m &= static_cast<uint8_t>(m - 1))
      tpdo_[static_cast<size_t>(__builtin_ctz(m))].ProcessTimer(elapsed_us, tx);
  }
  if (sync_.Process(elapsed_us, nmt_.state() == NmtState::kOperational) == SyncEvent::kTimeout) {
    if (power)
      RaiseFault(kEmcyCommunication, kErrRegCommunication);
    else
      RaiseComm(kCommSyncLost, kEmcyCommunication);
  }
  if (motor_.overspeed(motor_velocity_)) RaiseFault(kEmcyOverspeed, kErrRegProfile);
  if (motor_.overloaded()) RaiseFault(kEmcyOverload, kErrRegCurrent);
  if (injected_fault_ != 0) {
    RaiseFault(injected_fault_, kErrRegManufacturer);
    injected_fault_ = 0;
  }
  // A valid mode set (over SDO or RPDO) becomes the displayed mode.
  // (Already displayed, nearly always: one comparison, issue 13.)
  if (mode_ != mode_display_ && (mode_ == 0 || mode_ == 8 || mode_ == 9 || mode_ == 10))
    mode_display_ = mode_;

  const State before = sm_.state();
  bool in_fault = before == State::kFault || before == State::kFaultReactionActive;
  bool fault_now = !in_fault && pending_fault_ != 0;
  bool cleared = true;
  // No fault latched (0x603F = 0, nearly always): the switch's default without its comparisons
  // (issue 13).
  if (error_code_ != 0) {
    switch (error_code_) {
      case kEmcyOverspeed:
        cleared = !motor_.overspeed(motor_velocity_);
        break;
      case kEmcyOverload:
        cleared = motor_.overload_cleared();
        break;
      case kEmcyHeartbeat:
        cleared = !hb_consumer_.any_lost();
        break;
      case kEmcyCommunication:
        cleared = !sync_.timed_out();
        break;
      default:
        break;
    }
  }
  bool qs_done = std::fabs(motor_velocity_) < cfg_.motor.standstill_rad_per_s ||
                 quick_stop_option_ == cia402::kQsDisable;
  if (before == State::kFaultReactionActive)
    fra_us_ += elapsed_us;
  else
    fra_us_ = 0;
  cia402::StepResult r = sm_.Step(controlword_, quick_stop_option_, fault_now, cleared, qs_done,
                                  fra_us_ >= cfg_.fault_reaction_time_us);
  if (r.transition >= 0) last_transition_ = r.transition;
  if (r.transition == 13) {
    error_code_ = pending_fault_;
    fault_reg_ = pending_reg_;
    emcy_.Raise(pending_fault_, pending_reg_);
  }
  if (!in_fault) pending_fault_ = 0;  // faults seen while in Fault are not latched again
  if (r.transition == 15) {
    error_code_ = 0;
    fault_reg_ = 0;
    pending_fault_ = 0;
    // Communication conditions still present keep their bit (CiA 301: the register shows what
    // is present); the rest clears, EMCY 0x0000 once the register is 0.
    emcy_.Clear(comm_conditions_ ? static_cast<uint8_t>(0xFF & ~kErrRegCommunication) : 0xFF);
  }
  if (sm_.state() != State::kOperationEnabled && sm_.state() != State::kQuickStopActive)
    vel_integral_ = 0;

  double demand = Demand(dt);
  const double rated = cfg_.motor.rated_torque_Nm;
  double limit = FMin(max_torque_ * rated / 1000.0, cfg_.motor.peak_torque_Nm);
  if (sm_.state() == State::kQuickStopActive &&
      (quick_stop_option_ == cia402::kQsSlowDown || quick_stop_option_ == cia402::kQsSlowDownStay))
    limit *= 0.5;
  bool power_on =
      sm_.state() == State::kOperationEnabled ||
      (sm_.state() == State::kQuickStopActive && quick_stop_option_ != cia402::kQsDisable);
  MotorStep s = motor_.Step(demand, limit, power_on, dt);
  applied_torque_Nm_ = s.torque_avg_Nm;
  limited_ = s.limited;
  auto per_mille = [&](double t) {
    return static_cast<int16_t>(RoundClampedToInt(t / rated * 1000.0, -32768.0, 32767.0));
  };
  torque_actual_ = per_mille(s.torque_end_Nm);
  torque_demand_ = per_mille(power_on ? demand : 0.0);
  UpdateStatusword();
  emcy_.Flush(tx);
}

#if defined(__GNUC__)
__attribute__((always_inline))
#endif
inline void Sgd7sNode::UpdateStatusword() noexcept {
  uint16_t sw = cia402::StateBits(sm_.state()) | cia402::kSwRemote;
  if (cfg_.main_power_on) sw |= cia402::kSwVoltageEnabled;
  if (limited_) sw |= cia402::kSwInternalLimit;
  const State st = sm_.state();
  if (st == State::kOperationEnabled) {
    OpMode m = static_cast<OpMode>(mode_display_);
    if (m == OpMode::kCst || m == OpMode::kCsv || m == OpMode::kCsp) sw |= cia402::kSwOpMode12;
    if (following_error_) sw |= cia402::kSwOpMode13;
    bool reached = false;
    if (m == OpMode::kCst)
      reached = std::abs(torque_actual_ - torque_demand_) <= 20;
    else if (m == OpMode::kCsv)
      reached = std::fabs(target_velocity_ - velocity_actual_) < 0.01 * motor_.counts_per_rad();
    else if (m == OpMode::kCsp)
      reached = std::abs(static_cast<int64_t>(target_position_) - position_actual_) < 1000;
    if (reached) sw |= cia402::kSwTargetReached;
  } else if (st == State::kQuickStopActive) {
    if (std::fabs(motor_velocity_) < cfg_.motor.standstill_rad_per_s)
      sw |= cia402::kSwTargetReached;
  }
  statusword_ = sw;
}


}  // namespace rapr::drives
