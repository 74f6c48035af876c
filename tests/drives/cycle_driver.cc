// A small driver of the CANopen HIL cycle for callgrind (issue 13): the nine emulated SGD7S drives,
// the master and the memory bus of `drives: canopen`, booted, then N cycles of the tick's four
// calls (WriteCommand, ProcessCycle, SampleFeedback, ReadFeedback) with a moving plant and a
// varying torque command. Prints a digest of everything the drive system returned (feedback and
// applied torques, bit for bit), so that two builds can be compared for identical behaviour.
//
// Instructions per cycle, load-independent (the difference of two runs removes the boot):
//   valgrind --tool=callgrind --callgrind-out-file=/tmp/a build/tests/drives/drives_cycle_driver
//   2000 valgrind --tool=callgrind --callgrind-out-file=/tmp/b
//   build/tests/drives/drives_cycle_driver 4000 (Ir(b) - Ir(a)) / 2000; scripts/callgrind_drives.sh
//   does both and prints the figure.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>

#include "drives/canopen_drive_system.h"
#include "plugin/robot/robot_description.h"
#include "plugin/tick/drive_config.h"

namespace {
uint64_t Fnv(uint64_t h, const void* p, size_t n) {
  const auto* b = static_cast<const uint8_t*>(p);
  for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 0x100000001b3ull;
  return h;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace rapr::drives;
  const int cycles = argc > 1 ? std::atoi(argv[1]) : 2000;
  if (cycles <= 0) {
    std::fprintf(stderr, "usage: drives_cycle_driver CYCLES (> 0)\n");
    return 2;
  }
  const rapr::robot::RobotDescription robot =
      rapr::robot::LoadRobotDescription(RAPR_SOURCE_DIR "/scenes/robot/rapr9.yaml");
  CanopenDriveSystem sys(rapr::tick::CanopenConfigFor(robot, 500));
  if (!sys.booted()) {
    std::fprintf(stderr, "drives_cycle_driver: boot failed: %s\n", sys.master().error());
    return 1;
  }
  JointCommand cmd;
  cmd.enable = true;
  PlantJointState plant;
  PlantJointTorque applied;
  JointFeedback fb;
  uint64_t h = 0xcbf29ce484222325ull;
  double cpu_s = 0;  // thread CPU time of the four calls only (a rough figure: load-dependent)
  auto now = [] {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
  };
  for (int i = 0; i < cycles; ++i) {
    const double t = i * 500e-6;
    for (int k = 0; k < kNumJoints; ++k) {
      cmd.torque_Nm[k] = 8.0 * std::sin(3.0 * t + k);
      plant.position_rad[k] = 0.3 * std::sin(2.0 * t + 0.5 * k);
      plant.velocity_rad_per_s[k] = 0.6 * std::cos(2.0 * t + 0.5 * k);
    }
    const double t0 = now();
    sys.WriteCommand(cmd);
    sys.ProcessCycle(500, &applied);
    sys.SampleFeedback(plant);
    sys.ReadFeedback(&fb);
    cpu_s += now() - t0;
    h = Fnv(h, applied.torque_Nm.data(), sizeof(applied.torque_Nm));
    h = Fnv(h, fb.motor_position_counts.data(), sizeof(fb.motor_position_counts));
    h = Fnv(h, fb.torque_actual_Nm.data(), sizeof(fb.torque_actual_Nm));
    h = Fnv(h, fb.statusword.data(), sizeof(fb.statusword));
    h = Fnv(h, &fb.fault_mask, sizeof(fb.fault_mask));
    h = Fnv(h, &fb.all_fresh, sizeof(fb.all_fresh));
  }
  const bool healthy = sys.master().state() == MasterState::kOperational && fb.all_fresh;
  std::printf("cpu %.3f us per cycle (thread CPU time, incl. two clock reads)\n",
              1e6 * cpu_s / cycles);
  std::printf("cycles %d  digest %016llx  frames %llu  %s\n", cycles,
              static_cast<unsigned long long>(h),
              static_cast<unsigned long long>(sys.bus().frames_sent()),
              healthy ? "healthy" : "NOT healthy");
  return healthy ? 0 : 1;
}
