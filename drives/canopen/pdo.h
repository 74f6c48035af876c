// PDOs (CiA 301 §7.2.2): communication parameters 0x1400+n (RPDO) / 0x1800+n (TPDO) and mapping
// 0x1600+n / 0x1A00+n, reconfigurable over SDO while not operational. CAN FD PDOs up to 64 bytes.
// Encode/decode is a list of (pointer, size) copies prepared by Rebuild(); no allocation, no throw.
#pragma once

#include <array>
#include <cstdint>
#include <cstring>

#include "drives/canopen/cob_id.h"
#include "drives/canopen/nmt.h"
#include "drives/canopen/od.h"

namespace rapr::canopen {

inline constexpr int kPdoMaxMapped = 16;  ///< mapping entries per PDO (sub 1..16)
inline constexpr uint32_t kCobIdInvalid = 0x80000000u;

/// Mapping value of one entry: index << 16 | sub << 8 | bit length.
constexpr uint32_t PdoMapEntry(uint16_t index, uint8_t sub, uint8_t bits) noexcept {
  return (static_cast<uint32_t>(index) << 16) | (static_cast<uint32_t>(sub) << 8) | bits;
}

class Pdo {
 public:
  bool is_rpdo = true;
  uint8_t number = 0;                         ///< 0..3
  uint32_t cob_id = kCobIdInvalid;            ///< sub 1 (bit 31 = invalid)
  uint8_t transmission_type = 1;              ///< sub 2: 0..240 synchronous, 254/255 event-driven
  uint16_t inhibit_100us = 0;                 ///< TPDO sub 3 (stored, not enforced)
  uint16_t event_timer_ms = 0;                ///< sub 5: TPDO event timer / RPDO deadline (stored)
  uint8_t sync_start = 0;                     ///< TPDO sub 6 (stored)
  uint8_t map_count = 0;                      ///< mapping sub 0
  std::array<uint32_t, kPdoMaxMapped> map{};  ///< mapping sub 1..16
  const NmtState* nmt = nullptr;  ///< owner's NMT state, for the "not in this state" check
  const ObjectDictionary* od = nullptr;

  /// Recomputes the copy list from `map`; false (and PDO unusable) when an entry does not resolve.
  bool Rebuild() noexcept;
  bool valid() const noexcept { return (cob_id & kCobIdInvalid) == 0 && mapping_ok_; }
  uint16_t cob() const noexcept { return static_cast<uint16_t>(cob_id & 0x7FF); }
  /// Mapped payload length in bytes.
  uint8_t length() const noexcept { return length_; }
  bool synchronous() const noexcept { return transmission_type <= 240; }

  /// Registers 0x1400/0x1800+n and 0x1600/0x1A00+n in `od`.
  void Register(ObjectDictionary& od_, uint8_t node_id);

