// Master + nine drives + in-memory bus as a DriveSystem: boot, identity check, cyclic exchange,
// fault reactions, shutdown, and no allocation on the tick path.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <vector>

#include "drives/canopen_drive_system.h"
#include "plugin/robot/robot_description.h"
#include "plugin/tick/drive_config.h"
#include "tests/drives/alloc_counter.h"

namespace {
// The drives as the robot file configures them (belt ratio, motor figures): no literals.
rapr::drives::CanopenDriveSystemConfig RobotConfig() {
  static const rapr::robot::RobotDescription robot =
      rapr::robot::LoadRobotDescription(RAPR_SOURCE_DIR "/scenes/robot/rapr9.yaml");
  return rapr::tick::CanopenConfigFor(robot, 500);
}
}  // namespace

using namespace rapr::drives;
using namespace rapr::canopen;

namespace {
void Tick(CanopenDriveSystem& s, const JointCommand& cmd, PlantJointState& plant,
          PlantJointTorque* out, JointFeedback* fb) {
  s.WriteCommand(cmd);
  s.ProcessCycle(500, out);
  s.SampleFeedback(plant);
  s.ReadFeedback(fb);
}
}  // namespace

TEST_CASE("boot: nine drives reach Operation enabled in CST", "[system]") {
  CanopenDriveSystem s(RobotConfig());
  REQUIRE(s.booted());
  CHECK(s.master().state() == MasterState::kOperational);
  for (int k = 0; k < kNumJoints; ++k) {
    CHECK(s.drive(k).state() == rapr::cia402::State::kOperationEnabled);
    CHECK(s.drive(k).nmt_state() == NmtState::kOperational);
    CHECK(s.master().HasEvent(MasterEventKind::kIdentityOk, static_cast<uint8_t>(k + 1)));
    CHECK(s.master().HasEvent(MasterEventKind::kEnabled, static_cast<uint8_t>(k + 1)));
    int8_t mode = 0;
    uint32_t a = 0;
    const OdEntry* e = s.drive(k).od().Find(0x6061, 0, &a);
    REQUIRE(e);
    mode = static_cast<int8_t>(ObjectDictionary::GetInt(*e));
    CHECK(mode == 10);
    // The master remapped TPDO1 to the compact map over SDO.
    const OdEntry* m = s.drive(k).od().Find(0x1A00, 3);
    CHECK(ObjectDictionary::GetInt(*m) == 0x606C0020);
  }
}

TEST_CASE("cyclic exchange: joint torque through the belt, encoder counts back", "[system]") {
  CanopenDriveSystem s(RobotConfig());
  REQUIRE(s.booted());
  const double r = s.config().belt_ratio;
  JointCommand cmd;
  PlantJointState plant;
  PlantJointTorque out;
  JointFeedback fb;
  for (int k = 0; k < kNumJoints; ++k) {
    cmd.torque_Nm[k] = 1.0 * (k + 1) - 4.0;
    plant.position_rad[k] = 0.1 * k - 0.3;
    plant.velocity_rad_per_s[k] = 0.05 * k;
  }
  for (int i = 0; i < 40; ++i) Tick(s, cmd, plant, &out, &fb);
  CHECK(fb.all_fresh);
  CHECK(fb.fault_mask == 0);
  for (int k = 0; k < kNumJoints; ++k) {
    // Quantisation of 0x6071: 0.1 % of the motor's 5 N·m = 5 mN·m, times the belt ratio.
    CHECK(out.torque_Nm[k] == Approx(cmd.torque_Nm[k]).margin(0.005 * r));
    CHECK((fb.statusword[k] & 0x6F) == 0x27);
    double q = fb.motor_position_counts[k] * 2 * M_PI / ((1 << 20) * r);
    CHECK(q == Approx(plant.position_rad[k]).margin(2 * M_PI / (1 << 20)));
    CHECK(fb.torque_actual_Nm[k] == Approx(cmd.torque_Nm[k]).margin(0.006 * r));
  }
  // Multi-turn and unwrapping past the INT32 range of 0x6064 (>2048 motor turns).
  plant.position_rad[0] = 0;
  Tick(s, cmd, plant, &out, &fb);
  for (int i = 1; i <= 40; ++i) {
    plant.position_rad[0] = i * 2 * M_PI * 100 / r;  // +100 motor turns per cycle
    plant.velocity_rad_per_s[0] = 0;
    Tick(s, cmd, plant, &out, &fb);
  }
  CHECK(fb.motor_position_counts[0] == int64_t{4000} * (1 << 20));
}

