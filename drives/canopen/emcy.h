// EMCY producer (CiA 301 §7.2.7): COB-ID 0x1014, error register 0x1001, pre-defined error field
// 0x1003.
#pragma once

#include <array>
#include <cstdint>

#include "drives/canopen/cob_id.h"

namespace rapr::canopen {

/// Error codes used by the emulated drive (CiA 301 / CiA 402 tables); bus values.
enum EmcyCode : uint16_t {
  kEmcyNoError = 0x0000,  ///< error reset / no error
  kEmcyGeneric = 0x1000,
  kEmcyOverload = 0x2310,       ///< continuous over-current (I²t overload)
  kEmcyCommunication = 0x8100,  ///< communication, generic: SYNC timeout (as CANopenNode)
  kEmcyHeartbeat = 0x8130,      ///< life guard / heartbeat error
  kEmcyPdoLength = 0x8210,      ///< PDO not processed due to length error
  kEmcyPdoLengthExceeded = 0x8220,
  kEmcySyncLength = 0x8240,      ///< unexpected SYNC data length
  kEmcyRpdoTimeout = 0x8250,     ///< RPDO timeout (deadline monitoring, 0x140x:5)
  kEmcyOverspeed = 0x8400,       ///< velocity speed controller (overspeed)
  kEmcyFollowingError = 0x8611,  ///< following error
};

/// Error register bits (0x1001).
enum ErrorRegisterBit : uint8_t {
  kErrRegGeneric = 0x01,
  kErrRegCurrent = 0x02,
  kErrRegVoltage = 0x04,
  kErrRegTemperature = 0x08,
  kErrRegCommunication = 0x10,
  kErrRegProfile = 0x20,
  kErrRegManufacturer = 0x80,
};

/// A decoded EMCY frame.
struct EmcyMessage {
  uint8_t node_id = 0;
  uint16_t code = 0;
  uint8_t error_register = 0;
  uint8_t manufacturer[5] = {};
};
/// Decodes an EMCY frame (COB-ID 0x081..0x0FF, 8 bytes); false for anything else.
bool DecodeEmcy(const Frame& f, EmcyMessage* out) noexcept;

class EmcyProducer {
 public:
  static constexpr int kHistory = 8;
  uint32_t cob_id = 0;                       ///< 0x1014 (bit 31 = invalid)
  uint8_t error_register = 0;                ///< 0x1001
  uint8_t history_count = 0;                 ///< 0x1003 sub 0 (write 0 clears)
  std::array<uint32_t, kHistory> history{};  ///< 0x1003 sub 1.. (newest first): code | info << 16

  /// Queues an EMCY: sets `reg_bits` (generic bit added when any set) and records the code.
  void Raise(uint16_t code, uint8_t reg_bits, uint16_t info = 0) noexcept;
  /// Clears `reg_bits`; when the register becomes 0 queues the "error reset" EMCY 0x0000.
  void Clear(uint8_t reg_bits) noexcept;
  /// Sends the queued frames.
  void Flush(FrameSink& tx) noexcept {
    if (pending_ != 0) SendPending(tx);  // nothing queued: nothing to do (inline)
  }
  void Reset() noexcept {
    error_register = 0;
    pending_ = 0;
  }
  uint32_t sent() const noexcept { return sent_; }

 private:
  void SendPending(FrameSink& tx) noexcept;
  struct Pending {
    uint16_t code;
    uint8_t reg;
    uint16_t info;
  };
  std::array<Pending, 8> queue_{};
  uint8_t pending_ = 0;
  uint32_t sent_ = 0;
};

}  // namespace rapr::canopen
