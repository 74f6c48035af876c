// The object dictionary (CiA 301 §7.4): typed entries with access, PDO-mappable flag, value range
// and default, stored in the owner's memory. Built once at construction (allocates then); lookups,
// reads and writes afterwards allocate nothing and never throw.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "the OD stores values natively and CANopen is little-endian");

namespace rapr::canopen {

/// CiA 301 data type indices (the values the EDS DataType field uses).
enum class DataType : uint16_t {
  kBoolean = 0x0001,
  kInt8 = 0x0002,
  kInt16 = 0x0003,
  kInt32 = 0x0004,
  kUint8 = 0x0005,
  kUint16 = 0x0006,
  kUint32 = 0x0007,
  kVisibleString = 0x0009,
  kDomain = 0x000F,
  kInt64 = 0x0015,
  kUint64 = 0x001B,
};

/// CiA 306 object types.
enum class ObjectType : uint8_t { kVar = 0x07, kArray = 0x08, kRecord = 0x09 };

enum class Access : uint8_t { kRO, kWO, kRW, kConst };

/// SDO abort codes (CiA 301 §7.2.4.3.17); the values are the bus values.
enum SdoAbort : uint32_t {
  kAbortNone = 0,
  kAbortToggle = 0x05030000,
  kAbortTimeout = 0x05040000,
  kAbortCommand = 0x05040001,
  kAbortOutOfMemory = 0x05040005,
  kAbortUnsupported = 0x06010000,
  kAbortWriteOnly = 0x06010001,
  kAbortReadOnly = 0x06010002,
  kAbortNoObject = 0x06020000,
  kAbortNotMappable = 0x06040041,
  kAbortPdoLength = 0x06040042,
  kAbortParamIncompatible = 0x06040043,
  kAbortLength = 0x06070010,
  kAbortLengthHigh = 0x06070012,
  kAbortLengthLow = 0x06070013,
  kAbortNoSub = 0x06090011,
  kAbortValueRange = 0x06090030,
  kAbortValueHigh = 0x06090031,
  kAbortValueLow = 0x06090032,
  kAbortGeneral = 0x08000000,
  kAbortDeviceState = 0x08000022,
};

/// Short text of an abort code, for logs and the conformance table.
const char* SdoAbortText(uint32_t code) noexcept;

struct OdEntry;
/// Called before a write is stored. Returns kAbortNone to accept (the OD then stores `data`) or an
/// abort.
using OdWriteHook = uint32_t (*)(void* ctx, const OdEntry& entry, const uint8_t* data, size_t len);

/// One sub-index.
struct OdEntry {
  uint16_t index = 0;
  uint8_t sub = 0;
  DataType type = DataType::kUint8;
  Access access = Access::kRO;
  bool pdo_mappable = false;
  const char* name = "";       ///< EDS ParameterName (static storage)
  void* data = nullptr;        ///< value storage (owner's memory), native byte order
  uint16_t size = 0;           ///< bytes (strings/domains: capacity)
  uint16_t* length = nullptr;  ///< strings/domains: current length (else nullptr)
  bool has_range = false;
  int64_t low = 0, high = 0;             ///< inclusive value range when has_range
  int64_t default_value = 0;             ///< integers: default
  const char* default_string = nullptr;  ///< strings: default
  bool node_id_relative = false;         ///< EDS: default is "$NODEID+..."
  OdWriteHook hook = nullptr;
  void* hook_ctx = nullptr;

  bool readable() const noexcept { return access != Access::kWO; }
  bool writable() const noexcept { return access == Access::kRW || access == Access::kWO; }
  bool is_integer() const noexcept {
    return type != DataType::kVisibleString && type != DataType::kDomain;
  }
  bool is_signed() const noexcept {
    return type == DataType::kInt8 || type == DataType::kInt16 || type == DataType::kInt32 ||
           type == DataType::kInt64;
  }
  /// Current length in bytes of the value (strings: their length).
  uint16_t value_length() const noexcept { return length ? *length : size; }
};

/// One index (a VAR, ARRAY or RECORD) and its sub-indices.
struct OdObject {
  uint16_t index = 0;
  ObjectType type = ObjectType::kVar;
  const char* name = "";
  uint32_t first = 0;  ///< first entry in ObjectDictionary::entries()
  uint32_t count = 0;
};

/// Byte size of an integer data type (0 for strings/domains).
uint16_t DataTypeSize(DataType t) noexcept;

class ObjectDictionary {
 public:
  /// Starts a new object; following AddEntry calls add its sub-indices (sub 0 first).
  void BeginObject(uint16_t index, ObjectType type, const char* name);
  /// Adds a sub-index to the current object. `data` must outlive the OD.
  OdEntry& AddEntry(uint8_t sub, const char* name, DataType type, Access access, void* data,
                    bool pdo_mappable = false, int64_t default_value = 0);
  /// Adds a string sub-index of capacity `capacity` with its current length in `*length`.
  OdEntry& AddString(uint8_t sub, const char* name, DataType type, Access access, char* data,
                     uint16_t capacity, uint16_t* length, const char* default_string);
  /// Convenience: an object with one VAR entry (sub 0).
  OdEntry& AddVar(uint16_t index, const char* name, DataType type, Access access, void* data,
                  bool pdo_mappable = false, int64_t default_value = 0);
  /// Sorts the objects; call once after the last Add. Throws std::logic_error on a duplicate index.
  void Finish();

  /// nullptr and *abort = kAbortNoObject / kAbortNoSub when absent. Never throws.
  const OdEntry* Find(uint16_t index, uint8_t sub, uint32_t* abort = nullptr) const noexcept;
  OdEntry* Find(uint16_t index, uint8_t sub, uint32_t* abort = nullptr) noexcept;
  const OdObject* FindObject(uint16_t index) const noexcept;

  /// SDO-style read of the value (little-endian bytes) into out[0..cap). Returns bytes or 0 +
  /// abort.
  size_t Read(const OdEntry& e, uint8_t* out, size_t cap, uint32_t* abort) const noexcept;
  /// SDO-style write: checks access, length, range and the hook, then stores. Returns the abort
  /// code. `check_access` false lets the owner write read-only values (e.g. resets) — still range
  /// checked.
  uint32_t Write(OdEntry& e, const uint8_t* data, size_t len, bool check_access = true) noexcept;

  /// Integer value of an entry (sign-extended for signed types).
  static int64_t GetInt(const OdEntry& e) noexcept;
  /// Stores an integer without checks (the owner's own updates).
  static void SetInt(OdEntry& e, int64_t v) noexcept;

  /// Restores the defaults of all entries with index in [first, last].
  void RestoreDefaults(uint16_t first, uint16_t last) noexcept;

  const std::vector<OdEntry>& entries() const noexcept { return entries_; }
  const std::vector<OdObject>& objects() const noexcept { return objects_; }

 private:
  std::vector<OdEntry> entries_;
  std::vector<OdObject> objects_;
};

}  // namespace rapr::canopen
