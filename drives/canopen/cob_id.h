// CANopen function codes and default COB-IDs (CiA 301, pre-defined connection set), and the frame
// sink protocol objects send through.
#pragma once

#include <cstdint>

#include "drives/canopen/frame.h"

namespace rapr::canopen {

/// Function codes of the pre-defined connection set; the COB-ID is code + node-ID (except NMT,
/// SYNC).
enum class FunctionCode : uint16_t {
  kNmt = 0x000,        ///< NMT module control (node-ID in byte 1)
  kSync = 0x080,       ///< SYNC (0x1005)
  kEmcy = 0x080,       ///< EMCY 0x080 + node (0x1014)
  kTpdo1 = 0x180,      ///< 0x1800
  kRpdo1 = 0x200,      ///< 0x1400
  kTpdo2 = 0x280,      ///< 0x1801
  kRpdo2 = 0x300,      ///< 0x1401
  kTpdo3 = 0x380,      ///< 0x1802
  kRpdo3 = 0x400,      ///< 0x1402
  kTpdo4 = 0x480,      ///< 0x1803
  kRpdo4 = 0x500,      ///< 0x1403
  kSdoTx = 0x580,      ///< SDO server -> client
  kSdoRx = 0x600,      ///< SDO client -> server
  kHeartbeat = 0x700,  ///< heartbeat / boot-up
};

constexpr uint16_t CobId(FunctionCode fc, uint8_t node_id) noexcept {
  return static_cast<uint16_t>(static_cast<uint16_t>(fc) + node_id);
}
/// Default TPDO n (0..3) / RPDO n COB-ID of a node.
constexpr uint16_t DefaultTpdoCobId(int n, uint8_t node_id) noexcept {
  return static_cast<uint16_t>(0x180 + 0x100 * n + node_id);
}
constexpr uint16_t DefaultRpdoCobId(int n, uint8_t node_id) noexcept {
  return static_cast<uint16_t>(0x200 + 0x100 * n + node_id);
}

/// Builds a frame; FD when `fd` or len > 8 (then len is padded to a valid FD length).
inline Frame MakeFrame(uint16_t cob_id, const uint8_t* data, uint8_t len,
                       bool fd = false) noexcept {
  Frame f;
  f.can_id = cob_id & 0x7FFu;
  if (len > kClassicMaxLen) fd = true;
  if (fd) {
    f.flags = kFlagFd | kFlagBrs;
    f.len = FdPaddedLength(len);
  } else {
    f.len = len;
  }
  if (len > 0 && data != nullptr) std::memcpy(f.data, data, len);
  return f;
}

/// Where a protocol object puts the frames it sends. Implementations must not allocate or throw.
class FrameSink {
 public:
  /// Returns false when the frame could not be queued (it is then lost, as on a full CAN queue).
  virtual bool Send(const Frame& frame) noexcept = 0;

 protected:
  ~FrameSink() = default;
};

inline void PutU16(uint8_t* p, uint16_t v) noexcept {
  p[0] = static_cast<uint8_t>(v);
  p[1] = static_cast<uint8_t>(v >> 8);
}
inline void PutU32(uint8_t* p, uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}
inline uint16_t GetU16(const uint8_t* p) noexcept {
  return static_cast<uint16_t>(p[0] | (p[1] << 8));
}
inline uint32_t GetU32(const uint8_t* p) noexcept {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
         (static_cast<uint32_t>(p[2]) << 16) | (static_cast<uint32_t>(p[3]) << 24);
}

}  // namespace rapr::canopen
