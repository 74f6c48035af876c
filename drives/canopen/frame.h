// One CAN / CAN FD frame as rapr-bench carries it between the master, the drives and the transports.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace rapr::canopen {

/// Flags in Frame::flags. Values are Linux's (`<linux/can.h>`): CANFD_BRS 0x01, CANFD_ESI 0x02,
/// CANFD_FDF 0x04. rapr-bench sets kFlagFd on every CAN FD frame (the kernel's CANFD_FDF).
enum FrameFlag : uint8_t {
  kFlagBrs = 0x01,  ///< bit-rate switch: data phase at the data bit rate
  kFlagEsi = 0x02,  ///< error state indicator
  kFlagFd = 0x04,   ///< this is a CAN FD frame (else classic CAN, len <= 8)
};

/// Largest payload of a classic CAN frame and of a CAN FD frame, bytes.
inline constexpr uint8_t kClassicMaxLen = 8;
inline constexpr uint8_t kFdMaxLen = 64;

/// A CAN frame laid out exactly as Linux's `struct canfd_frame` (72 bytes), so a transport can hand it to
/// `sendmmsg` / `recvmmsg` without copying field by field. Only 11-bit identifiers are used by CANopen;
/// `can_id` carries the kernel's flag bits (CAN_EFF_FLAG 0x80000000, CAN_RTR_FLAG 0x40000000,
/// CAN_ERR_FLAG 0x20000000) unchanged.
struct Frame {
  uint32_t can_id = 0;  ///< 11-bit COB-ID (bits 0..10) plus kernel flag bits
  uint8_t len = 0;      ///< payload length in bytes: 0..8 classic, 0..8,12,16,20,24,32,48,64 FD
  uint8_t flags = 0;    ///< FrameFlag bits
  uint8_t res0 = 0;
  uint8_t res1 = 0;
  alignas(8) uint8_t data[kFdMaxLen] = {};

  /// The 11-bit COB-ID without flag bits.
  constexpr uint16_t cob_id() const noexcept { return static_cast<uint16_t>(can_id & 0x7FFu); }
  constexpr bool is_fd() const noexcept { return (flags & kFlagFd) != 0; }
  constexpr bool is_error() const noexcept { return (can_id & 0x20000000u) != 0; }
  constexpr bool is_rtr() const noexcept { return (can_id & 0x40000000u) != 0; }
};
static_assert(sizeof(Frame) == 72, "Frame must match struct canfd_frame");
static_assert(offsetof(Frame, data) == 8, "Frame must match struct canfd_frame");

/// A frame with the bus time it was sent or received at, nanoseconds on the bench clock.
struct TimedFrame {
  Frame frame;
  int64_t time_ns = 0;
};

/// The valid CAN FD payload lengths; returns the smallest valid length >= n (n <= 64), else 0.
constexpr uint8_t FdPaddedLength(size_t n) noexcept {
  if (n <= 8) return static_cast<uint8_t>(n);
  if (n <= 12) return 12;
  if (n <= 16) return 16;
  if (n <= 20) return 20;
  if (n <= 24) return 24;
  if (n <= 32) return 32;
  if (n <= 48) return 48;
  if (n <= 64) return 64;
  return 0;
}

/// FdPaddedLength(len) == len for every uint8_t len, as a table (issue 13: the chain of
/// comparisons ran for every CAN FD frame at the bus, the drive and the master).
struct FdLengthTable {
  bool valid[256];
};
constexpr FdLengthTable MakeFdLengthTable() noexcept {
  FdLengthTable t{};
  for (unsigned n = 0; n < 256; ++n) t.valid[n] = FdPaddedLength(n) == n;
  return t;
}
inline constexpr FdLengthTable kFdLengthTable = MakeFdLengthTable();

/// True when `len` is a length the frame kind allows.
constexpr bool IsValidLength(uint8_t len, bool fd) noexcept {
  return len <= kClassicMaxLen || (fd && kFdLengthTable.valid[len]);
}

}  // namespace rapr::canopen
