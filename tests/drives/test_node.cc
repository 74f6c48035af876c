// The emulated drive: 402 machine over the bus, CST/CSV/CSP, motor model and faults with EMCY.
#include <catch2/catch.hpp>

#include <cmath>

#include "drives/canopen/emcy.h"
#include "drives/tools/node_harness.h"

using namespace rapr::canopen;
using namespace rapr::drives;
using rapr::cia402::State;

namespace {
void EnableCst(NodeHarness& h) {
  h.Boot();
  REQUIRE(h.DownloadU32(0x6060, 0, 10, 1) == 0);
  h.Nmt(1, h.node().node_id());
  h.Step();
  h.Cycle(0x06, 0);
  h.Cycle(0x07, 0);
  h.Cycle(0x0F, 0);
  REQUIRE(h.node().state() == State::kOperationEnabled);
}
}  // namespace

TEST_CASE("motor model: first-order lag, limit, I2t trip times", "[drive][motor]") {
  MotorConfig c;
  MotorModel m(c);
  // Step response: after one time constant 63 %.
  double t = 0;
  MotorStep s;
  int n = static_cast<int>(std::round(c.torque_time_constant_s / 50e-6));
  for (int i = 0; i < n; ++i) s = m.Step(4.0, 100, true, 50e-6);
  CHECK(s.torque_end_Nm == Approx(4.0 * (1 - std::exp(-1.0))).epsilon(1e-6));
  // Limit min(limit, peak).
  for (int i = 0; i < 100; ++i) s = m.Step(100, 8.0, true, 500e-6);
  CHECK(s.torque_end_Nm == Approx(8.0));
  CHECK(s.limited);
  for (int i = 0; i < 100; ++i) s = m.Step(-100, 100.0, true, 500e-6);
  CHECK(s.torque_end_Nm == Approx(-15.0));
  // Power off: zero at once.
  s = m.Step(5, 100, false, 500e-6);
  CHECK(s.torque_avg_Nm == 0);
  // I2t: 350 % of rated trips within 3..5 s (needs a peak above 350 %).
  MotorConfig c2;
  c2.peak_torque_Nm = 20;
  MotorModel m2(c2);
  t = 0;
  while (!m2.overloaded() && t < 20) {
    m2.Step(17.5, 20, true, 1e-3);
    t += 1e-3;
  }
  CHECK(t > 3.0);
  CHECK(t < 5.0);
  // Rated torque never trips.
  MotorModel m3(c);
  for (int i = 0; i < 200000; ++i) m3.Step(5.0, 15, true, 1e-3);
  CHECK_FALSE(m3.overloaded());
  // Encoder: 2^20 counts per turn, floor, multi-turn.
  CHECK(m.Counts(2 * M_PI) == (1 << 20));
  CHECK(m.Counts(-2 * M_PI * 3.5) == -3 * (1 << 20) - (1 << 19));
  CHECK(m.Counts(1e-7) == 0);
  CHECK(m.Counts(std::nan("")) == 0);
}

TEST_CASE("402 over the bus: statuswords of the walk and CST torque following", "[drive][cst]") {
  NodeHarness h(1);
  h.Boot();
  CHECK((h.node().statusword() & 0x6F) == 0x40);
  REQUIRE(h.DownloadU32(0x6060, 0, 10, 1) == 0);
  h.Nmt(1, 1);
  h.Step();
  h.Cycle(0x06, 0);
  CHECK((h.node().statusword() & 0x6F) == 0x21);
  h.Cycle(0x07, 0);
  CHECK((h.node().statusword() & 0x6F) == 0x23);
  h.Cycle(0x0F, 0);
  CHECK((h.node().statusword() & 0x6F) == 0x27);
  CHECK((h.node().statusword() & 0x0200) != 0);  // remote
  CHECK((h.node().statusword() & 0x0010) != 0);  // voltage enabled
  // 40 % of rated = 2 N·m; the torque follows within the lag.
  h.Cycle(0x0F, 400);
  double tc = h.node().motor().config().torque_time_constant_s;
  double expect_end = 2.0 * (1 - std::exp(-500e-6 / tc));
  CHECK(h.node().motor().torque_Nm() == Approx(expect_end).epsilon(1e-9));
  for (int i = 0; i < 20; ++i) h.Cycle(0x0F, 400);
  CHECK(h.node().applied_torque_Nm() == Approx(2.0).epsilon(1e-6));
  const Frame* t = h.Last(0x181);
  REQUIRE(t);
  CHECK(GetU16(t->data) & 0x0400);                          // target reached
  CHECK(static_cast<int16_t>(GetU16(t->data + 6)) == 400);  // 0x6077
  CHECK(static_cast<int8_t>(t->data[8]) == 10);             // 0x6061
  // Max torque 0x6072 limits: 100 % while asking 250 %.
  for (int i = 0; i < 20; ++i) h.Cycle(0x0F, 2500, 10, 0, 0, 1000);
  CHECK(h.node().applied_torque_Nm() == Approx(5.0).epsilon(1e-6));
  CHECK(h.node().statusword() & 0x0800);  // internal limit
  // Peak limits even with a larger 0x6072.
  for (int i = 0; i < 20; ++i) h.Cycle(0x0F, 5000, 10, 0, 0, 6000);
  CHECK(h.node().applied_torque_Nm() == Approx(15.0).epsilon(1e-6));
  // Disable operation: torque off.
  h.Cycle(0x07, 400);
  CHECK(h.node().state() == State::kSwitchedOn);
  CHECK(h.node().applied_torque_Nm() == 0);
}

