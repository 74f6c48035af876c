#include "drives/canopen/od.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>

namespace rapr::canopen {

const char* SdoAbortText(uint32_t code) noexcept {
  switch (code) {
    case kAbortNone:
      return "no abort";
    case kAbortToggle:
      return "toggle bit not alternated";
    case kAbortTimeout:
      return "SDO protocol timed out";
    case kAbortCommand:
      return "client/server command specifier not valid or unknown";
    case kAbortOutOfMemory:
      return "out of memory";
    case kAbortUnsupported:
      return "unsupported access to an object";
    case kAbortWriteOnly:
      return "attempt to read a write only object";
    case kAbortReadOnly:
      return "attempt to write a read only object";
    case kAbortNoObject:
      return "object does not exist in the object dictionary";
    case kAbortNotMappable:
      return "object cannot be mapped to the PDO";
    case kAbortPdoLength:
      return "number and length of mapped objects exceed PDO length";
    case kAbortParamIncompatible:
      return "general parameter incompatibility";
    case kAbortLength:
      return "data type does not match, length of service parameter does not match";
    case kAbortLengthHigh:
      return "length of service parameter too high";
    case kAbortLengthLow:
      return "length of service parameter too low";
    case kAbortNoSub:
      return "sub-index does not exist";
    case kAbortValueRange:
      return "invalid value for parameter";
    case kAbortValueHigh:
      return "value of parameter written too high";
    case kAbortValueLow:
      return "value of parameter written too low";
    case kAbortGeneral:
      return "general error";
    case kAbortDeviceState:
      return "data cannot be transferred because of the present device state";
    default:
      return "unknown abort code";
  }
}

uint16_t DataTypeSize(DataType t) noexcept {
  switch (t) {
    case DataType::kBoolean:
    case DataType::kInt8:
    case DataType::kUint8:
      return 1;
    case DataType::kInt16:
    case DataType::kUint16:
      return 2;
    case DataType::kInt32:
    case DataType::kUint32:
      return 4;
    case DataType::kInt64:
    case DataType::kUint64:
      return 8;
    default:
      return 0;
  }
}

void ObjectDictionary::BeginObject(uint16_t index, ObjectType type, const char* name) {
  OdObject o;
  o.index = index;
  o.type = type;
  o.name = name;
  o.first = static_cast<uint32_t>(entries_.size());
  objects_.push_back(o);
}

OdEntry& ObjectDictionary::AddEntry(uint8_t sub, const char* name, DataType type, Access access,
                                    void* data, bool pdo_mappable, int64_t default_value) {
  if (objects_.empty()) throw std::logic_error("od: AddEntry before BeginObject");
  OdEntry e;
  e.index = objects_.back().index;
  e.sub = sub;
  e.type = type;
  e.access = access;
  e.pdo_mappable = pdo_mappable;
  e.name = name;
  e.data = data;
  e.size = DataTypeSize(type);
  e.default_value = default_value;
  entries_.push_back(e);
  objects_.back().count++;
  SetInt(entries_.back(), default_value);
  return entries_.back();
}

OdEntry& ObjectDictionary::AddString(uint8_t sub, const char* name, DataType type, Access access,
                                     char* data, uint16_t capacity, uint16_t* length,
                                     const char* default_string) {
  OdEntry& e = AddEntry(sub, name, type, access, nullptr);
  e.data = data;
  e.size = capacity;
  e.length = length;
  e.default_string = default_string;
  size_t n = std::min<size_t>(std::strlen(default_string), capacity);
  std::memcpy(data, default_string, n);
  *length = static_cast<uint16_t>(n);
  return e;
}

OdEntry& ObjectDictionary::AddVar(uint16_t index, const char* name, DataType type, Access access,
                                  void* data, bool pdo_mappable, int64_t default_value) {
  BeginObject(index, ObjectType::kVar, name);
  return AddEntry(0, name, type, access, data, pdo_mappable, default_value);
}

void ObjectDictionary::Finish() {
  std::vector<OdObject> objs = objects_;
  std::stable_sort(objs.begin(), objs.end(),
                   [](const OdObject& a, const OdObject& b) { return a.index < b.index; });
  std::vector<OdEntry> sorted;
  sorted.reserve(entries_.size());
  for (size_t i = 0; i < objs.size(); ++i) {
    if (i > 0 && objs[i].index == objs[i - 1].index)
      throw std::logic_error("od: duplicate index " + std::to_string(objs[i].index));
    uint32_t first = static_cast<uint32_t>(sorted.size());
    for (uint32_t k = 0; k < objs[i].count; ++k) sorted.push_back(entries_[objs[i].first + k]);
    std::stable_sort(sorted.begin() + first, sorted.end(),
                     [](const OdEntry& a, const OdEntry& b) { return a.sub < b.sub; });
    objs[i].first = first;
  }
  entries_ = std::move(sorted);
  objects_ = std::move(objs);
}

const OdObject* ObjectDictionary::FindObject(uint16_t index) const noexcept {
  auto it = std::lower_bound(objects_.begin(), objects_.end(), index,
                             [](const OdObject& o, uint16_t i) { return o.index < i; });
  if (it == objects_.end() || it->index != index) return nullptr;
  return &*it;
}

const OdEntry* ObjectDictionary::Find(uint16_t index, uint8_t sub, uint32_t* abort) const noexcept {
  const OdObject* o = FindObject(index);
  if (o == nullptr) {
    if (abort) *abort = kAbortNoObject;
    return nullptr;
  }
  for (uint32_t k = 0; k < o->count; ++k) {
    const OdEntry& e = entries_[o->first + k];
    if (e.sub == sub) return &e;
  }
  if (abort) *abort = kAbortNoSub;
  return nullptr;
}

OdEntry* ObjectDictionary::Find(uint16_t index, uint8_t sub, uint32_t* abort) noexcept {
  return const_cast<OdEntry*>(static_cast<const ObjectDictionary*>(this)->Find(index, sub, abort));
}

int64_t ObjectDictionary::GetInt(const OdEntry& e) noexcept {
  if (!e.is_integer() || e.data == nullptr) return 0;
  switch (e.type) {
    case DataType::kBoolean:
    case DataType::kUint8:
      return *static_cast<const uint8_t*>(e.data);
    case DataType::kInt8:
      return *static_cast<const int8_t*>(e.data);
    case DataType::kUint16:
      return *static_cast<const uint16_t*>(e.data);
    case DataType::kInt16:
      return *static_cast<const int16_t*>(e.data);
    case DataType::kUint32:
      return *static_cast<const uint32_t*>(e.data);
    case DataType::kInt32:
      return *static_cast<const int32_t*>(e.data);
    case DataType::kUint64:
      return static_cast<int64_t>(*static_cast<const uint64_t*>(e.data));
    case DataType::kInt64:
      return *static_cast<const int64_t*>(e.data);
    default:
      return 0;
  }
}

void ObjectDictionary::SetInt(OdEntry& e, int64_t v) noexcept {
  if (!e.is_integer() || e.data == nullptr) return;
  uint64_t u = static_cast<uint64_t>(v);
  std::memcpy(e.data, &u, e.size);  // little-endian: the low bytes
}

size_t ObjectDictionary::Read(const OdEntry& e, uint8_t* out, size_t cap,
                              uint32_t* abort) const noexcept {
  if (!e.readable()) {
    *abort = kAbortWriteOnly;
    return 0;
  }
  size_t n = e.value_length();
  if (n > cap) {
    *abort = kAbortOutOfMemory;
    return 0;
  }
  if (n > 0) std::memcpy(out, e.data, n);
  *abort = kAbortNone;
  return n;
}

uint32_t ObjectDictionary::Write(OdEntry& e, const uint8_t* data, size_t len,
                                 bool check_access) noexcept {
  if (check_access && !e.writable()) return kAbortReadOnly;
  if (e.is_integer()) {
    if (len != e.size) return len > e.size ? kAbortLengthHigh : kAbortLengthLow;
    int64_t v = 0;
    uint64_t u = 0;
    std::memcpy(&u, data, len);
    if (e.is_signed() && len < 8) {
      uint64_t sign = 1ull << (8 * len - 1);
      u = (u ^ sign) - sign;  // sign-extend
    }
    v = static_cast<int64_t>(u);
    if (e.type == DataType::kBoolean && v > 1) return kAbortValueRange;
    if (e.has_range) {
      if (v > e.high) return kAbortValueHigh;
      if (v < e.low) return kAbortValueLow;
    }
  } else if (len > e.size) {
    return kAbortLengthHigh;
  }
  if (e.hook) {
    uint32_t a = e.hook(e.hook_ctx, e, data, len);
    if (a != kAbortNone) return a;
  }
  if (len > 0) std::memcpy(e.data, data, len);
  if (e.length) *e.length = static_cast<uint16_t>(len);
  return kAbortNone;
}

void ObjectDictionary::RestoreDefaults(uint16_t first, uint16_t last) noexcept {
  for (auto& e : entries_) {
    if (e.index < first || e.index > last) continue;
    if (e.is_integer()) {
      SetInt(e, e.default_value);
    } else if (e.default_string && e.length) {
      size_t n = std::min<size_t>(std::strlen(e.default_string), e.size);
      std::memcpy(e.data, e.default_string, n);
      *e.length = static_cast<uint16_t>(n);
    }
  }
}

}  // namespace rapr::canopen