TEST_CASE("command latency: one cycle (SYNC first), zero with rpdo_before_sync", "[system]") {
  for (bool before : {false, true}) {
    CanopenDriveSystemConfig c = RobotConfig();
    c.master.rpdo_before_sync = before;
    c.drive.motor.torque_time_constant_s = 1e-9;  // isolate the bus latency from the torque lag
    CanopenDriveSystem s(c);
    REQUIRE(s.booted());
    JointCommand cmd;
    PlantJointState plant;
    PlantJointTorque out;
    JointFeedback fb;
    Tick(s, cmd, plant, &out, &fb);
    cmd.torque_Nm[0] = 3.0;
    Tick(s, cmd, plant, &out, &fb);
    CHECK(out.torque_Nm[0] == Approx(before ? 3.0 : 0.0).margin(0.02));
    Tick(s, cmd, plant, &out, &fb);
    CHECK(out.torque_Nm[0] == Approx(3.0).margin(0.02));
  }
}

TEST_CASE("enable false disables operation, true enables again", "[system]") {
  CanopenDriveSystem s(RobotConfig());
  REQUIRE(s.booted());
  JointCommand cmd;
  cmd.torque_Nm.fill(2.0);
  PlantJointState plant;
  PlantJointTorque out;
  JointFeedback fb;
  cmd.enable = false;
  for (int i = 0; i < 5; ++i) Tick(s, cmd, plant, &out, &fb);
  CHECK((fb.statusword[0] & 0x6F) == 0x23);
  CHECK(out.torque_Nm[0] == 0);
  cmd.enable = true;
  for (int i = 0; i < 5; ++i) Tick(s, cmd, plant, &out, &fb);
  CHECK((fb.statusword[0] & 0x6F) == 0x27);
  CHECK(out.torque_Nm[0] > 1.9);
}

TEST_CASE("identity mismatch: the master refuses, with a clear error", "[system]") {
  CanopenDriveSystemConfig c = RobotConfig();
  c.master.nodes[4].product_code = 0x12345678;
  CanopenDriveSystem s(c);
  CHECK_FALSE(s.booted());
  CHECK(s.master().state() == MasterState::kFailed);
  CHECK(std::string(s.master().error()).find("node 5: identity mismatch") != std::string::npos);
  CHECK(s.master().HasEvent(MasterEventKind::kIdentityMismatch, 5));
  for (int k = 0; k < kNumJoints; ++k)
    CHECK(s.drive(k).state() != rapr::cia402::State::kOperationEnabled);
  CHECK(s.drive(4).nmt_state() == NmtState::kPreOperational);
}

TEST_CASE("drive fault -> quick stop of all drives, safe state, logged, recovery", "[system]") {
  CanopenDriveSystem s(RobotConfig());
  REQUIRE(s.booted());
  JointCommand cmd;
  cmd.torque_Nm.fill(1.0);
  PlantJointState plant;
  PlantJointTorque out;
  JointFeedback fb;
  Tick(s, cmd, plant, &out, &fb);
  plant.velocity_rad_per_s[2] = 600 * 2 * M_PI / 60 / s.config().belt_ratio;  // overspeed q13
  for (int i = 0; i < 6; ++i) Tick(s, cmd, plant, &out, &fb);
  CHECK(s.master().state() == MasterState::kSafeStop);
  CHECK(s.master().HasEvent(MasterEventKind::kEmcy, 3));
  CHECK(s.master().HasEvent(MasterEventKind::kQuickStopAll));
  CHECK((fb.fault_mask & (1u << 2)) != 0);
  CHECK(std::string(s.master().error()).find("node 3") != std::string::npos);
  for (int i = 0; i < 6; ++i) Tick(s, cmd, plant, &out, &fb);
  for (int k = 0; k < kNumJoints; ++k) {
    CHECK(out.torque_Nm[k] == 0);  // quick stop at standstill done / faulted
    CHECK(s.drive(k).state() != rapr::cia402::State::kOperationEnabled);
  }
  // Recovery: cause gone, enable false then true.
  plant.velocity_rad_per_s[2] = 0;
  cmd.enable = false;
  Tick(s, cmd, plant, &out, &fb);
  cmd.enable = true;
  for (int i = 0; i < 60 && s.master().state() != MasterState::kOperational; ++i)
    Tick(s, cmd, plant, &out, &fb);
  CHECK(s.master().state() == MasterState::kOperational);
  CHECK(s.master().HasEvent(MasterEventKind::kRecovery));
}