TEST_CASE("quick stop: brakes to standstill, then Switch on disabled (0x605A = 2)",
          "[drive][quickstop]") {
  NodeHarness h(1);
  EnableCst(h);
  h.motor_velocity_rad_per_s = 20;
  h.Cycle(0x02, 0);
  CHECK(h.node().state() == State::kQuickStopActive);
  CHECK((h.node().statusword() & 0x6F) == 0x07);
  h.Cycle(0x02, 0);
  CHECK(h.node().applied_torque_Nm() < -1.0);  // braking against the motion
  h.motor_velocity_rad_per_s = 0;
  h.Cycle(0x02, 0);
  h.Cycle(0x02, 0);
  CHECK(h.node().state() == State::kSwitchOnDisabled);
  CHECK(h.node().last_transition() == 12);
}

TEST_CASE("overspeed -> fault 0x8400, EMCY, 0x603F, reset on rising edge", "[drive][fault]") {
  NodeHarness h(1);
  EnableCst(h);
  h.ClearRx();
  h.motor_velocity_rad_per_s = 600 * 2 * M_PI / 60;  // 600 rpm > 550
  h.Cycle(0x0F, 0);
  h.Cycle(0x0F, 0);
  CHECK(h.node().state() == State::kFaultReactionActive);
  CHECK((h.node().statusword() & 0x4F) == 0x0F);
  CHECK(h.node().applied_torque_Nm() == 0);  // torque off during the reaction
  h.Steps(4);                                // 2 ms reaction time
  CHECK(h.node().state() == State::kFault);
  CHECK((h.node().statusword() & 0x4F) == 0x08);
  CHECK(h.SawEmcy(kEmcyOverspeed));
  uint32_t ec = 0;
  REQUIRE(h.UploadU32(0x603F, 0, &ec) == 0);
  CHECK(ec == kEmcyOverspeed);
  CHECK(h.node().applied_torque_Nm() == 0);
  // Reset refused while still too fast.
  h.Cycle(0x00, 0);
  h.Cycle(0x80, 0);
  CHECK(h.node().state() == State::kFault);
  h.motor_velocity_rad_per_s = 0;
  h.Cycle(0x80, 0);  // bit 7 still high: no edge
  CHECK(h.node().state() == State::kFault);
  h.Cycle(0x00, 0);
  h.ClearRx();
  h.Cycle(0x80, 0);
  CHECK(h.node().state() == State::kSwitchOnDisabled);
  CHECK(h.SawEmcy(kEmcyNoError));
  REQUIRE(h.UploadU32(0x603F, 0, &ec) == 0);
  CHECK(ec == 0);
}

TEST_CASE("I2t overload at peak torque -> fault 0x2310 after ~5.6 s", "[drive][fault]") {
  NodeHarness h(1);
  EnableCst(h);
  h.ClearRx();
  int cycles = 0;
  while (h.node().state() == State::kOperationEnabled && cycles < 20000) {
    h.Cycle(0x0F, 3000);
    ++cycles;
  }
  double t = cycles * 500e-6;
  CHECK(t > 4.5);
  CHECK(t < 7.0);
  CHECK(h.node().error_code() == kEmcyOverload);
  CHECK(h.SawEmcy(kEmcyOverload));
  uint32_t reg = 0;
  REQUIRE(h.UploadU32(0x1001, 0, &reg) == 0);
  CHECK((reg & kErrRegCurrent) != 0);
}

