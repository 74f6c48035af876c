// The ideal drive's bench imperfections for robustness sweeps (plant.drive_latency_cycles,
// plant.torque_constant_scale, plant.encoder_noise_counts): latency N applies the command of N
// cycles before, the torque-constant scale multiplies the clamped torque, the noise is Gaussian in
// counts and the same for a seed; none of them allocates on the tick.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "drives/ideal_drive.h"
#include "plugin/robot/robot_description.h"
#include "plugin/tick/drive_config.h"
#include "tests/drives/alloc_counter.h"

using namespace rapr::drives;

namespace {
IdealDriveSystem::Config RobotIdeal(int latency) {
  static const rapr::robot::RobotDescription robot =
      rapr::robot::LoadRobotDescription(RAPR_SOURCE_DIR "/scenes/robot/rapr9.yaml");
  return rapr::tick::IdealDriveConfigFor(robot, latency);
}
// Writes command c (torque c on joint 0) in cycle c and returns the torque applied each cycle.
std::vector<double> Applied(IdealDriveSystem& d, int cycles) {
  std::vector<double> out;
  PlantJointTorque t;
  for (int c = 1; c <= cycles; ++c) {
    JointCommand cmd;
    cmd.torque_Nm[0] = c;
    d.WriteCommand(cmd);
    d.ProcessCycle(500, &t);
    out.push_back(t.torque_Nm[0]);
  }
  return out;
}
}  // namespace

TEST_CASE("ideal drive: latency N applies the command of N cycles before", "[ideal]") {
  for (int n : {0, 1, 2, 7, IdealDriveSystem::kMaxLatencyCycles}) {
    IdealDriveSystem d(RobotIdeal(n));
    d.Reset();
    d.WriteCommand(JointCommand{});  // enable
    std::vector<double> a = Applied(d, 60);
    for (int c = 1; c <= 60; ++c) {
      double expect = c - n >= 1 ? c - n : 0.0;
      INFO("latency " << n << " cycle " << c);
      CHECK(a[c - 1] == std::min(expect, RobotIdeal(n).peak_torque_Nm));
    }
  }
  auto bad = RobotIdeal(1);
  bad.latency_cycles = IdealDriveSystem::kMaxLatencyCycles + 1;
  CHECK_THROWS_AS(IdealDriveSystem(bad), std::invalid_argument);
  bad.latency_cycles = -1;
  CHECK_THROWS_AS(IdealDriveSystem(bad), std::invalid_argument);
}

TEST_CASE("ideal drive: the torque-constant scale multiplies the clamped torque", "[ideal]") {
  auto c = RobotIdeal(0);
  c.torque_constant_scale[0] = 1.1;
  IdealDriveSystem d(c);
  JointCommand cmd;
  cmd.torque_Nm[0] = 2.0;
  cmd.torque_Nm[1] = 2.0;
  PlantJointTorque t;
  d.WriteCommand(cmd);
  d.ProcessCycle(500, &t);
  CHECK(t.torque_Nm[0] == Approx(2.2).epsilon(1e-15));
  CHECK(t.torque_Nm[1] == 2.0);
  cmd.torque_Nm[0] = 1e3;  // above the peak: the current limit clamps, then the constant scales
  d.WriteCommand(cmd);
  d.ProcessCycle(500, &t);
  CHECK(t.torque_Nm[0] == Approx(1.1 * c.peak_torque_Nm));
  // The drive reports what it believes it applies (the demand, clamped).
  PlantJointState s;
  d.SampleFeedback(s);
  JointFeedback fb;
  d.ReadFeedback(&fb);
  CHECK(fb.torque_actual_Nm[0] == c.peak_torque_Nm);
  c.torque_constant_scale[3] = 0;
  CHECK_THROWS_AS(IdealDriveSystem(c), std::invalid_argument);
  c.torque_constant_scale[3] = NAN;
  CHECK_THROWS_AS(IdealDriveSystem(c), std::invalid_argument);
}

TEST_CASE("ideal drive: encoder noise is Gaussian in counts, the same for a seed", "[ideal]") {
  auto c = RobotIdeal(1);
  PlantJointState s;
  for (int k = 0; k < kNumJoints; ++k) s.position_rad[k] = 0.3 + 0.01 * k;
  IdealDriveSystem clean(c);
  clean.SampleFeedback(s);
  JointFeedback f0;
  clean.ReadFeedback(&f0);
  c.encoder_noise_counts = 4.0;
  c.noise_seed = 11;
  auto draw = [&](IdealDriveSystem& d, int n) {
    std::vector<double> e;
    JointFeedback f;
    for (int i = 0; i < n; ++i) {
      d.SampleFeedback(s);
      d.ReadFeedback(&f);
      for (int k = 0; k < kNumJoints; ++k)
        e.push_back(double(f.motor_position_counts[k] - f0.motor_position_counts[k]));
    }
    return e;
  };
  IdealDriveSystem a(c), b(c);
  const uint64_t before = rapr::test::Allocations();
  PlantJointTorque t;
  for (int i = 0; i < 100; ++i) {
    a.WriteCommand(JointCommand{});
    a.ProcessCycle(500, &t);
    a.SampleFeedback(s);
  }
  CHECK(rapr::test::Allocations() == before);
  a.Reset();
  std::vector<double> ea = draw(a, 2000), eb = draw(b, 2000);
  CHECK(ea == eb);
  double m = 0, v = 0;
  for (double x : ea) m += x;
  m /= ea.size();
  for (double x : ea) v += (x - m) * (x - m);
  double sd = std::sqrt(v / (ea.size() - 1));
  CHECK(std::abs(m) < 0.15);
  CHECK(sd == Approx(std::sqrt(16.0 + 1.0 / 12)).epsilon(0.05));  // rounding adds 1/12 count^2
  c.noise_seed = 12;
  IdealDriveSystem other(c);
  CHECK(draw(other, 10) != std::vector<double>(ea.begin(), ea.begin() + 90));
  c.encoder_noise_counts = -1;
  CHECK_THROWS_AS(IdealDriveSystem(c), std::invalid_argument);
}
