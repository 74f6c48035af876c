// The master's degraded reaction (MasterConfig::degraded_on_drive_fault): one lost drive isolated,
// the others kept in Operation enabled; too many lost, a lost heartbeat, or the controller's
// enable = false while degraded: quick stop of every drive, as before.
#include <catch2/catch.hpp>

#include <cmath>

#include "drives/canopen_drive_system.h"
#include "plugin/robot/robot_description.h"
#include "plugin/tick/drive_config.h"
#include "tests/drives/alloc_counter.h"

using namespace rapr::drives;
using namespace rapr::canopen;

namespace {
CanopenDriveSystemConfig DegradedConfig() {
  static const rapr::robot::RobotDescription robot =
      rapr::robot::LoadRobotDescription(RAPR_SOURCE_DIR "/scenes/robot/rapr9.yaml");
  CanopenDriveSystemConfig c = rapr::tick::CanopenConfigFor(robot, 500);
  c.master.degraded_on_drive_fault = true;
  return c;
}
void Tick(CanopenDriveSystem& s, const JointCommand& cmd, PlantJointState& plant,
          PlantJointTorque* out, JointFeedback* fb) {
  s.WriteCommand(cmd);
  s.ProcessCycle(500, out);
  s.SampleFeedback(plant);
  s.ReadFeedback(fb);
}
bool DropLeg2Tpdos(void*, int, const Frame& f) {
  return !(f.cob_id() >= 0x187 && f.cob_id() <= 0x189);
}
bool DropNode6All(void*, int from, const Frame&) { return from != 6; }
int EnabledCount(CanopenDriveSystem& s) {
  int n = 0;
  for (int k = 0; k < kNumJoints; ++k)  // an unpowered drive keeps its last state: not enabled
    n += s.drive_bank().powered(k) && s.drive(k).state() == rapr::cia402::State::kOperationEnabled;
  return n;
}
}  // namespace

TEST_CASE("degraded: a drive fault isolates that drive, the other eight keep their torque",
          "[system][degraded]") {
  CanopenDriveSystem s(DegradedConfig());
  REQUIRE(s.booted());
  JointCommand cmd;
  cmd.torque_Nm.fill(1.0);
  PlantJointState plant;
  PlantJointTorque out;
  JointFeedback fb;
  Tick(s, cmd, plant, &out, &fb);
  s.drive(4).InjectFault(0x2300);  // overcurrent, as 0x2F00 does
  for (int i = 0; i < 10; ++i) Tick(s, cmd, plant, &out, &fb);
  CHECK(s.master().state() == MasterState::kOperational);
  CHECK(s.master().isolated_mask() == (1u << 4));
  CHECK(s.master().HasEvent(MasterEventKind::kNodeIsolated, 5));
  CHECK_FALSE(s.master().HasEvent(MasterEventKind::kQuickStopAll));
  CHECK((fb.fault_mask & (1u << 4)) != 0);
  CHECK((fb.statusword[4] & 0x08) != 0);  // the faulted drive still reports (statusword, position)
  CHECK(EnabledCount(s) == 8);
  for (int k = 0; k < kNumJoints; ++k) {
    INFO("joint " << k);
    if (k == 4)
      CHECK(out.torque_Nm[k] == 0);
    else
      CHECK(std::abs(out.torque_Nm[k] - 1.0) < 0.01);
  }
  // The same fault with the policy off: quick stop of every drive (today's reaction).
  CanopenDriveSystemConfig c = DegradedConfig();
  c.master.degraded_on_drive_fault = false;
  CanopenDriveSystem q(c);
  REQUIRE(q.booted());
  Tick(q, cmd, plant, &out, &fb);
  q.drive(4).InjectFault(0x2300);
  for (int i = 0; i < 10; ++i) Tick(q, cmd, plant, &out, &fb);
  CHECK(q.master().state() == MasterState::kSafeStop);
  CHECK(EnabledCount(q) == 0);
}