TEST_CASE("heartbeat loss of the master -> fault 0x8130", "[drive][fault]") {
  NodeHarness h(1);
  h.Boot();
  REQUIRE(h.DownloadU32(0x1016, 1, (0x7Fu << 16) | 20, 4) == 0);
  REQUIRE(h.DownloadU32(0x6060, 0, 10, 1) == 0);
  h.Nmt(1, 1);
  uint8_t op = 5;
  h.Send(MakeFrame(0x77F, &op, 1));
  h.Cycle(0x06, 0);
  h.Cycle(0x07, 0);
  h.Cycle(0x0F, 0);
  REQUIRE(h.node().state() == State::kOperationEnabled);
  h.ClearRx();
  for (int i = 0; i < 60; ++i) h.Cycle(0x0F, 0);  // 30 ms without heartbeat
  CHECK(h.node().state() == State::kFault);
  CHECK(h.SawEmcy(kEmcyHeartbeat));
  // Reset needs the heartbeat back.
  h.Cycle(0x80, 0);
  CHECK(h.node().state() == State::kFault);
  h.Send(MakeFrame(0x77F, &op, 1));
  h.Cycle(0x00, 0);
  h.Cycle(0x80, 0);
  CHECK(h.node().state() == State::kSwitchOnDisabled);
}

TEST_CASE("SYNC loss in operation -> fault 0x8100", "[drive][fault]") {
  NodeHarness h(1);
  h.Boot();
  REQUIRE(h.DownloadU32(0x1006, 0, 500, 4) == 0);
  REQUIRE(h.DownloadU32(0x6060, 0, 10, 1) == 0);
  h.Nmt(1, 1);
  h.Step();
  h.Cycle(0x06, 0);
  h.Cycle(0x0F, 0);
  for (int i = 0; i < 40; ++i) h.Cycle(0x0F, 0);  // SYNC every 500 us: no false timeout
  REQUIRE(h.node().state() == State::kOperationEnabled);
  h.ClearRx();
  h.Steps(2);  // no SYNC for 1 ms > 1.5 periods
  CHECK(h.node().state() == State::kFaultReactionActive);
  h.Steps(4);
  CHECK(h.node().state() == State::kFault);
  CHECK(h.node().error_code() == kEmcyCommunication);
  CHECK(h.SawEmcy(kEmcyCommunication));
}

TEST_CASE("CSV and CSP loops follow, following error -> 0x8611", "[drive][csv][csp]") {
  NodeHarness h(1);
  h.Boot();
  REQUIRE(h.DownloadU32(0x6060, 0, 9, 1) == 0);
  h.Nmt(1, 1);
  h.Step();
  h.Cycle(0x06, 0, 9);
  h.Cycle(0x0F, 0, 9);
  REQUIRE(h.node().state() == State::kOperationEnabled);
  // Target 1 rad/s; plant at rest: the loop pushes positive torque.
  int32_t v_counts = static_cast<int32_t>((1 << 20) / (2 * M_PI));
  h.Cycle(0x0F, 0, 9, 0, v_counts);
  h.Cycle(0x0F, 0, 9, 0, v_counts);
  CHECK(h.node().applied_torque_Nm() > 1.0);
  // At the target speed: little torque after the integrator settles to 0.
  h.motor_velocity_rad_per_s = 1.0;
  h.Cycle(0x0F, 0, 9, 0, v_counts);
  double t1 = h.node().applied_torque_Nm();
  CHECK(std::fabs(t1) < 15.0);
  // CSP with a following-error window.
  h.Cycle(0x07, 0, 8);
  h.motor_velocity_rad_per_s = 0;
  REQUIRE(h.DownloadU32(0x6065, 0, 10000, 4) == 0);
  h.Cycle(0x0F, 0, 8, 5000);
  CHECK(h.node().state() == State::kOperationEnabled);
  CHECK(h.node().applied_torque_Nm() > 0);
  h.ClearRx();
  h.Cycle(0x0F, 0, 8, 50000);  // detected in the loop
  h.Cycle(0x0F, 0, 8, 50000);  // transition 13: fault reaction active
  CHECK(h.node().state() == State::kFaultReactionActive);
  for (int i = 0; i < 5; ++i) h.Cycle(0x0F, 0, 8, 50000);  // transition 14 after 2 ms
  CHECK(h.node().state() == State::kFault);
  CHECK(h.SawEmcy(kEmcyFollowingError));
}

TEST_CASE("fault injection over SDO 0x2F00", "[drive][fault]") {
  NodeHarness h(1);
  EnableCst(h);
  h.ClearRx();
  REQUIRE(h.DownloadU32(0x2F00, 0, 0x5555, 2) == 0);
  h.Steps(5);
  h.Cycle(0x0F, 0);
  CHECK(h.node().state() == State::kFault);
  CHECK(h.SawEmcy(0x5555));
}

