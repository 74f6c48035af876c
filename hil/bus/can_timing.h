// Time on the wire of CAN and CAN FD frames with worst-case bit stuffing, and per-cycle bus load.
//
// The bit counts are those of Linux's include/linux/can/length.h (`can_frame_bits(is_fd, is_eff,
// bitstuffing=true, intermission=true, len)`): worst-case dynamic stuffing of everything from SOF
// to the end of the data field (classic: to the end of the CRC sequence), CAN FD's fixed stuff
// bits, the footer (ACK slot, ACK delimiter, 7-bit EOF) and the 3-bit intermission.
//
// With BRS the kernel's count is split into a nominal (arbitration) and a data phase: the nominal
// phase is SOF .. BRS (17 bits SFF, 36 bits EFF, with their worst-case stuff bits) plus the CRC
// delimiter, the footer and the intermission; the data phase is ESI, DLC, data, stuff count, CRC
// and fixed stuff bits. The sum is always exactly the kernel's figure.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "drives/canopen/frame.h"

namespace rapr::bus {

/// Bit counts from Linux's can/length.h.
inline constexpr uint32_t kCanFrameHeaderSffBits = 19;    ///< CAN_FRAME_HEADER_SFF_BITS
inline constexpr uint32_t kCanFrameHeaderEffBits = 39;    ///< CAN_FRAME_HEADER_EFF_BITS
inline constexpr uint32_t kCanFdFrameHeaderSffBits = 22;  ///< CANFD_FRAME_HEADER_SFF_BITS
inline constexpr uint32_t kCanFdFrameHeaderEffBits = 41;  ///< CANFD_FRAME_HEADER_EFF_BITS
inline constexpr uint32_t kCanFrameCrcFieldBits =
    16;  ///< CAN_FRAME_CRC_FIELD_BITS (CRC15 + delimiter)
inline constexpr uint32_t kCanFdCrc17FieldBits = 28;  ///< CANFD_FRAME_CRC17_FIELD_BITS (len <= 16)
inline constexpr uint32_t kCanFdCrc21FieldBits = 33;  ///< CANFD_FRAME_CRC21_FIELD_BITS (len > 16)
inline constexpr uint32_t kCanFrameFooterBits = 9;    ///< CAN_FRAME_FOOTER_BITS
inline constexpr uint32_t kCanIntermissionBits = 3;   ///< CAN_INTERMISSION_BITS

/// can_bitstuffing_len(): worst case, one stuff bit every four bits after the first.
constexpr uint32_t StuffedLength(uint32_t destuffed_bits) noexcept {
  return destuffed_bits == 0 ? 0 : destuffed_bits + (destuffed_bits - 1) / 4;
}

/// Exactly Linux's can_frame_bits(is_fd, is_eff, bitstuffing, intermission, data_len).
constexpr uint32_t LinuxCanFrameBits(bool is_fd, bool is_eff, bool bitstuffing, bool intermission,
                                     uint32_t data_len) noexcept {
  const uint32_t tail = kCanFrameFooterBits + (intermission ? kCanIntermissionBits : 0);
  if (is_fd) {
    const uint32_t stuffed =
        (is_eff ? kCanFdFrameHeaderEffBits : kCanFdFrameHeaderSffBits) + data_len * 8;
    return (bitstuffing ? StuffedLength(stuffed) : stuffed) +
           (data_len <= 16 ? kCanFdCrc17FieldBits : kCanFdCrc21FieldBits) + tail;
  }
  const uint32_t stuffed = (is_eff ? kCanFrameHeaderEffBits : kCanFrameHeaderSffBits) +
                           data_len * 8 + kCanFrameCrcFieldBits;
  return (bitstuffing ? StuffedLength(stuffed) : stuffed) + tail;
}

/// Bit rates of one bus, bit/s. `data_bps` is used only by CAN FD frames with BRS.
struct BitRates {
  uint32_t nominal_bps = 1'000'000;
  uint32_t data_bps = 8'000'000;
};

/// Worst-case bits of one frame, split by phase. total() == LinuxCanFrameBits(fd, eff, true, true,
/// len).
struct FrameBits {
  uint32_t nominal_bits = 0;  ///< sent at the nominal bit rate
  uint32_t data_bits = 0;     ///< sent at the data bit rate (0 unless CAN FD with BRS)
  constexpr uint32_t total() const noexcept { return nominal_bits + data_bits; }
};

/// Worst-case bits (stuffing and intermission included) of a frame of `len` payload bytes.
/// `len` must be a valid length for the kind (canopen::IsValidLength); others are not checked.
FrameBits WorstCaseFrameBits(bool fd, bool brs, bool extended_id, uint8_t len) noexcept;
/// The same for a frame as carried (FD, BRS, EFF flags and len taken from it).
FrameBits WorstCaseFrameBits(const canopen::Frame& f) noexcept;

/// Time on the wire, nanoseconds (rounded up) and microseconds.
int64_t WireTime_ns(const FrameBits& bits, const BitRates& rates) noexcept;
double WireTime_us(const FrameBits& bits, const BitRates& rates) noexcept;
inline int64_t WireTime_ns(const canopen::Frame& f, const BitRates& rates) noexcept {
  return WireTime_ns(WorstCaseFrameBits(f), rates);
}

/// One bus of a topology: its rates, its kind and the drives (CANopen node ids) on it.
struct BusTopology {
  std::string name;            ///< e.g. "leg0"
  BitRates rates;              ///< nominal / data bit rates
  bool fd = true;              ///< CAN FD (else classic CAN: no frame above 8 bytes)
  bool brs = true;             ///< CAN FD frames switch to the data bit rate
  std::vector<uint8_t> nodes;  ///< drives on this bus
};

/// What one cycle puts on each bus: one SYNC, one RPDO per drive (master -> drive) and one TPDO per
/// drive (drive -> master). Payload sizes in bytes before FD padding.
struct CycleTraffic {
  uint8_t sync_len = 0;   ///< SYNC (COB-ID 0x080): 0 bytes, or 1 with a counter (1006h/1019h)
  bool sync_fd = false;   ///< SYNC as a CAN FD frame (else classic, the CiA 301 form)
  uint8_t rpdo_len = 4;   ///< compact: 6040h controlword (2) + 6071h target torque (2)
  uint8_t tpdo_len = 12;  ///< 6041h (2) + 6064h (4) + 606Ch (4) + 6077h (2)
};
/// RPDO payloads: compact (6040h, 6071h) and the full CSP/CST map (6040h, 607Ah, 60FFh, 6071h,
/// 6072h, 6060h = 2+4+4+2+2+1 = 15 bytes, padded to 16 on CAN FD).
inline constexpr uint8_t kRpdoCompactLen = 4;
inline constexpr uint8_t kRpdoFullLen = 15;
inline constexpr uint8_t kTpdoCompactLen = 12;

/// Worst-case figures for one bus and one cycle.
struct CycleLoad {
  std::string bus;
  int drives = 0;
  uint8_t rpdo_wire_len = 0, tpdo_wire_len = 0;  ///< after FD padding
  FrameBits sync_bits, rpdo_bits, tpdo_bits;     ///< per frame
  double sync_us = 0, rpdo_us = 0, tpdo_us = 0;  ///< per frame
  double total_us = 0;                           ///< SYNC + all RPDOs + all TPDOs
  double budget_us = 0;                          ///< the cycle period
  double load = 0;                               ///< total_us / budget_us
  bool fits() const noexcept { return total_us <= budget_us; }
};

/// Computes the cycle's worst-case wire time on `bus`. @throws BusError when a payload does not fit
/// the bus kind (e.g. a 12-byte TPDO on classic CAN) or a rate is zero, naming the bus.
CycleLoad ComputeCycleLoad(const BusTopology& bus, const CycleTraffic& traffic,
                           double period_us = 500.0);

/// The default topology: one CAN FD bus per leg (leg0: nodes 1-3, leg1: 4-6, leg2: 7-9), 1 / 8
/// Mbit/s.
std::vector<BusTopology> DefaultTopology();
/// All nine drives on one CAN FD bus "bus0" at 1 / 8 Mbit/s.
std::vector<BusTopology> SingleBusTopology();

}  // namespace rapr::bus