TEST_CASE("an EMCY alone (short RPDO at node 2) -> fault reaction, logged", "[system]") {
  CanopenDriveSystem s(RobotConfig());
  REQUIRE(s.booted());
  JointCommand cmd;
  PlantJointState plant;
  PlantJointTorque out;
  JointFeedback fb;
  Tick(s, cmd, plant, &out, &fb);
  uint8_t d[1] = {0x0F};
  s.bus().port(0).Send(MakeFrame(0x202, d, 1));  // shorter than the 4-byte mapping
  for (int i = 0; i < 3; ++i) Tick(s, cmd, plant, &out, &fb);
  CHECK(s.master().state() == MasterState::kSafeStop);
  CHECK(s.master().HasEvent(MasterEventKind::kEmcy, 2));
  bool found = false;
  char line[160];
  for (int i = 0; i < s.master().event_count(); ++i) {
    const MasterEvent& e = s.master().event(i);
    if (e.kind == MasterEventKind::kEmcy && e.value == 0x8210) {
      found = true;
      FormatMasterEvent(e, 500, line, sizeof line);
      CHECK(std::string(line).find("node 2: EMCY 0x8210") != std::string::npos);
    }
  }
  CHECK(found);
  // The drive itself did not fault: only the master's reaction (quick stop all) stopped it.
  CHECK((fb.statusword[1] & 0x08) == 0);
}

namespace {
bool DropNode4Tpdo(void*, int, const Frame& f) { return f.cob_id() != 0x184; }
bool DropNode6All(void*, int from, const Frame& f) { return from != 6; }
}  // namespace

TEST_CASE("missing TPDO -> fault reaction", "[system]") {
  CanopenDriveSystem s(RobotConfig());
  REQUIRE(s.booted());
  JointCommand cmd;
  PlantJointState plant;
  PlantJointTorque out;
  JointFeedback fb;
  s.bus().SetFilter(DropNode4Tpdo, nullptr);
  Tick(s, cmd, plant, &out, &fb);
  CHECK_FALSE(fb.all_fresh);
  CHECK((fb.fault_mask & (1u << 3)) != 0);
  CHECK(s.master().state() == MasterState::kOperational);  // one miss is tolerated
  for (int i = 0; i < 3; ++i) Tick(s, cmd, plant, &out, &fb);
  CHECK(s.master().state() == MasterState::kSafeStop);
  CHECK(s.master().HasEvent(MasterEventKind::kTpdoMissing, 4));
}

TEST_CASE("lost heartbeat of a drive -> fault reaction", "[system]") {
  CanopenDriveSystemConfig c = RobotConfig();
  c.master.max_missed_tpdo_cycles = 1000;  // isolate the heartbeat monitor
  CanopenDriveSystem s(c);
  REQUIRE(s.booted());
  JointCommand cmd;
  PlantJointState plant;
  PlantJointTorque out;
  JointFeedback fb;
  s.bus().SetFilter(DropNode6All, nullptr);
  for (int i = 0; i < 100 && s.master().state() == MasterState::kOperational; ++i)
    Tick(s, cmd, plant, &out, &fb);
  CHECK(s.master().state() == MasterState::kSafeStop);
  CHECK(s.master().HasEvent(MasterEventKind::kHeartbeatLost, 6));
}

