// Fault injection on a CAN bus: which frames a bus loses or corrupts, decided per frame by
// FaultInjector, and FaultTransport, a decorator that applies it to any Transport (in-process,
// SocketCAN, Cyclone DDS), so a scenario's bus faults act the same over every transport. The
// in-process `rapr run` (one MemoryBus for the nine drives) applies the same injector where each
// receiver takes a frame off the bus (hil/sim/faults.h), with the bus index = the receiving or
// sending drive's leg.
//
// Decisions are deterministic: a frame is lost when a hash of (seed, bus, COB-ID, bench time,
// payload) falls below the rule's rate, so the three drives of a leg's bus see the same loss of a
// broadcast SYNC, and a run with the same seed loses the same frames over every transport.
// Apply/Send/Receive allocate nothing and never throw (rules are added before the run).
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "hil/bus/transport.h"

namespace rapr::bus {

/// What a frame is (CiA 301 pre-defined connection set, from its COB-ID).
enum class FrameClass : uint8_t {
  kNmt,
  kSync,
  kEmcy,
  kTpdo,
  kRpdo,
  kSdoServer,  ///< 0x580 + node: SDO responses
  kSdoClient,  ///< 0x600 + node: SDO requests
  kHeartbeat,  ///< 0x700 + node (boot-up included)
  kOther,      ///< error frames, 29-bit identifiers, unknown function codes
};
FrameClass Classify(const Frame& f) noexcept;
/// Bit mask of one class (for WireFaultRule::classes).
constexpr uint32_t ClassBit(FrameClass c) noexcept { return 1u << static_cast<unsigned>(c); }
inline constexpr uint32_t kAllFrameClasses = 0x1FFu;
/// The node-ID in a COB-ID of EMCY, PDO, SDO and heartbeat frames; 0 for NMT, SYNC and others.
uint8_t FrameNode(const Frame& f) noexcept;

/// One fault on the wire.
struct WireFaultRule {
  enum class Action : uint8_t {
    kDrop,     ///< the frame is lost (frame loss, bus-off, SYNC / heartbeat loss)
    kCorrupt,  ///< one payload bit is flipped and the frame is delivered (beyond what the CRC
               ///< catches: the worst case, an undetected error)
  };
  Action action = Action::kDrop;
  uint32_t classes = kAllFrameClasses;  ///< ClassBit()s of the frames it acts on
  int node = -1;                        ///< only frames with this FrameNode (-1: any)
  int bus = -1;                         ///< only on this bus index (-1: every bus)
  double rate = 1.0;                    ///< probability per frame, 0..1
  int64_t start_ns = 0;                 ///< active on [start_ns, end_ns) of bench time
  int64_t end_ns = std::numeric_limits<int64_t>::max();
};

class FaultInjector {
 public:
  /// Rules are kept in a fixed-capacity list (reserved here).
  explicit FaultInjector(uint64_t seed = 1, size_t max_rules = 32);
  /// Not on the tick path. @throws std::length_error when more than max_rules are added;
  ///         std::invalid_argument on a rate outside [0, 1].
  void AddRule(const WireFaultRule& rule);
  void Clear() noexcept { rules_.clear(); }
  /// Bench time of the frames that cross from now on (the cycle's SYNC time).
  void SetTime(int64_t now_ns) noexcept { now_ns_ = now_ns; }
  int64_t time_ns() const noexcept { return now_ns_; }
  /// The frame crosses bus `bus` now: false when it is lost; *f may have been corrupted.
  bool Apply(int bus, Frame* f) noexcept;
  /// True when any rule is active now (on any bus).
  bool active() const noexcept;

  uint64_t dropped() const noexcept { return dropped_; }
  uint64_t corrupted() const noexcept { return corrupted_; }
  const std::vector<WireFaultRule>& rules() const noexcept { return rules_; }

 private:
  uint64_t seed_;
  size_t max_rules_;
  std::vector<WireFaultRule> rules_;
  int64_t now_ns_ = 0;
  uint64_t dropped_ = 0, corrupted_ = 0;
};

/// Any Transport with a FaultInjector on the frames it sends and receives (wrap one endpoint per
/// bus, e.g. the master's, so that each frame crosses the injector once), or on one direction only
/// (the split processes wrap each side's sending direction: each frame crosses the injector once,
/// in the process that sends it). Lost frames count as sent (lost on the wire: the sender does not
/// know) and are not received. Frames with an exempt COB-ID (SetExempt: e.g. the split lockstep's
/// cycle markers, which are the bench's clock, not traffic of the bus under test) always pass.
/// Does not own `inner` or `injector`.
class FaultTransport final : public Transport {
 public:
  enum class Direction : uint8_t { kBoth, kSend, kReceive };

  /// `bus`: the index rules with a bus select this one by. `capacity`: frames per Send call that
  /// can be filtered (larger calls are sent in chunks); allocated here. @throws std::bad_alloc.
  FaultTransport(Transport& inner, FaultInjector& injector, int bus, size_t capacity = 256,
                 Direction direction = Direction::kBoth);

  /// Frames whose 11-bit COB-ID is `a` or `b` bypass the injector (-1: none). Not on the cycle
  /// path.
  void SetExempt(int a, int b = -1) noexcept {
    exempt_[0] = a;
    exempt_[1] = b;
  }

  void Open() override { inner_.Open(); }
  void Close() noexcept override { inner_.Close(); }
  bool is_open() const noexcept override { return inner_.is_open(); }
  size_t Send(Span<const TimedFrame> frames) noexcept override;
  size_t Receive(Span<TimedFrame> out) noexcept override;
  bool WaitReadable(int64_t timeout_ns) noexcept override {
    return inner_.WaitReadable(timeout_ns);
  }
  Transport& inner() noexcept { return inner_; }

 private:
  Transport& inner_;
  FaultInjector& inj_;
  int bus_;
  Direction dir_;
  int exempt_[2] = {-1, -1};
  bool Pass(Frame* f) noexcept {
    const int id = f->cob_id();
    if (!(f->can_id & (kCanErrFlag | kCanEffFlag)) && (id == exempt_[0] || id == exempt_[1]))
      return true;
    return inj_.Apply(bus_, f);
  }
  std::vector<TimedFrame> buf_;
  std::vector<size_t> idx_;  ///< index in the chunk of each survivor in buf_
};

}  // namespace rapr::bus
