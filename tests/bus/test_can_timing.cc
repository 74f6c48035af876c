// Frame wire times and bus loads against values computed by hand from Linux's can/length.h.
#include <catch2/catch.hpp>

#include "hil/bus/can_timing.h"
#include "hil/bus/transport.h"

using namespace rapr::bus;

TEST_CASE("LinuxCanFrameBits matches hand-computed can_frame_bits()", "[timing]") {
  // Classic SFF, 8 bytes: stuffed(19 + 64 + 16 = 99) = 99 + 98/4 = 123; + 9 footer + 3 IFS = 135.
  CHECK(LinuxCanFrameBits(false, false, true, true, 8) == 135);
  // Without stuffing: 99 + 12 = 111.
  CHECK(LinuxCanFrameBits(false, false, false, true, 8) == 111);
  // Classic SFF, 0 bytes (SYNC): stuffed(35) = 35 + 8 = 43; + 12 = 55.
  CHECK(LinuxCanFrameBits(false, false, true, true, 0) == 55);
  // Classic EFF, 8 bytes: stuffed(39+64+16 = 119) = 119 + 29 = 148; + 12 = 160.
  CHECK(LinuxCanFrameBits(false, true, true, true, 8) == 160);
  // FD SFF, 16 bytes: stuffed(22 + 128 = 150) = 150 + 37 = 187; + CRC17 28 + 12 = 227.
  CHECK(LinuxCanFrameBits(true, false, true, true, 16) == 227);
  // FD SFF, 64 bytes: stuffed(22 + 512 = 534) = 534 + 133 = 667; + CRC21 33 + 12 = 712.
  CHECK(LinuxCanFrameBits(true, false, true, true, 64) == 712);
  // FD SFF, 20 bytes switches to CRC21: stuffed(182) = 182 + 45 = 227; + 33 + 12 = 272.
  CHECK(LinuxCanFrameBits(true, false, true, true, 20) == 272);
  // can_frame_bytes(): CANFD_FRAME_LEN_MAX = ceil((41 + 512 + 33 + 12) / 8) = ceil(598/8) = 75
  // bytes.
  CHECK((LinuxCanFrameBits(true, true, false, true, 64) + 7) / 8 == 75);
  // CAN_FRAME_LEN_MAX = ceil((39 + 64 + 16 + 12) / 8) = ceil(131/8) = 17 bytes.
  CHECK((LinuxCanFrameBits(false, true, false, true, 8) + 7) / 8 == 17);
}

TEST_CASE("BRS split: nominal + data bits sum to the kernel's count", "[timing]") {
  for (uint8_t len : {0, 1, 4, 8, 12, 16, 20, 24, 32, 48, 64}) {
    for (bool eff : {false, true}) {
      const FrameBits b = WorstCaseFrameBits(true, true, eff, len);
      CHECK(b.total() == LinuxCanFrameBits(true, eff, true, true, len));
      CHECK(b.data_bits > 0);
      const FrameBits nb = WorstCaseFrameBits(true, false, eff, len);
      CHECK(nb.data_bits == 0);
      CHECK(nb.nominal_bits == b.total());
    }
  }
  // FD SFF 16 bytes with BRS: arbitration 17 bits -> stuffed 21; data = (187 - 21) + (28 - 1) =
  // 193; nominal = 21 + 1 (CRC delimiter) + 9 + 3 = 34.
  const FrameBits b16 = WorstCaseFrameBits(true, true, false, 16);
  CHECK(b16.nominal_bits == 34);
  CHECK(b16.data_bits == 193);
  // 1 / 8 Mbit/s: 34 us + 193 / 8 us = 58.125 us.
  CHECK(WireTime_us(b16, BitRates{1'000'000, 8'000'000}) == Approx(58.125));
  CHECK(WireTime_ns(b16, BitRates{1'000'000, 8'000'000}) == 58125);
  // FD 12 bytes: stuffed(118) = 147; data = 126 + 27 = 153 -> 19.125 us; total 53.125 us.
  CHECK(WireTime_us(WorstCaseFrameBits(true, true, false, 12), BitRates{}) == Approx(53.125));
  // FD 4 bytes: stuffed(54) = 67; data = 46 + 27 = 73 -> 9.125 us; total 43.125 us.
  CHECK(WireTime_us(WorstCaseFrameBits(true, true, false, 4), BitRates{}) == Approx(43.125));
  // EFF 8 bytes FD: arbitration 36 -> 36 + 8 = 44; stuffed(41 + 64 = 105) = 131; data = 87 + 27 =
  // 114.
  const FrameBits e8 = WorstCaseFrameBits(true, true, true, 8);
  CHECK(e8.nominal_bits == 44 + 13);
  CHECK(e8.data_bits == 114);
}