TEST_CASE("orderly shutdown: disable, NMT stop", "[system]") {
  CanopenDriveSystem s(RobotConfig());
  REQUIRE(s.booted());
  JointCommand cmd;
  PlantJointState plant;
  PlantJointTorque out;
  JointFeedback fb;
  s.master().RequestShutdown();
  for (int i = 0; i < 20 && s.master().state() != MasterState::kStopped; ++i)
    Tick(s, cmd, plant, &out, &fb);
  CHECK(s.master().state() == MasterState::kStopped);
  Tick(s, cmd, plant, &out, &fb);
  for (int k = 0; k < kNumJoints; ++k) {
    CHECK(s.drive(k).nmt_state() == NmtState::kStopped);
    CHECK(s.drive(k).state() == rapr::cia402::State::kReadyToSwitchOn);
  }
}

TEST_CASE("the tick path allocates nothing (master + 9 drives + bus)", "[system][alloc]") {
  CanopenDriveSystem s(RobotConfig());
  REQUIRE(s.booted());
  JointCommand cmd;
  PlantJointState plant;
  PlantJointTorque out;
  JointFeedback fb;
  DriveSystem& ds = s;
  for (int i = 0; i < 100; ++i) Tick(s, cmd, plant, &out, &fb);  // warm-up
  uint64_t before = rapr::test::Allocations();
  for (int i = 0; i < 5000; ++i) {
    for (int k = 0; k < kNumJoints; ++k) {
      cmd.torque_Nm[k] = std::sin(i * 0.01 + k);
      plant.position_rad[k] = 0.2 * std::sin(i * 0.002 + k);
      plant.velocity_rad_per_s[k] = 0.4 * std::cos(i * 0.002 + k);
    }
    ds.WriteCommand(cmd);
    ds.ProcessCycle(500, &out);
    ds.SampleFeedback(plant);
    ds.ReadFeedback(&fb);
  }
  // Faults and the fault reaction path too.
  plant.velocity_rad_per_s[0] = 100;
  for (int i = 0; i < 50; ++i) {
    ds.WriteCommand(cmd);
    ds.ProcessCycle(500, &out);
    ds.SampleFeedback(plant);
    ds.ReadFeedback(&fb);
  }
  const uint64_t cycles_run = s.master().cycle();
  ds.Reset();  // the boot too (Master::Start restarts the cycle count)
  uint64_t after = rapr::test::Allocations();
  const uint64_t cycles_after_reset = s.master().cycle();
  CHECK(after - before == 0);
  CHECK(cycles_run > 5000);
  CHECK(cycles_after_reset < cycles_run);
  // The counter works: an allocation is seen.
  const uint64_t base = rapr::test::Allocations();
  auto* p = new int(3);
  const uint64_t one = rapr::test::Allocations() - base;
  delete p;
  CHECK(one == 1);
}

TEST_CASE("default (full) PDO maps work too: 15-byte FD RPDO, 9-byte TPDO", "[system]") {
  CanopenDriveSystemConfig c = RobotConfig();
  c.master.compact_pdos = false;
  CanopenDriveSystem s(c);
  REQUIRE(s.booted());
  JointCommand cmd;
  cmd.torque_Nm.fill(-2.5);
  PlantJointState plant;
  plant.position_rad.fill(0.25);
  PlantJointTorque out;
  JointFeedback fb;
  for (int i = 0; i < 20; ++i) Tick(s, cmd, plant, &out, &fb);
  CHECK(fb.all_fresh);
  CHECK(out.torque_Nm[8] == Approx(-2.5).margin(0.011));
  CHECK(fb.torque_actual_Nm[8] == Approx(-2.5).margin(0.011));
  CHECK(fb.motor_position_counts[8] ==
        static_cast<int64_t>(std::floor(0.25 * s.config().belt_ratio / (2 * M_PI) * (1 << 20))));
}

