#include "hil/bus/can_timing.h"

#include <cmath>

#include "hil/bus/transport.h"

namespace rapr::bus {

FrameBits WorstCaseFrameBits(bool fd, bool brs, bool extended_id, uint8_t len) noexcept {
  const uint32_t total = LinuxCanFrameBits(fd, extended_id, true, true, len);
  if (!fd || !brs) return {total, 0};
  // Nominal phase before the switch: SOF, identifier, RRS/SRR/IDE(/ID ext), FDF, res, BRS.
  const uint32_t arbitration =
      extended_id ? 1 + 11 + 1 + 1 + 18 + 1 + 1 + 1 + 1 : 1 + 11 + 1 + 1 + 1 + 1 + 1;
  const uint32_t stuffed_all =
      StuffedLength((extended_id ? kCanFdFrameHeaderEffBits : kCanFdFrameHeaderSffBits) + len * 8u);
  const uint32_t stuffed_arbitration = StuffedLength(arbitration);
  const uint32_t crc_field = len <= 16 ? kCanFdCrc17FieldBits : kCanFdCrc21FieldBits;
  FrameBits b;
  b.data_bits = (stuffed_all - stuffed_arbitration) + (crc_field - 1);  // CRC delimiter is nominal
  b.nominal_bits = total - b.data_bits;
  return b;
}

FrameBits WorstCaseFrameBits(const canopen::Frame& f) noexcept {
  return WorstCaseFrameBits(f.is_fd(), (f.flags & canopen::kFlagBrs) != 0,
                            (f.can_id & kCanEffFlag) != 0, f.is_rtr() ? 0 : f.len);
}

double WireTime_us(const FrameBits& bits, const BitRates& rates) noexcept {
  double t = 0;
  if (rates.nominal_bps) t += 1e6 * bits.nominal_bits / rates.nominal_bps;
  if (rates.data_bps) t += 1e6 * bits.data_bits / rates.data_bps;
  return t;
}

int64_t WireTime_ns(const FrameBits& bits, const BitRates& rates) noexcept {
  // Exact rational arithmetic: bits * 1e9 / bps, rounded up.
  int64_t t = 0;
  if (rates.nominal_bps)
    t += (int64_t{bits.nominal_bits} * 1'000'000'000 + rates.nominal_bps - 1) / rates.nominal_bps;
  if (rates.data_bps)
    t += (int64_t{bits.data_bits} * 1'000'000'000 + rates.data_bps - 1) / rates.data_bps;
  return t;
}

CycleLoad ComputeCycleLoad(const BusTopology& bus, const CycleTraffic& traffic, double period_us) {
  if (bus.rates.nominal_bps == 0 || (bus.fd && bus.brs && bus.rates.data_bps == 0))
    throw BusError("bus '" + bus.name + "': bit rate is zero");
  if (!(period_us > 0)) throw BusError("bus '" + bus.name + "': cycle period must be > 0 us");
  auto wire_len = [&](uint8_t n, bool fd, const char* what) -> uint8_t {
    if (fd) {
      if (n > canopen::kFdMaxLen)
        throw BusError("bus '" + bus.name + "': " + what + " of " + std::to_string(n) +
                       " bytes exceeds the 64-byte CAN FD payload");
      return canopen::FdPaddedLength(n);
    }
    if (n > canopen::kClassicMaxLen)
      throw BusError("bus '" + bus.name + "' is classic CAN: " + what + " of " + std::to_string(n) +
                     " bytes does not fit in 8 bytes (use CAN FD or split the PDO)");
    return n;
  };
  CycleLoad c;
  c.bus = bus.name;
  c.drives = static_cast<int>(bus.nodes.size());
  const bool sync_fd = bus.fd && traffic.sync_fd;
  const uint8_t sync_len = wire_len(traffic.sync_len, sync_fd, "SYNC");
  c.rpdo_wire_len = wire_len(traffic.rpdo_len, bus.fd, "RPDO");
  c.tpdo_wire_len = wire_len(traffic.tpdo_len, bus.fd, "TPDO");
  c.sync_bits = WorstCaseFrameBits(sync_fd, sync_fd && bus.brs, false, sync_len);
  c.rpdo_bits = WorstCaseFrameBits(bus.fd, bus.fd && bus.brs, false, c.rpdo_wire_len);
  c.tpdo_bits = WorstCaseFrameBits(bus.fd, bus.fd && bus.brs, false, c.tpdo_wire_len);
  c.sync_us = WireTime_us(c.sync_bits, bus.rates);
  c.rpdo_us = WireTime_us(c.rpdo_bits, bus.rates);
  c.tpdo_us = WireTime_us(c.tpdo_bits, bus.rates);
  c.total_us = c.sync_us + c.drives * (c.rpdo_us + c.tpdo_us);
  c.budget_us = period_us;
  c.load = c.total_us / period_us;
  return c;
}

std::vector<BusTopology> DefaultTopology() {
  return {{"leg0", {}, true, true, {1, 2, 3}},
          {"leg1", {}, true, true, {4, 5, 6}},
          {"leg2", {}, true, true, {7, 8, 9}}};
}

std::vector<BusTopology> SingleBusTopology() {
  return {{"bus0", {}, true, true, {1, 2, 3, 4, 5, 6, 7, 8, 9}}};
}

}  // namespace rapr::bus