TEST_CASE("NMT leaving operational in Operation enabled -> quick stop", "[drive][nmt]") {
  NodeHarness h(1);
  EnableCst(h);
  h.Cycle(0x0F, 400);
  CHECK(h.node().applied_torque_Nm() > 1.0);
  h.Nmt(0x80, 1);  // pre-operational: no more PDOs
  h.Steps(3);
  CHECK(h.node().state() == State::kSwitchOnDisabled);  // quick stop done at standstill
  CHECK(h.node().applied_torque_Nm() == 0);
}

TEST_CASE("error register 0x1001 follows the conditions present, EMCY 0x0000 when all are gone",
          "[drive][emcy]") {
  NodeHarness h(3);
  EnableCst(h);
  auto reg = [&] {
    uint32_t v = 0xFF;
    h.UploadU32(0x1001, 0, &v);
    return v;
  };
  auto resets = [&] {
    int n = 0;
    for (const Frame& f : h.rx())
      n += f.cob_id() == 0x083 && f.len == 8 && f.data[0] == 0 && f.data[1] == 0;
    return n;
  };
  REQUIRE(reg() == 0);
  // Two conditions at once: a short RPDO and a SYNC with a wrong length.
  h.ClearRx();
  uint8_t shortpdo[2] = {0x0F, 0};
  h.Send(MakeFrame(0x203, shortpdo, 2));
  uint8_t one = 1;
  h.Send(MakeFrame(0x080, &one, 1));
  h.Step();
  CHECK(h.SawEmcy(kEmcyPdoLength));
  CHECK(h.SawEmcy(kEmcySyncLength));
  CHECK((reg() & kErrRegCommunication) != 0);
  // A valid SYNC: the SYNC condition has gone, the RPDO one has not: the bit stays, no reset.
  h.ClearRx();
  h.SendSync();
  h.Step();
  CHECK((reg() & kErrRegCommunication) != 0);
  CHECK(resets() == 0);
  // A valid RPDO: nothing left -> 0x1001 = 0 and exactly one EMCY 0x0000.
  h.Cycle(0x0F, 0);
  h.Step();
  CHECK(reg() == 0);
  CHECK(resets() == 1);
  CHECK(h.node().state() == State::kOperationEnabled);  // one-off errors do not fault
  // A latched fault keeps its bits until the fault reset, even when the cause is gone.
  h.ClearRx();
  REQUIRE(h.DownloadU32(0x2F00, 0, 0x1234, 2) == 0);
  h.Steps(10);
  CHECK(h.node().state() == State::kFault);
  CHECK((reg() & kErrRegManufacturer) != 0);
  CHECK(resets() == 0);
}

TEST_CASE("classic PDO profile: every default PDO fits 8 bytes, CST without remapping",
          "[drive][pdo]") {
  Sgd7sConfig cfg;
  cfg.pdo_profile = PdoProfile::kClassic;
  NodeHarness h(2, cfg);
  h.Boot();
  REQUIRE(h.DownloadU32(0x6060, 0, 10, 1) == 0);
  uint32_t n = 0;
  for (uint16_t idx : {0x1600, 0x1601, 0x1602, 0x1A00}) {
    REQUIRE(h.UploadU32(idx, 0, &n) == 0);
    uint32_t bits = 0;
    for (uint8_t s = 1; s <= n; ++s) {
      uint32_t m = 0;
      REQUIRE(h.UploadU32(idx, s, &m) == 0);
      bits += m & 0xFF;
    }
    INFO(std::hex << idx);
    CHECK(bits <= 64);
    CHECK(bits > 0);
  }
  h.Nmt(1, 2);
  h.Step();
  auto cycle = [&](uint16_t cw, int16_t tq) {
    uint8_t d[4];
    PutU16(d, cw);
    PutU16(d + 2, static_cast<uint16_t>(tq));
    h.Send(MakeFrame(0x202, d, 4));
    h.SendSync();
    h.Step();
  };
  h.ClearRx();
  cycle(0x06, 0);
  cycle(0x07, 0);
  cycle(0x0F, 0);
  cycle(0x0F, 200);
  cycle(0x0F, 200);
  h.Steps(20);
  CHECK(h.node().state() == State::kOperationEnabled);
  CHECK_FALSE(h.SawEmcy(kEmcyPdoLength));
  CHECK_FALSE(h.SawEmcy(kEmcyPdoLengthExceeded));
  const Frame* t = h.Last(0x182);
  REQUIRE(t != nullptr);
  CHECK(t->len == 8);
  CHECK_FALSE(t->is_fd());
  CHECK(h.node().applied_torque_Nm() == Approx(1.0).epsilon(1e-3));  // 200 per mille of 5 N m
  // The FD profile's RPDO1 is 15 bytes: a classic frame cannot carry it.
  NodeHarness fd(4);
  fd.Boot();
  REQUIRE(fd.UploadU32(0x1600, 0, &n) == 0);
  CHECK(n == 6);
}