TEST_CASE("master: a node that never boots -> boot timeout, clear error", "[system]") {
  MasterConfig mc;
  mc.nodes = {MasterNodeConfig{1}, MasterNodeConfig{2}};
  mc.boot_timeout_us = 100000;
  Master master(mc);
  MemoryBus bus(2, 256);
  Sgd7sNode node(1, Sgd7sConfig{});
  master.Start(bus.port(0));
  Frame f;
  for (int i = 0; i < 400 && master.state() == MasterState::kBooting; ++i) {
    master.BeginCycle(500, bus.port(0));
    while (bus.port(1).Receive(&f)) node.OnFrame(f, bus.port(1));
    node.Process(500, bus.port(1));
    node.SendSyncTpdos(bus.port(1));
    while (bus.port(0).Receive(&f)) master.OnFrame(f, bus.port(0));
    master.EndCycle();
  }
  CHECK(master.state() == MasterState::kFailed);
  INFO(master.error());
  CHECK(std::string(master.error()).find("node 2: boot timeout (waiting for boot-up") !=
        std::string::npos);
  CHECK(master.HasEvent(MasterEventKind::kBootUp, 1));
  CHECK_FALSE(master.HasEvent(MasterEventKind::kBootUp, 2));
  CHECK(node.nmt_state() == NmtState::kPreOperational);  // nothing was started
}

TEST_CASE("master: bad configurations are refused at construction", "[system]") {
  MasterConfig mc;
  CHECK_THROWS_AS(Master(mc), std::invalid_argument);
  mc.nodes = {MasterNodeConfig{3}, MasterNodeConfig{3}};
  CHECK_THROWS_AS(Master(mc), std::invalid_argument);
  mc.nodes = {MasterNodeConfig{0}};
  CHECK_THROWS_AS(Master(mc), std::invalid_argument);
  CanopenDriveSystemConfig c = RobotConfig();
  c.master.nodes.pop_back();
  CHECK_THROWS_AS(CanopenDriveSystem(c), std::invalid_argument);
  // No robot figure is a default: a configuration without the robot file's belt ratio is refused.
  CHECK_THROWS_AS(CanopenDriveSystem(CanopenDriveSystemConfig{}), std::invalid_argument);
}

TEST_CASE("master: a configuration the drive refuses -> failed boot naming the object",
          "[system]") {
  CanopenDriveSystemConfig c = RobotConfig();
  c.master.max_torque_per_mille = 20000;  // 0x6072 accepts 0..10000
  CanopenDriveSystem s(c);
  CHECK_FALSE(s.booted());
  CHECK(s.master().state() == MasterState::kFailed);
  INFO(s.master().error());
  CHECK(std::string(s.master().error()).find("SDO abort on 0x6072:0: 0x06090031") !=
        std::string::npos);
  CHECK(s.master().HasEvent(MasterEventKind::kSdoFailed));
}

