#include "hil/sim/faults.h"

#include <cmath>
#include <limits>

#include "drives/canopen_drive_system.h"
#include "drives/master/master.h"

namespace rapr::sim {

using K = FaultSpec::Kind;

namespace {

bool Active(const FaultSpec& f, uint64_t tick) noexcept {
  return tick >= f.start_tick && (f.duration_ticks == 0 || tick < f.start_tick + f.duration_ticks);
}

// The drive system between the plugin's tick and the plant's drives: the encoder samples, the
// controller's cycle (overrun) and the drives' SYNC timing (jitter), through the injection's
// filters (the split processes call the same ones).
class FaultDriveSystem final : public drives::DriveSystem {
 public:
  FaultDriveSystem(std::unique_ptr<drives::DriveSystem> inner, FaultInjection* inj)
      : inner_(std::move(inner)), inj_(inj) {}

  void WriteCommand(const drives::JointCommand& command) noexcept override {
    drives::JointCommand c = command;
    inj_->FilterCommand(&c);
    inner_->WriteCommand(c);
  }
  void ProcessCycle(uint32_t elapsed_us, drives::PlantJointTorque* applied) noexcept override {
    inner_->ProcessCycle(inj_->JitterElapsed(elapsed_us), applied);
  }
  void SampleFeedback(const drives::PlantJointState& state) noexcept override {
    drives::PlantJointState s;
    inj_->FilterSample(state, &s);
    inner_->SampleFeedback(s);
  }
  bool ReadFeedback(drives::JointFeedback* feedback) noexcept override {
    const bool fresh = inner_->ReadFeedback(feedback);
    return inj_->FilterFeedback(feedback, fresh);
  }
  void Reset() noexcept override {
    inner_->Reset();
    inj_->ResetCycleState();
  }

 private:
  std::unique_ptr<drives::DriveSystem> inner_;
  FaultInjection* inj_;
};

}  // namespace

class FaultInjection::TargetWrap final : public plugin::TargetSource {
 public:
  explicit TargetWrap(FaultInjection* inj) : inj_(inj) {}
  void Sample(double t_s, control::Target* target) noexcept override {
    if (inner_) inner_->Sample(t_s, target);
    inj_->FilterTarget(target);
  }
  plugin::TargetSource* inner_ = nullptr;