TEST_CASE("degraded: a silent drive (no supply) is isolated, its later boot-up ignored",
          "[system][degraded]") {
  CanopenDriveSystem s(DegradedConfig());
  REQUIRE(s.booted());
  JointCommand cmd;
  cmd.torque_Nm.fill(0.5);
  PlantJointState plant;
  PlantJointTorque out;
  JointFeedback fb;
  Tick(s, cmd, plant, &out, &fb);
  s.drive_bank().SetPowered(2, false);
  // Past the master's TPDO tolerance and its 30 ms heartbeat consumer time.
  for (int i = 0; i < 100; ++i) Tick(s, cmd, plant, &out, &fb);
  CHECK(s.master().state() == MasterState::kOperational);
  CHECK(s.master().isolated_mask() == (1u << 2));
  CHECK(s.master().HasEvent(MasterEventKind::kHeartbeatLost, 3));  // logged, no safe stop
  CHECK(EnabledCount(s) == 8);
  s.drive_bank().SetPowered(2, true);
  for (int i = 0; i < 20; ++i) Tick(s, cmd, plant, &out, &fb);
  CHECK(s.master().state() == MasterState::kOperational);
  CHECK(EnabledCount(s) == 8);
}

TEST_CASE("degraded: the controller's enable = false while a node is isolated quick-stops all",
          "[system][degraded]") {
  CanopenDriveSystem s(DegradedConfig());
  REQUIRE(s.booted());
  JointCommand cmd;
  PlantJointState plant;
  PlantJointTorque out;
  JointFeedback fb;
  s.bus().SetFilter(DropLeg2Tpdos, nullptr);  // leg 2's three drives fall silent
  for (int i = 0; i < 6; ++i) Tick(s, cmd, plant, &out, &fb);
  CHECK(s.master().state() == MasterState::kOperational);
  CHECK(s.master().isolated_mask() == (7u << 6));  // three: at max_isolated_nodes
  cmd.enable = false;  // the controller: six drives of two legs cannot hold the platform
  for (int i = 0; i < 4; ++i) Tick(s, cmd, plant, &out, &fb);
  CHECK(s.master().state() == MasterState::kSafeStop);
  CHECK(s.master().HasEvent(MasterEventKind::kQuickStopAll));
}

TEST_CASE("degraded: more lost nodes than max_isolated_nodes, or a lost heartbeat: quick stop",
          "[system][degraded]") {
  CanopenDriveSystemConfig c = DegradedConfig();
  c.master.max_isolated_nodes = 2;
  CanopenDriveSystem s(c);
  REQUIRE(s.booted());
  JointCommand cmd;
  PlantJointState plant;
  PlantJointTorque out;
  JointFeedback fb;
  s.bus().SetFilter(DropLeg2Tpdos, nullptr);
  for (int i = 0; i < 6; ++i) Tick(s, cmd, plant, &out, &fb);
  CHECK(s.master().state() == MasterState::kSafeStop);

  CanopenDriveSystemConfig h = DegradedConfig();
  h.master.max_missed_tpdo_cycles = 1000;  // the heartbeat monitor alone
  CanopenDriveSystem t(h);
  REQUIRE(t.booted());
  t.bus().SetFilter(DropNode6All, nullptr);
  for (int i = 0; i < 100 && t.master().state() == MasterState::kOperational; ++i)
    Tick(t, cmd, plant, &out, &fb);
  CHECK(t.master().state() == MasterState::kSafeStop);
  CHECK(t.master().HasEvent(MasterEventKind::kHeartbeatLost, 6));
}

TEST_CASE("degraded: the isolated tick allocates nothing", "[system][degraded][alloc]") {
  CanopenDriveSystem s(DegradedConfig());
  REQUIRE(s.booted());
  JointCommand cmd;
  cmd.torque_Nm.fill(0.3);
  PlantJointState plant;
  PlantJointTorque out;
  JointFeedback fb;
  Tick(s, cmd, plant, &out, &fb);
  const uint64_t before = rapr::test::Allocations();
  s.drive(7).InjectFault(0x4310);
  for (int i = 0; i < 50; ++i) Tick(s, cmd, plant, &out, &fb);
  CHECK(rapr::test::Allocations() - before == 0);
  CHECK(s.master().isolated_mask() == (1u << 7));
}