TEST_CASE("acceptance filters (Sgd7sNode::AcceptFrame) change nothing but the deliveries",
          "[system]") {
  CanopenDriveSystemConfig no_filters = RobotConfig();
  no_filters.acceptance_filters = false;
  // b: the default, the filters cached by COB-ID (acceptance_epoch); u: the same filters uncached.
  CanopenDriveSystem a(no_filters), b(RobotConfig()), u(RobotConfig());
  for (int k = 0; k < kNumJoints; ++k)
    u.bus().port(k + 1).SetAcceptance(&Sgd7sNode::AcceptFrame, &u.drive(k));
  a.Reset();  // all boot twice (the counters of ignored frames add up over boots)
  b.Reset();
  u.Reset();  // boot again with the uncached filters in place
  REQUIRE(a.booted());
  REQUIRE(b.booted());
  REQUIRE(u.booted());
  PlantJointTorque tu;
  JointFeedback fu;
  PlantJointState plant;
  JointCommand cmd;
  PlantJointTorque ta, tb;
  JointFeedback fa, fb;
  for (int c = 0; c < 4000; ++c) {
    for (int k = 0; k < kNumJoints; ++k) {
      plant.position_rad[k] = 0.3 * std::sin(0.002 * c + k);
      plant.velocity_rad_per_s[k] = 0.6 * std::cos(0.002 * c + k);
      cmd.torque_Nm[k] = 2.0 * std::sin(0.003 * c - k);
    }
    cmd.enable = c < 3000 || c > 3500;  // a disable and re-enable on the way
    Tick(a, cmd, plant, &ta, &fa);
    Tick(b, cmd, plant, &tb, &fb);
    Tick(u, cmd, plant, &tu, &fu);
    INFO("cycle " << c);
    REQUIRE(tu.torque_Nm == tb.torque_Nm);
    REQUIRE(fu.motor_position_counts == fb.motor_position_counts);
    REQUIRE(fu.statusword == fb.statusword);
    REQUIRE(ta.torque_Nm == tb.torque_Nm);
    REQUIRE(fa.motor_position_counts == fb.motor_position_counts);
    REQUIRE(fa.torque_actual_Nm == fb.torque_actual_Nm);
    REQUIRE(fa.statusword == fb.statusword);
    REQUIRE(fa.fault_mask == fb.fault_mask);
    REQUIRE(fa.all_fresh == fb.all_fresh);
  }
  for (int k = 0; k < kNumJoints; ++k) {
    CHECK(a.drive(k).ignored_frames() == b.drive(k).ignored_frames());
    CHECK(a.drive(k).state() == b.drive(k).state());
  }
  CHECK(a.bus().frames_rejected() == 0);
  // Other nodes' PDOs are most of the traffic: most deliveries are declined.
  CHECK(b.bus().frames_rejected() > 4000u * 100u);
  CHECK(u.bus().frames_rejected() == b.bus().frames_rejected());
  CHECK(u.bus().frames_sent() == b.bus().frames_sent());
}

TEST_CASE("a cached acceptance filter follows a COB-ID change (acceptance_epoch)", "[system]") {
  Sgd7sNode node(1, Sgd7sConfig{});
  node.PowerOn();
  MemoryBus bus(2, 16);
  bus.port(1).SetAcceptance(&Sgd7sNode::AcceptFrame, &node, node.acceptance_epoch());
  node.Process(500, bus.port(1));  // boot-up: pre-operational (NMT commands are now obeyed)
  REQUIRE(node.nmt_state() == NmtState::kPreOperational);
  Frame f;
  f.can_id = 0x2FF;  // nobody's PDO
  f.len = 8;
  REQUIRE_FALSE(node.WantsFrame(f));
  bus.port(0).Send(f);
  CHECK(bus.port(1).pending() == 0);
  CHECK(bus.frames_rejected() == 1);
  // RPDO1 moved onto 0x2FF (as an SDO download of 0x1400:1 would): the cached "no" must go.
  const uint32_t before = *node.acceptance_epoch();
  OdEntry* e = node.od().Find(0x1400, 1);
  REQUIRE(e != nullptr);
  CHECK(*node.acceptance_epoch() != before);
  const uint8_t invalid[4] = {0x01, 0x02, 0x00, 0x80}, cob[4] = {0xFF, 0x02, 0x00, 0x00};
  REQUIRE(node.od().Write(*e, invalid, 4, false) == 0u);  // CiA 301: invalid before a new COB-ID
  REQUIRE(node.od().Write(*e, cob, 4, false) == 0u);
  REQUIRE(node.WantsFrame(f));
  bus.port(0).Send(f);
  CHECK(bus.port(1).pending() == 1);
  // An NMT reset communication restores 0x201: 0x2FF is declined again.
  Frame reset;
  reset.can_id = 0x000;
  reset.len = 2;
  reset.data[0] = 0x82;
  reset.data[1] = 1;
  node.OnFrame(reset, bus.port(1));
  REQUIRE_FALSE(node.WantsFrame(f));
  bus.port(0).Send(f);
  CHECK(bus.port(1).pending() == 1);
  // Frames with flag bits never use the cache (the filter counts them as malformed).
  Frame rtr = f;
  rtr.can_id |= 0x40000000u;
  bus.port(0).Send(rtr);
  CHECK(bus.port(1).pending() == 2);
}