 private:
  FaultInjection* inj_;
};

FaultInjection::FaultInjection(const Scenario& sc, int platform_body, int handle_body)
    : sc_(sc),
      platform_body_(platform_body),
      handle_body_(handle_body),
      wire_(sc.seed * 0x9E3779B97F4A7C15ull + 11, 32),
      rng_(sc.seed + 0xFA17),
      target_(std::make_unique<TargetWrap>(this)) {
  leg_of_node_.fill(-1);
  // Before the first tick (the drives' boot in Reset): no rule is active.
  wire_.SetTime(std::numeric_limits<int64_t>::min());
  first_tick_ = std::numeric_limits<uint64_t>::max();
  for (const FaultSpec& f : sc.faults) first_tick_ = std::min(first_tick_, f.start_tick);
  if (sc.faults.empty()) first_tick_ = 0;
}

FaultInjection::~FaultInjection() = default;

plugin::TargetSource* FaultInjection::WrapTarget(plugin::TargetSource* inner) noexcept {
  target_->inner_ = inner;
  return target_.get();
}

std::unique_ptr<drives::DriveSystem> FaultInjection::Wrap(
    std::unique_ptr<drives::DriveSystem> inner, drives::CanopenDriveSystem* canopen,
    const std::array<drives::JointEncoder, drives::kNumJoints>& enc) {
  canopen_ = canopen;
  for (int k = 0; k < drives::kNumJoints; ++k) res_rad_[k] = enc[k].resolution_rad();
  if (canopen) {
    bank_ = &canopen->drive_bank();
    std::array<uint8_t, drives::kNumJoints> nodes{};
    for (int k = 0; k < drives::kNumJoints; ++k)
      nodes[k] = canopen->config().master.nodes[k].node_id;
    AddWireRules(canopen->config().master.master_node_id, nodes);
    canopen->SetWireTap(&FaultInjection::Tap, this);
  }
  return std::make_unique<FaultDriveSystem>(std::move(inner), this);
}

void FaultInjection::AttachDrives(drives::DriveBank* bank, uint8_t master_node_id,
                                  const std::array<drives::JointEncoder, drives::kNumJoints>& enc) {
  bank_ = bank;
  for (int k = 0; k < drives::kNumJoints; ++k) res_rad_[k] = enc[k].resolution_rad();
  AddWireRules(master_node_id, bank->config().node_ids);
  ResetCycleState();
}

void FaultInjection::AttachMaster(const drives::MasterConfig& master) {
  std::array<uint8_t, drives::kNumJoints> nodes{};
  for (int k = 0; k < drives::kNumJoints; ++k) nodes[k] = master.nodes[k].node_id;
  AddWireRules(master.master_node_id, nodes);
  ResetCycleState();
}

void FaultInjection::AddWireRules(uint8_t master_node_id,
                                  const std::array<uint8_t, drives::kNumJoints>& nodes) {
  for (int k = 0; k < drives::kNumJoints; ++k)
    leg_of_node_[nodes[k] & 0x7F] = static_cast<int8_t>(k / 3);
  // The wire faults as rules of the injector, in bench time (tick t starts at (t - 1) T).
  const int64_t T = int64_t{sc_.period_us} * 1000;
  for (const FaultSpec& f : sc_.faults) {
    bus::WireFaultRule r;
    r.start_ns = static_cast<int64_t>(f.start_tick - 1) * T;
    if (f.duration_ticks > 0) r.end_ns = r.start_ns + static_cast<int64_t>(f.duration_ticks) * T;
    r.bus = f.leg;
    switch (f.kind) {
      case K::kFrameLoss:
      case K::kFrameCorruption:
        r.action = f.kind == K::kFrameLoss ? bus::WireFaultRule::Action::kDrop
                                           : bus::WireFaultRule::Action::kCorrupt;
        r.classes = f.frame_classes;
        r.rate = f.rate;
        break;
      case K::kBusOff:
        break;
      case K::kSyncLoss:
        r.classes = bus::ClassBit(bus::FrameClass::kSync);
        break;
      case K::kHeartbeatLoss:
        r.classes = bus::ClassBit(bus::FrameClass::kHeartbeat);
        r.node = f.master ? master_node_id : nodes[f.joint];
        r.bus = -1;
        break;
      default:
        continue;
    }
    wire_.AddRule(r);
  }
}

FaultInjection::Side FaultInjection::SideOf(FaultSpec::Kind kind) noexcept {
  switch (kind) {
    case K::kFrameLoss:
    case K::kFrameCorruption:
    case K::kBusOff:
    case K::kSyncLoss:
    case K::kHeartbeatLoss:
      return Side::kWire;
    case K::kOverrun:
      return Side::kController;
    default:
      return Side::kPlant;  // kNan: per entry (Has() looks at nan_target)
  }
}

bool FaultInjection::Has(Side side) const noexcept {
  for (const FaultSpec& f : sc_.faults) {
    Side s = SideOf(f.kind);
    if (f.kind == K::kNan && f.nan_target) s = Side::kController;
    if (s == side) return true;
  }
  return false;
}

bool FaultInjection::Tap(void* ctx, int port, canopen::Frame* f) noexcept {
  auto* self = static_cast<FaultInjection*>(ctx);
  int bus;
  if (port == 0) {
    // To the master: the bus of the node that sent it (frames without a node: leg 0's bus).
    const int leg = self->leg_of_node_[bus::FrameNode(*f) & 0x7F];
    bus = leg < 0 ? 0 : leg;
  } else {
    bus = (port - 1) / 3;
  }
  return self->wire_.Apply(bus, f);
}

void FaultInjection::WriteDriveOd(int joint, uint16_t index, uint16_t value) noexcept {
  drives::Sgd7sNode& node = bank_->drive(joint);
  canopen::OdEntry* e = node.od().Find(index, 0);
  if (!e) return;
  uint8_t b[2] = {static_cast<uint8_t>(value), static_cast<uint8_t>(value >> 8)};
  // As an SDO download: the OD's checks, then what the drive's SDO-written callback does.
  if (node.od().Write(*e, b, 2) != 0) return;
  if (index == 0x2F00 && value != 0) node.InjectFault(value);
}

void FaultInjection::Start(const FaultSpec& f, mjModel* m) noexcept {
  auto joints = [&](auto&& fn) {
    for (int k = 0; k < drives::kNumJoints; ++k)
      if (f.joint == k || (f.joint < 0 && (f.leg < 0 || f.leg == k / 3))) fn(k);
  };
  switch (f.kind) {
    case K::kDriveFault:
      if (bank_) joints([&](int k) { WriteDriveOd(k, 0x2F00, f.code); });
      break;
    case K::kDrivePowerLoss:
      if (bank_) joints([&](int k) { bank_->SetPowered(k, false); });
      break;
    case K::kTorqueLimit:
      if (bank_)
        joints([&](int k) {
          canopen::OdEntry* e = bank_->drive(k).od().Find(0x6072, 0);
          torque_limit_before_[k] =
              e ? static_cast<uint16_t>(canopen::ObjectDictionary::GetInt(*e)) : 3000;
          WriteDriveOd(k, 0x6072, static_cast<uint16_t>(f.max_torque_per_mille));
        });
      break;
    case K::kPayload:
      if (m && platform_body_ >= 0) {
        m->body_mass[platform_body_] += f.mass_kg;
        // What mj_setConst would recompute: the subtree masses of the platform and its parents.
        for (int b = platform_body_;; b = m->body_parentid[b]) {
          m->body_subtreemass[b] += f.mass_kg;
          if (b == 0) break;
        }
      }
      break;
    default:
      break;
  }
}

void FaultInjection::End(const FaultSpec& f, mjModel* m) noexcept {
  auto joints = [&](auto&& fn) {
    for (int k = 0; k < drives::kNumJoints; ++k)
      if (f.joint == k || (f.joint < 0 && (f.leg < 0 || f.leg == k / 3))) fn(k);
  };
  switch (f.kind) {
    case K::kDrivePowerLoss:
      if (bank_) joints([&](int k) { bank_->SetPowered(k, true); });
      break;
    case K::kTorqueLimit:
      if (bank_) joints([&](int k) { WriteDriveOd(k, 0x6072, torque_limit_before_[k]); });
      break;
    case K::kPayload:
      if (m && platform_body_ >= 0) {
        m->body_mass[platform_body_] -= f.mass_kg;
        for (int b = platform_body_;; b = m->body_parentid[b]) {
          m->body_subtreemass[b] -= f.mass_kg;
          if (b == 0) break;
        }
      }
      break;
    default:
      break;
  }
}

void FaultInjection::BeginTick(uint64_t tick, mjModel* m, mjData* d,
                               robot::Vector3d* op_force_N) noexcept {
  Advance(tick, m);
  ApplyForces(d, op_force_N);
}

void FaultInjection::Advance(uint64_t tick, mjModel* m) noexcept {
  tick_ = tick;
  wire_.SetTime(static_cast<int64_t>(tick - 1) * int64_t{sc_.period_us} * 1000);
  TickState s;
  for (const FaultSpec& f : sc_.faults) {
    if (tick == f.start_tick) Start(f, m);
    if (f.duration_ticks > 0 && tick == f.start_tick + f.duration_ticks) End(f, m);
    if (!Active(f, tick)) continue;
    auto each = [&](auto&& fn) {
      for (int k = 0; k < drives::kNumJoints; ++k)
        if (f.joint == k || (f.joint < 0 && (f.leg < 0 || f.leg == k / 3))) fn(s.joint[k]);
    };
    switch (f.kind) {
      case K::kEncoderFreeze:
        each([](JointFaults& j) { j.freeze = true; });
        break;
      case K::kEncoderNoise:
        each([&](JointFaults& j) { j.sigma_counts = std::hypot(j.sigma_counts, f.sigma_counts); });
        break;
      case K::kEncoderSpike:
      case K::kEncoderJump:
        each([&](JointFaults& j) { j.offset_counts += f.counts; });
        break;
      case K::kNan:
        if (f.nan_target)
          s.nan_target = true;
        else
          each([](JointFaults& j) { j.nan = true; });
        break;
      case K::kOverrun:
        s.overrun = true;
        break;
      case K::kSyncJitter:
        s.jitter_us = std::max(s.jitter_us, f.jitter_us);
        break;
      default:
        break;
    }
  }
  st_ = s;
}

void FaultInjection::ApplyForces(mjData* d, robot::Vector3d* op_force_N) noexcept {
  for (const FaultSpec& f : sc_.faults) {
    if (f.kind != K::kImpulse || !Active(f, tick_)) continue;
    if (handle_body_ >= 0 || platform_body_ >= 0) {
      const int b = handle_body_ >= 0 ? handle_body_ : platform_body_;
      for (int c = 0; c < 3; ++c) d->xfrc_applied[6 * b + c] += f.force_N[c];
      if (op_force_N) *op_force_N += f.force_N;
    }
  }
}

void FaultInjection::FilterSample(const drives::PlantJointState& state,
                                  drives::PlantJointState* out) noexcept {
  drives::PlantJointState& s = *out;
  s = state;
  for (int k = 0; k < drives::kNumJoints; ++k) {
    const JointFaults& J = st_.joint[k];
    const double res = res_rad_[k];
    if (J.freeze) {
      if (!frozen_[k]) {
        frozen_[k] = true;
        frozen_q_[k] = last_q_[k];
      }
      s.position_rad[k] = frozen_q_[k];
      s.velocity_rad_per_s[k] = 0;
    } else {
      frozen_[k] = false;
    }
    if (J.offset_counts != 0) s.position_rad[k] += J.offset_counts * res;
    if (J.sigma_counts > 0) s.position_rad[k] += J.sigma_counts * Gaussian() * res;
    if (J.nan)
      s.position_rad[k] = s.velocity_rad_per_s[k] = std::numeric_limits<double>::quiet_NaN();
    last_q_[k] = state.position_rad[k];
  }
}

uint32_t FaultInjection::JitterElapsed(uint32_t elapsed_us) noexcept {
  // SYNC jitter: the k-th SYNC comes at k T + e_k; the drives see T + e_k - e_(k-1).
  const double J = st_.jitter_us;
  const double e = J > 0 ? J * Uniform() : 0.0;
  const double dt = static_cast<double>(elapsed_us) + e - last_jitter_us_;
  last_jitter_us_ = e;
  return static_cast<uint32_t>(std::lround(std::max(1.0, dt)));
}

void FaultInjection::FilterCommand(drives::JointCommand* command) noexcept {
  // An overrun: the controller's result of this tick is late; the master repeats the last one.
  if (!st_.overrun) held_cmd_ = *command;
  *command = held_cmd_;
}

bool FaultInjection::FilterFeedback(drives::JointFeedback* feedback, bool fresh) noexcept {
  // An overrun: the controller reads late, so this tick's computation runs on the feedback it
  // had (its fixed-period velocity filter then sees the whole gap as one step).
  if (!st_.overrun) held_fb_ = *feedback;
  *feedback = held_fb_;
  return st_.overrun ? false : fresh;
}

void FaultInjection::FilterTarget(control::Target* target) const noexcept {
  if (st_.nan_target) target->pose.p_WP_W.x() = std::numeric_limits<double>::quiet_NaN();
}

void FaultInjection::ResetCycleState() noexcept {
  held_cmd_ = drives::JointCommand{};
  held_fb_ = drives::JointFeedback{};
  frozen_.fill(false);
  last_jitter_us_ = 0;
}

}  // namespace rapr::sim