TEST_CASE("Frame-based wire time reads the flags", "[timing]") {
  rapr::canopen::Frame f;
  f.can_id = 0x181;
  f.len = 12;
  f.flags = rapr::canopen::kFlagFd | rapr::canopen::kFlagBrs;
  CHECK(WireTime_ns(f, BitRates{}) == 53125);
  f.flags = rapr::canopen::kFlagFd;  // no BRS: 147 + 28 + 12 = 187 bits at 1 Mbit/s
  CHECK(WireTime_ns(f, BitRates{}) == 187000);
  f.flags = 0;
  f.len = 8;  // classic 8 bytes: 135 bits
  CHECK(WireTime_ns(f, BitRates{}) == 135000);
}

TEST_CASE("Default topology (3 drives per CAN FD bus at 1/8 Mbit/s) fits 500 us", "[timing]") {
  CycleTraffic full;
  full.rpdo_len = kRpdoFullLen;  // 15 -> 16 on FD
  full.tpdo_len = kTpdoCompactLen;
  for (const BusTopology& bus : DefaultTopology()) {
    const CycleLoad c = ComputeCycleLoad(bus, full, 500.0);
    CHECK(c.drives == 3);
    CHECK(c.rpdo_wire_len == 16);
    CHECK(c.tpdo_wire_len == 12);
    CHECK(c.sync_us == Approx(55.0));  // classic SYNC, 0 bytes, 55 bits at 1 Mbit/s
    // 55 + 3 * (58.125 + 53.125) = 388.75 us -> 77.75 % of 500 us.
    CHECK(c.total_us == Approx(388.75));
    CHECK(c.load == Approx(0.7775));
    CHECK(c.fits());
  }
  CycleTraffic compact;  // RPDO 4 bytes: 55 + 3 * (43.125 + 53.125) = 343.75 us
  CHECK(ComputeCycleLoad(DefaultTopology()[0], compact).total_us == Approx(343.75));
}

TEST_CASE("Nine drives on one CAN FD bus do not fit 500 us", "[timing]") {
  CycleTraffic full;
  full.rpdo_len = kRpdoFullLen;
  const CycleLoad c = ComputeCycleLoad(SingleBusTopology()[0], full, 500.0);
  CHECK(c.drives == 9);
  // 55 + 9 * 111.25 = 1056.25 us.
  CHECK(c.total_us == Approx(1056.25));
  CHECK_FALSE(c.fits());
  CycleTraffic compact;  // 55 + 9 * 96.25 = 921.25 us: still 184 %
  const CycleLoad cc = ComputeCycleLoad(SingleBusTopology()[0], compact, 500.0);
  CHECK(cc.total_us == Approx(921.25));
  CHECK_FALSE(cc.fits());
  // An FD SYNC (0 bytes, BRS): nominal 34, data (27 - 21) + 27 = 33 -> 38.125 us.
  CycleTraffic fdsync = compact;
  fdsync.sync_fd = true;
  CHECK(ComputeCycleLoad(SingleBusTopology()[0], fdsync).sync_us == Approx(38.125));
}

TEST_CASE("Bad timing input is rejected with the bus named", "[timing]") {
  BusTopology classic{"legC", {1'000'000, 0}, false, false, {1}};
  CycleTraffic t;  // TPDO 12 bytes does not fit a classic frame
  REQUIRE_THROWS_AS(ComputeCycleLoad(classic, t), BusError);
  REQUIRE_THROWS_WITH(ComputeCycleLoad(classic, t),
                      Catch::Contains("legC") && Catch::Contains("8 bytes"));
  t.tpdo_len = 8;
  // Classic: SYNC 55 + RPDO(4) stuffed(19+32+16=67)=83+12=95 + TPDO(8) 135 = 285 us.
  CHECK(ComputeCycleLoad(classic, t).total_us == Approx(285.0));
  BusTopology zero{"legZ", {0, 0}, true, true, {1}};
  REQUIRE_THROWS_WITH(ComputeCycleLoad(zero, CycleTraffic{}), Catch::Contains("legZ"));
  CycleTraffic big;
  big.rpdo_len = 65;
  REQUIRE_THROWS_WITH(ComputeCycleLoad(DefaultTopology()[0], big), Catch::Contains("64-byte"));
}
