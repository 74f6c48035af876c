#include "drives/canopen/pdo.h"

#include <cstring>
#include <initializer_list>

namespace rapr::canopen {
namespace {

// The mapped objects are integers of 1, 2, 4 or 8 bytes (CheckPdoMapping): a copy of a size known
// at compile time per case instead of a memcpy call of a run-time size (issue 13).
inline void CopyMapped(uint8_t* dst, const uint8_t* src, uint8_t size) noexcept {
  switch (size) {
    case 1:
      *dst = *src;
      break;
    case 2:
      std::memcpy(dst, src, 2);
      break;
    case 4:
      std::memcpy(dst, src, 4);
      break;
    case 8:
      std::memcpy(dst, src, 8);
      break;
    default:
      std::memcpy(dst, src, size);
      break;
  }
}

// The grouped copies of Pdo::slots_ between the payload and the OD: kToPayload for a TPDO.
template <size_t kSize, bool kToPayload, typename Slot>
inline const Slot* CopyGroup(const Slot* s, const Slot* end, uint8_t* payload) noexcept {
  for (; s != end; ++s) {
    if (kToPayload)
      std::memcpy(payload + s->offset, s->data, kSize);
    else
      std::memcpy(s->data, payload + s->offset, kSize);
  }
  return s;
}
template <bool kToPayload, typename Slot>
inline void CopyGroups(const Slot* slots, const std::array<uint8_t, 4>& end,
                       uint8_t* payload) noexcept {
  const Slot* s = CopyGroup<8, kToPayload>(slots, slots + end[0], payload);
  s = CopyGroup<4, kToPayload>(s, slots + end[1], payload);
  s = CopyGroup<2, kToPayload>(s, slots + end[2], payload);
  CopyGroup<1, kToPayload>(s, slots + end[3], payload);
}

bool InOperational(const Pdo* p) { return p->nmt && *p->nmt == NmtState::kOperational; }

uint32_t CommHook(void* ctx, const OdEntry& e, const uint8_t* data, size_t len) {
  auto* p = static_cast<Pdo*>(ctx);
  if (InOperational(p)) return kAbortDeviceState;
  if (e.sub == 1) {
    uint32_t v = GetU32(data);
    bool was_valid = (p->cob_id & kCobIdInvalid) == 0;
    bool now_valid = (v & kCobIdInvalid) == 0;
    if (v & 0x20000000u) return kAbortValueRange;  // 29-bit identifiers not supported
    if (now_valid) {
      uint16_t id = static_cast<uint16_t>(v & 0x7FF);
      if (id < 0x181 || id > 0x57F) return kAbortValueRange;     // restricted COB-IDs
      if (was_valid && id != p->cob()) return kAbortValueRange;  // change only while invalid
    }
  } else if (e.sub == 2) {
    uint8_t t = data[0];
    if (!(t <= 240 || t >= 254)) return kAbortValueRange;
  }
  return kAbortNone;
}

uint32_t MapHook(void* ctx, const OdEntry& e, const uint8_t* data, size_t len) {
  auto* p = static_cast<Pdo*>(ctx);
  if (InOperational(p)) return kAbortDeviceState;
  if ((p->cob_id & kCobIdInvalid) == 0) return kAbortUnsupported;  // PDO must be invalid first
  if (e.sub == 0) {
    uint8_t n = data[0];
    if (n > kPdoMaxMapped) return kAbortValueHigh;
    uint32_t bits = 0;
    for (uint8_t i = 0; i < n; ++i) {
      uint32_t a = CheckPdoMapping(*p->od, p->map[i], p->is_rpdo);
      if (a != kAbortNone) return a;
      bits += p->map[i] & 0xFF;
    }
    if (bits > 8u * kFdMaxLen) return kAbortPdoLength;
    return kAbortNone;
  }
  if (p->map_count != 0) return kAbortUnsupported;  // sub 0 must be 0 while entries change
  return CheckPdoMapping(*p->od, GetU32(data), p->is_rpdo);
}

}  // namespace

uint32_t CheckPdoMapping(const ObjectDictionary& od, uint32_t value, bool rpdo) noexcept {
  uint16_t index = static_cast<uint16_t>(value >> 16);
  uint8_t sub = static_cast<uint8_t>(value >> 8);
  uint8_t bits = static_cast<uint8_t>(value);
  uint32_t abort = 0;
  const OdEntry* e = od.Find(index, sub, &abort);
  if (e == nullptr) return abort;
  if (!e->pdo_mappable || !e->is_integer()) return kAbortNotMappable;
  if (rpdo ? !e->writable() : !e->readable()) return kAbortNotMappable;
  if (bits != 8 * e->size) return kAbortParamIncompatible;
  return kAbortNone;
}

template <bool kToPayload, uint8_t... kSizes>
void Pdo::CopyShape(const Ref* refs, uint8_t* payload) noexcept {
  // Entry i at the sum of the sizes before it; a memcpy of a constant size is one load and store.
  size_t i = 0, offset = 0;
  (void)std::initializer_list<int>{(
      (kToPayload ? std::memcpy(payload + offset, refs[i].data, kSizes)
                  : std::memcpy(refs[i].data, payload + offset, kSizes)),
      ++i, offset += kSizes, 0)...};
}

Pdo::ShapeCopy Pdo::FindShapeCopy() const noexcept {
  // The shapes of drives/README.md's PDO maps (both profiles) and the master's compact remap.
  struct Shape {
    uint8_t n;
    uint8_t sizes[6];
    ShapeCopy to_payload, from_payload;
  };
  static constexpr Shape kShapes[] = {
      {1, {1}, &CopyShape<true, 1>, &CopyShape<false, 1>},
      {1, {2}, &CopyShape<true, 2>, &CopyShape<false, 2>},
      {1, {4}, &CopyShape<true, 4>, &CopyShape<false, 4>},
      {2, {2, 2}, &CopyShape<true, 2, 2>, &CopyShape<false, 2, 2>},
      {2, {2, 4}, &CopyShape<true, 2, 4>, &CopyShape<false, 2, 4>},
      {3, {2, 4, 2}, &CopyShape<true, 2, 4, 2>, &CopyShape<false, 2, 4, 2>},
      {3, {2, 4, 4}, &CopyShape<true, 2, 4, 4>, &CopyShape<false, 2, 4, 4>},
      {4, {2, 4, 2, 1}, &CopyShape<true, 2, 4, 2, 1>, &CopyShape<false, 2, 4, 2, 1>},
      {4, {2, 4, 4, 2}, &CopyShape<true, 2, 4, 4, 2>, &CopyShape<false, 2, 4, 4, 2>},
      {6, {2, 4, 4, 2, 2, 1}, &CopyShape<true, 2, 4, 4, 2, 2, 1>,
       &CopyShape<false, 2, 4, 4, 2, 2, 1>},
  };
  for (const Shape& s : kShapes) {
    if (s.n != nrefs_) continue;
    bool same = true;
    for (uint8_t i = 0; i < nrefs_ && same; ++i) same = refs_[i].size == s.sizes[i];
    if (same) return is_rpdo ? s.from_payload : s.to_payload;
  }
  return nullptr;
}

bool Pdo::Rebuild() noexcept {
  nrefs_ = 0;
  length_ = wire_len_ = wire_flags_ = 0;
  mapping_ok_ = false;
  grouped_ = false;
  shape_copy_ = nullptr;
  frame_ = Frame{};
  if (od == nullptr || map_count > kPdoMaxMapped) return false;
  unsigned len = 0;
  for (uint8_t i = 0; i < map_count; ++i) {
    if (CheckPdoMapping(*od, map[i], is_rpdo) != kAbortNone) return false;
    const OdEntry* e =
        od->Find(static_cast<uint16_t>(map[i] >> 16), static_cast<uint8_t>(map[i] >> 8));
    refs_[i] = {static_cast<uint8_t*>(e->data), static_cast<uint8_t>(e->size)};
    len += e->size;
  }
  if (len > kFdMaxLen) return false;
  nrefs_ = map_count;
  // The grouped copies (see slots_).
  grouped_ = true;
  for (uint8_t i = 0; i < nrefs_ && grouped_; ++i) {
    const Ref& a = refs_[i];
    if (a.size != 1 && a.size != 2 && a.size != 4 && a.size != 8) grouped_ = false;
    for (uint8_t j = 0; j < nrefs_ && grouped_; ++j) {
      const Ref& b = refs_[j];
      if (a.size != b.size && a.data < b.data + b.size && b.data < a.data + a.size)
        grouped_ = false;
    }
  }
  if (grouped_) {
    uint8_t n = 0;
    static constexpr uint8_t kSizes[4] = {8, 4, 2, 1};
    for (int g = 0; g < 4; ++g) {
      uint8_t offset = 0;
      for (uint8_t i = 0; i < nrefs_; ++i) {
        if (refs_[i].size == kSizes[g]) slots_[n++] = {refs_[i].data, offset};
        offset = static_cast<uint8_t>(offset + refs_[i].size);
      }
      group_end_[static_cast<size_t>(g)] = n;
    }
  }
  shape_copy_ = FindShapeCopy();
  length_ = static_cast<uint8_t>(len);
  wire_len_ = length_ > kClassicMaxLen ? FdPaddedLength(length_) : length_;
  wire_flags_ = length_ > kClassicMaxLen ? static_cast<uint8_t>(kFlagFd | kFlagBrs) : 0;
  frame_.len = wire_len_;
  frame_.flags = wire_flags_;
  mapping_ok_ = true;
  return true;
}

void Pdo::Register(ObjectDictionary& o, uint8_t node_id) {
  od = &o;
  static const char* kRpdoComm[4] = {
      "RPDO1 communication parameter", "RPDO2 communication parameter",
      "RPDO3 communication parameter", "RPDO4 communication parameter"};
  static const char* kTpdoComm[4] = {
      "TPDO1 communication parameter", "TPDO2 communication parameter",
      "TPDO3 communication parameter", "TPDO4 communication parameter"};
  static const char* kRpdoMap[4] = {"RPDO1 mapping parameter", "RPDO2 mapping parameter",
                                    "RPDO3 mapping parameter", "RPDO4 mapping parameter"};
  static const char* kTpdoMap[4] = {"TPDO1 mapping parameter", "TPDO2 mapping parameter",
                                    "TPDO3 mapping parameter", "TPDO4 mapping parameter"};
  static const char* kMapNames[kPdoMaxMapped] = {
      "Mapped object 1",  "Mapped object 2",  "Mapped object 3",  "Mapped object 4",
      "Mapped object 5",  "Mapped object 6",  "Mapped object 7",  "Mapped object 8",
      "Mapped object 9",  "Mapped object 10", "Mapped object 11", "Mapped object 12",
      "Mapped object 13", "Mapped object 14", "Mapped object 15", "Mapped object 16"};
  static uint8_t kRpdoCommCount = 5, kTpdoCommCount = 6;
  uint16_t comm = static_cast<uint16_t>((is_rpdo ? 0x1400 : 0x1800) + number);
  uint16_t mapi = static_cast<uint16_t>((is_rpdo ? 0x1600 : 0x1A00) + number);
  o.BeginObject(comm, ObjectType::kRecord, is_rpdo ? kRpdoComm[number] : kTpdoComm[number]);
  o.AddEntry(0, "Highest sub-index supported", DataType::kUint8, Access::kConst,
             is_rpdo ? &kRpdoCommCount : &kTpdoCommCount, false, is_rpdo ? 5 : 6);
  uint32_t cob_default = cob_id;  // the owner set the default before Register
  uint8_t type_default = transmission_type;
  OdEntry& c = o.AddEntry(1, "COB-ID used by PDO", DataType::kUint32, Access::kRW, &cob_id, false,
                          cob_default);
  c.hook = CommHook;
  c.hook_ctx = this;
  c.node_id_relative = (cob_default & 0x7FF) == (is_rpdo ? DefaultRpdoCobId(number, node_id)
                                                         : DefaultTpdoCobId(number, node_id));
  OdEntry& t = o.AddEntry(2, "Transmission type", DataType::kUint8, Access::kRW, &transmission_type,
                          false, type_default);
  t.hook = CommHook;
  t.hook_ctx = this;
  if (!is_rpdo) {
    OdEntry& i = o.AddEntry(3, "Inhibit time", DataType::kUint16, Access::kRW, &inhibit_100us);
    i.hook = CommHook;
    i.hook_ctx = this;
  }
  OdEntry& ev = o.AddEntry(5, is_rpdo ? "Event timer" : "Event timer", DataType::kUint16,
                           Access::kRW, &event_timer_ms);
  ev.hook = CommHook;
  ev.hook_ctx = this;
  if (!is_rpdo) {
    OdEntry& s = o.AddEntry(6, "SYNC start value", DataType::kUint8, Access::kRW, &sync_start);
    s.hook = CommHook;
    s.hook_ctx = this;
  }
  std::array<uint32_t, kPdoMaxMapped> map_default = map;
  uint8_t count_default = map_count;
  o.BeginObject(mapi, ObjectType::kRecord, is_rpdo ? kRpdoMap[number] : kTpdoMap[number]);
  OdEntry& n = o.AddEntry(0, "Number of mapped objects", DataType::kUint8, Access::kRW, &map_count,
                          false, count_default);
  n.hook = MapHook;
  n.hook_ctx = this;
  n.has_range = true;
  n.low = 0;
  n.high = kPdoMaxMapped;
  for (int i = 0; i < kPdoMaxMapped; ++i) {
    OdEntry& m = o.AddEntry(static_cast<uint8_t>(i + 1), kMapNames[i], DataType::kUint32,
                            Access::kRW, &map[i], false, map_default[i]);
    m.hook = MapHook;
    m.hook_ctx = this;
  }
}

void Rpdo::ApplyGeneral(const uint8_t* data) noexcept {
  if (grouped_) {
    // Only read through the payload pointer (kToPayload = false copies payload -> OD).
    CopyGroups<false>(slots_.data(), group_end_, const_cast<uint8_t*>(data));
    return;
  }
  // Locals: the stores into the OD may alias this object, which would reload nrefs_ every entry.
  const Ref* r = refs_.data();
  const Ref* const end = r + nrefs_;
  for (; r != end; ++r) {
    CopyMapped(r->data, data, r->size);
    data += r->size;
  }
}

Frame Tpdo::Encode() const noexcept {
  Frame f;
  f.can_id = cob();
  uint8_t* out = f.data;
  const Ref* r = refs_.data();
  const Ref* const end = r + nrefs_;
  for (; r != end; ++r) {
    CopyMapped(out, r->data, r->size);
    out += r->size;
  }
  f.flags = wire_flags_;  // FD (padded) when longer than 8 bytes, computed by Rebuild
  f.len = wire_len_;
  return f;
}

const Frame& Tpdo::EncodeInPlaceGeneral() noexcept {
  frame_.can_id = cob();
  uint8_t* out = frame_.data;
  if (grouped_) {
    CopyGroups<true>(slots_.data(), group_end_, out);
    return frame_;
  }
  const Ref* r = refs_.data();
  const Ref* const end = r + nrefs_;
  for (; r != end; ++r) {
    CopyMapped(out, r->data, r->size);
    out += r->size;
  }
  return frame_;
}

bool Tpdo::AdvanceTimer(uint32_t elapsed_us, FrameSink& tx) noexcept {
  timer_us_ += elapsed_us;
  if (timer_us_ < static_cast<uint64_t>(event_timer_ms) * 1000) return false;
  timer_us_ = 0;
  return tx.Send(EncodeInPlace());
}

}  // namespace rapr::canopen