 protected:
  struct Ref {
    uint8_t* data;
    uint8_t size;
  };
  std::array<Ref, kPdoMaxMapped> refs_{};
  uint8_t nrefs_ = 0;
  /// The same copies grouped by size (issue 13: a copy of a fixed size per entry, no switch on
  /// the size): slots_[0, group_end_[0]) are 8-byte objects, then 4-, 2- and 1-byte ones, each
  /// with its offset in the payload, in mapping order within a group. Used when grouped_:
  /// every size is 1, 2, 4 or 8 and no two entries of different sizes overlap in memory, so the
  /// order between groups changes nothing (an object mapped twice keeps its order).
  struct Slot {
    uint8_t* data;
    uint8_t offset;
  };
  std::array<Slot, kPdoMaxMapped> slots_{};
  std::array<uint8_t, 4> group_end_{};
  bool grouped_ = false;
  /// The copies of a mapping of one of the common shapes (issue 13: the sizes of the default
  /// and the master's maps, e.g. 6041,6064,606C,6077 = 2,4,4,2 bytes), unrolled with sizes and
  /// offsets known at compile time: refs_ in mapping order between the payload and the OD, as the
  /// generic loop does them. kToPayload for a TPDO. nullptr (other shapes): slots_ or refs_.
  /// Chosen by Rebuild().
  using ShapeCopy = void (*)(const Ref* refs, uint8_t* payload) noexcept;
  ShapeCopy shape_copy_ = nullptr;
  template <bool kToPayload, uint8_t... kSizes>
  static void CopyShape(const Ref* refs, uint8_t* payload) noexcept;
  /// The routine of the shape of refs_[0, nrefs_) in the direction of this PDO; nullptr if none.
  ShapeCopy FindShapeCopy() const noexcept;
  uint8_t length_ = 0;
  uint8_t wire_len_ = 0;    ///< length_ as sent: FD-padded when > 8 bytes (Rebuild)
  uint8_t wire_flags_ = 0;  ///< kFlagFd | kFlagBrs when > 8 bytes (Rebuild)
  bool mapping_ok_ = false;
  /// Tpdo's encoded frame: payload zeroed, len and flags set by Rebuild().
  Frame frame_{};
};

/// Validates one mapping value against the OD for an RPDO (writable) or TPDO (readable).
uint32_t CheckPdoMapping(const ObjectDictionary& od, uint32_t value, bool rpdo) noexcept;

class Rpdo : public Pdo {
 public:
  enum class Result : uint8_t { kIgnored, kBuffered, kApplied, kTooShort, kTooLong };
  Rpdo() { is_rpdo = true; }
  /// A frame on cob(): too short -> kTooShort (not applied, caller sends EMCY 0x8210); longer than
  /// the (FD-padded) mapping -> kTooLong (applied, EMCY 0x8220). Synchronous: buffered until
  /// ApplySync(). Inline (issue 13: every drive's RPDO every cycle).
  Result OnFrame(const Frame& f) noexcept {
    if (!valid() || f.cob_id() != cob() || f.is_rtr()) return Result::kIgnored;
    return OnMatchedFrame(f);
  }
  /// OnFrame for a frame the caller knows to be on cob() of a valid() RPDO and not RTR.
  Result OnMatchedFrame(const Frame& f) noexcept {
    if (f.len < length_) return Result::kTooShort;
    Result r = Result::kBuffered;
    // FdPaddedLength(length_), which Rebuild() keeps as wire_len_ (length_ itself up to 8 bytes).
    const uint8_t padded = f.is_fd() ? wire_len_ : length_;
    if (f.len > padded) r = Result::kTooLong;
    ++received_;
    since_us_ = 0;
    timed_out_ = false;
    if (synchronous()) {
      // Apply reads the first length_ bytes only: a fixed-size copy that covers them (not a
      // memcpy call of length_; issue 13: 8 bytes for the usual RPDOs instead of the whole 64).
      if (length_ <= 8)
        std::memcpy(buffer_.data(), f.data, 8);
      else if (length_ <= 16)
        std::memcpy(buffer_.data(), f.data, 16);
      else
        std::memcpy(buffer_.data(), f.data, kFdMaxLen);
      pending_ = true;
      return r;
    }
    Apply(f.data);
    return r == Result::kTooLong ? r : Result::kApplied;
  }
  /// At SYNC: copies the buffered data into the OD. True when new data was applied. Inline
  /// (issue 13: every drive calls it every cycle).
  bool ApplySync() noexcept {
    if (!valid()) return false;
    return ApplySyncValid();
  }
  /// ApplySync for an RPDO the caller knows to be valid() (issue 13: a node's PDO plan).
  bool ApplySyncValid() noexcept {
    if (!pending_) return false;
    pending_ = false;
    Apply(buffer_.data());
    return true;
  }
  /// Decodes `data` (length() bytes) into the OD directly. The shape's routine inline (issue 13).
  void Apply(const uint8_t* data) noexcept {
    if (shape_copy_ != nullptr)
      shape_copy_(refs_.data(), const_cast<uint8_t*>(data));  // only read (payload -> OD)
    else
      ApplyGeneral(data);
  }
  /// Deadline monitoring (sub 5 = event timer, ms; 0 = off): true once when no RPDO arrived within
  /// the time after the first one (caller sends EMCY 0x8250).
  bool ProcessDeadline(uint32_t elapsed_us) noexcept {
    if (event_timer_ms == 0 || received_ == 0 || timed_out_ || !valid()) return false;
    since_us_ += elapsed_us;
    if (since_us_ <= static_cast<uint64_t>(event_timer_ms) * 1000) return false;
    timed_out_ = true;
    return true;
  }
  uint32_t received() const noexcept { return received_; }

 private:
  void ApplyGeneral(const uint8_t* data) noexcept;
  std::array<uint8_t, kFdMaxLen> buffer_{};
  bool pending_ = false;
  uint32_t received_ = 0;
  uint64_t since_us_ = 0;
  bool timed_out_ = false;
};

class Tpdo : public Pdo {
 public:
  Tpdo() { is_rpdo = false; }
  /// Encodes the mapped values into a frame (FD when longer than 8 bytes).
  Frame Encode() const noexcept;
  /// Called at each SYNC: sends when the transmission type's SYNC count is reached. Inline
  /// (issue 13: every drive calls it every cycle).
  bool OnSync(FrameSink& tx) noexcept {
    if (!valid() || !synchronous()) return false;
    return OnSyncValid(tx);
  }
  /// OnSync for a PDO known to be valid() and synchronous() (issue 13: a node's PDO plan, which
  /// is recomputed whenever either may have changed, says so; no second test).
  bool OnSyncValid(FrameSink& tx) noexcept {
    const uint8_t every = transmission_type == 0 ? 1 : transmission_type;
    if (++sync_count_ < every) return false;
    sync_count_ = 0;
    return tx.Send(EncodeInPlace());
  }
  /// Event-driven (254/255) with an event timer (sub 5, ms): sends when the timer expires.
  bool ProcessTimer(uint32_t elapsed_us, FrameSink& tx) noexcept {
    if (!valid() || synchronous() || event_timer_ms == 0) return false;  // inline: nearly always
    return AdvanceTimer(elapsed_us, tx);
  }
  void ResetCounter() noexcept {
    sync_count_ = 0;
    timer_us_ = 0;
  }

 private:
  bool AdvanceTimer(uint32_t elapsed_us, FrameSink& tx) noexcept;
  /// Encode() into frame_ (issue 13: no zeroed 72-byte frame and no copy of it per TPDO): the
  /// same frame, since Rebuild() zeroes frame_'s payload and the mapped bytes [0, length()) are
  /// the only ones written; the COB-ID is read at every call, as Encode() does.
  /// The shape's routine inline (issue 13).
  const Frame& EncodeInPlace() noexcept {
    if (shape_copy_ == nullptr) return EncodeInPlaceGeneral();
    frame_.can_id = cob();
    shape_copy_(refs_.data(), frame_.data);
    return frame_;
  }
  const Frame& EncodeInPlaceGeneral() noexcept;
  uint8_t sync_count_ = 0;
  uint64_t timer_us_ = 0;
};

}  // namespace rapr::canopen