TEST_CASE("the acceptance filter takes the heartbeats of monitored nodes only (0x1016)",
          "[system]") {
  Sgd7sNode node(1, Sgd7sConfig{});
  MemoryBus bus(2, 16);
  bus.port(1).SetAcceptance(&Sgd7sNode::AcceptFrame, &node, node.acceptance_epoch());
  Frame hb;
  hb.can_id = 0x705;  // node 5's heartbeat, operational
  hb.len = 1;
  hb.data[0] = 0x05;
  REQUIRE_FALSE(node.WantsFrame(hb));  // 0x1016 empty after power-on
  bus.port(0).Send(hb);
  CHECK(bus.port(1).pending() == 0);
  // Monitor node 5 (as an SDO download of 0x1016:1 would): its heartbeats are taken now.
  OdEntry* e = node.od().Find(0x1016, 1);
  REQUIRE(e != nullptr);
  const uint8_t v[4] = {100, 0, 5, 0};  // node 5, 100 ms
  REQUIRE(node.od().Write(*e, v, 4, false) == 0u);
  CHECK(node.WantsFrame(hb));
  bus.port(0).Send(hb);
  CHECK(bus.port(1).pending() == 1);
  hb.can_id = 0x706;  // node 6: still not monitored
  CHECK_FALSE(node.WantsFrame(hb));
  bus.port(0).Send(hb);
  CHECK(bus.port(1).pending() == 1);
}

// Port::Drain and the bus's partial copies (issue 13): every frame in order, across the ring's
// end and with frames queued while it runs; a receiver gets the header, the payload its length
// covers and at least data[0, 8) (the fault injector hashes those whatever the length).
TEST_CASE("memory bus: Drain hands over every frame in order, the payload of len arrives",
          "[system]") {
  MemoryBus bus(3, 5);
  auto frame = [](uint16_t id, uint8_t len, bool fd, uint8_t fill) {
    Frame f;
    f.can_id = id;
    f.len = len;
    f.flags = fd ? static_cast<uint8_t>(kFlagFd | kFlagBrs) : 0;
    for (int i = 0; i < kFdMaxLen; ++i) f.data[i] = static_cast<uint8_t>(fill + i);
    return f;
  };
  // Three frames, two taken with Front/Pop: the next three wrap around the ring's end.
  for (uint8_t i = 0; i < 3; ++i) bus.port(0).Send(frame(0x181 + i, 8, false, i));
  bus.port(1).Pop();
  bus.port(1).Pop();
  const uint8_t lens[3] = {0, 12, 64};
  for (uint8_t i = 0; i < 3; ++i) bus.port(0).Send(frame(0x184 + i, lens[i], lens[i] > 8, 0x40));
  REQUIRE(bus.port(1).pending() == 4);
  std::vector<Frame> got;
  bool sent_meanwhile = false;
  bus.port(1).Drain([&](Frame& f) {
    got.push_back(f);
    if (!sent_meanwhile) {  // another port sends while the queue is handed over: it comes too
      sent_meanwhile = true;
      bus.port(2).Send(frame(0x190, 1, false, 0x77));
    }
  });
  CHECK(bus.port(1).pending() == 0);
  REQUIRE(got.size() == 5);
  const uint16_t ids[5] = {0x183, 0x184, 0x185, 0x186, 0x190};
  for (size_t i = 0; i < got.size(); ++i) {
    INFO("frame " << i);
    CHECK(got[i].cob_id() == ids[i]);
    const Frame want = i == 0   ? frame(0x183, 8, false, 2)
                       : i == 4 ? frame(0x190, 1, false, 0x77)
                                : frame(ids[i], lens[i - 1], lens[i - 1] > 8, 0x40);
    CHECK(got[i].len == want.len);
    CHECK(got[i].flags == want.flags);
    const int n = want.len < 8 ? 8 : want.len;
    CHECK(std::memcmp(got[i].data, want.data, static_cast<size_t>(n)) == 0);
  }
  // The queue starts again at its first slot and keeps working.
  bus.port(0).Send(frame(0x181, 2, false, 9));
  REQUIRE(bus.port(1).Front() != nullptr);
  CHECK(bus.port(1).Front()->data[1] == 10);
}
