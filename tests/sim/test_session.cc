// The session loop: an observer sees every tick (and every N-th), every phase begin and end and the
// end; the whole in-process tick (plugin, drives, metrics, log) allocates nothing; the encoder zero
// offset is applied on the drive side and added back on the controller side.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "hil/sim/log_reader.h"
#include "hil/sim/runner.h"
#include "hil/sim/session.h"
#include "plugin/robot/robot_description.h"
#include "tests/common/alloc_counter.h"
#include "tests/sim/allocation_probe.h"

namespace {

namespace fs = std::filesystem;
using namespace rapr::sim;
const std::string kSrc = RAPR_SOURCE_DIR;

std::string Tmp(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("rapr-sim-session-" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

// Counts what it sees and checks the order of the hooks.
struct Recorder final : SessionObserver {
  uint64_t ticks = 0, last_tick = 0, begins = 0, ends = 0, finished = 0;
  bool in_order = true, phase_ok = true;
  size_t phase = 0;
  void OnPhaseBegin(Session&, size_t p) override {
    phase = p;
    ++begins;
  }
  void OnTick(Session& s, const TickRow& r) noexcept override {
    ++ticks;
    in_order &= r.tick > last_tick && r.tick == s.tick();
    phase_ok &= r.phase == phase;
    last_tick = r.tick;
  }
  void OnPhaseEnd(Session&, size_t p, const TickRow& last) override {
    ++ends;
    phase_ok &= last.phase == p;
  }
  void OnEnd(Session&, const SessionResult& r) override { finished = r.ticks; }
};

// Keeps the compiler from eliding a new/delete pair (allowed since C++14).
[[gnu::noinline]] void Escape(const void* p) { asm volatile("" : : "r"(p) : "memory"); }

using rapr::sim::test::AllocationProbe;

}  // namespace

TEST_CASE("session: an observer sees every tick, every N-th, every phase and the end",
          "[session]") {
  const Scenario sc = LoadScenario(kSrc + "/scenes/scenarios/teach_replay.yaml", kSrc);
  Recorder every, every7;
  RunOptions o;
  o.out_dir = Tmp("observer");
  o.progress = false;
  o.observers = {{&every, 1}, {&every7, 7}};
  const RunResult r = RunScenario(sc, o);
  REQUIRE(r.completed);
  CHECK(every.ticks == r.ticks);
  CHECK(every.last_tick == r.ticks);
  CHECK(every.in_order);
  CHECK(every.phase_ok);
  CHECK(every.begins == sc.phases.size());
  CHECK(every.ends == sc.phases.size());
  CHECK(every.finished == r.ticks);
  CHECK(every7.ticks == (r.ticks + 6) / 7);
  // The log saw the same ticks.
  CHECK(ReadLog(o.out_dir).rows() == r.ticks);
}

TEST_CASE("session: the in-process tick allocates nothing (ideal and CANopen drives, log, metrics)",
          "[session][alloc]") {
  {  // The counter counts this thread's allocations in this binary.
    rapr::test::AllocationCounter c;
    auto* p = new int(3);
    Escape(p);
    delete p;
    const uint64_t n = c.count();
    REQUIRE(n == 1);
  }
  for (const char* file :
       {"/scenes/scenarios/collab_push_fast.yaml", "/tests/split/split_short.yaml"}) {
    INFO(file);
    const Scenario sc = LoadScenario(kSrc + file, kSrc);
    AllocationProbe probe;
    RunOptions o;
    o.out_dir = Tmp("alloc");
    o.progress = false;
    o.log_zstd = true;
    o.log_qpos_every_n_ticks = 10;
    o.observers = {{&probe, 1}};
    const RunResult r = RunScenario(sc, o);
    REQUIRE(r.completed);
    const uint64_t worst = probe.worst, intervals = probe.intervals;
    CHECK(intervals + sc.phases.size() == r.ticks);
    CHECK(worst == 0);
  }
  // The probe sees an allocation in the loop: an observer that allocates on every tick.
  struct Allocating final : SessionObserver {
    void OnTick(Session&, const TickRow&) noexcept override {
      auto* p = new double[4];
      Escape(p);
      delete[] p;
    }
  } allocating;
  AllocationProbe probe;
  RunOptions o;
  o.out_dir = Tmp("alloc-bad");
  o.progress = false;
  o.observers = {{&allocating, 1}, {&probe, 1}};
  REQUIRE(RunScenario(LoadScenario(kSrc + "/tests/split/split_short.yaml", kSrc), o).completed);
  const uint64_t worst = probe.worst;
  CHECK(worst == 1);
}

TEST_CASE("session: the encoder zero offset is the drives' and the controller adds it back",
          "[session]") {
  // Offsets of a few mrad on every joint, in a copy of the robot file.
  rapr::robot::RobotDescription robot =
      rapr::robot::LoadRobotDescription(kSrc + "/scenes/robot/rapr9.yaml");
  std::array<double, 9> q0{};
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) {
      q0[3 * i + k] = 1e-3 * (3 * i + k - 4);  // -4 .. +4 mrad
      robot.legs[i].joints[k].encoder_zero_offset_rad = q0[3 * i + k];
    }
  const std::string dir = Tmp("offset");
  const std::string offset_file = dir + "/rapr9_offsets.yaml";
  std::ofstream(offset_file) << rapr::robot::WriteRobotDescription(robot);
  auto scenario = [&](const std::string& name, const std::string& plant, const std::string& ctl,
                      const std::string& drives) {
    const std::string p = dir + "/" + name + ".yaml";
    std::ofstream(p) << "name: " << name << "\ndrives: " << drives
                     << "\nplant: {robot_file: " << plant << "}\ncontroller: {robot_file: " << ctl
                     << "}\nphases:\n  - name: hold\n    mode: task\n    duration_s: 0.3\n"
                        "    trajectory:\n      - hold: 0.3\n";
    return LoadScenario(p, kSrc);
  };
  const std::string nominal = kSrc + "/scenes/robot/rapr9.yaml";
  const double count = 2 * M_PI / ((1 << 20) * robot.actuation.belt_ratio);
  for (const char* drives : {"ideal", "canopen"}) {
    INFO(drives);
    auto run = [&](const Scenario& sc) {
      RunOptions o;
      o.out_dir = dir + "/" + sc.name + "-" + drives;
      o.progress = false;
      o.log_precision = LogPrecision::kExact;
      const RunResult r = RunScenario(sc, o);
      REQUIRE(r.completed);
      return ReadLog(o.out_dir);
    };
    // Both sides know the offsets: the controller reads the true angle (within one count).
    const LogTable both = run(scenario("both", offset_file, offset_file, drives));
    // Only the plant has them (an uncalibrated controller): it reads q - q0.
    const LogTable plant_only = run(scenario("plant_only", offset_file, nominal, drives));
    const auto names = rapr::robot::JointNames(robot);
    for (int k = 0; k < 9; ++k) {
      const auto& qm = both.col("q_meas_" + names[k] + "_rad");
      const auto& qt = both.col("q_true_" + names[k] + "_rad");
      const auto& qm2 = plant_only.col("q_meas_" + names[k] + "_rad");
      const auto& qt2 = plant_only.col("q_true_" + names[k] + "_rad");
      for (size_t i = 1; i < both.rows(); i += 50) {  // row 0: the drives' boot sample
        INFO("joint " << names[k] << " row " << i);
        CHECK(qm[i] <= qt[i] + 1e-12);
        CHECK(qm[i] > qt[i] - count - 1e-12);
        CHECK(std::abs((qm2[i] - qt2[i]) + q0[k]) < count + 1e-12);
      }
    }
    // With the offsets known on both sides the robot holds home as without offsets.
    CHECK(std::abs(both.col("p_true_z_m").back() - robot.home.p_WP_W.z()) < 1e-4);
  }
}

TEST_CASE("session: the scenario's period and filter win over the scene's, with a warning",
          "[session]") {
  // A copy of the scene that sets its own velocity filter and an old qpos offset.
  std::ifstream in(kSrc + "/scenes/rapr9.xml");
  std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string dir = Tmp("precedence");
  fs::create_directories(dir + "/robot");
  fs::copy_file(kSrc + "/scenes/robot/rapr9.yaml", dir + "/robot/rapr9.yaml");
  auto write = [&](const std::string& name, const std::string& extra) {
    std::string x = xml;
    x.replace(x.find("  </custom>"), 0, extra);
    std::ofstream(dir + "/" + name) << x;
    std::ofstream(dir + "/" + name + ".yaml")
        << "name: p\nscene: " << name << "\ncontroller: {velocity_filter_hz: 250}\n"
        << "phases:\n  - {name: hold, mode: task, duration_s: 0.01, trajectory: [{hold: 0.01}]}\n";
    return LoadScenario(dir + "/" + name + ".yaml", kSrc);
  };
  const Scenario sc = write(
      "filter.xml", "    <numeric name=\"rapr_velocity_filter_hz\" size=\"1\" data=\"100\"/>\n");
  RunOptions o;
  o.out_dir = dir + "/run";
  o.progress = false;
  const RunResult r = RunScenario(sc, o);
  REQUIRE(r.completed);
  REQUIRE(r.warnings.size() == 1);
  CHECK_THAT(r.warnings[0], Catch::Matchers::Contains("filter.xml") &&
                                Catch::Matchers::Contains("velocity_filter_hz 250") &&
                                Catch::Matchers::Contains("the model's 100"));
  // The removed plugin setting is refused with a message saying what replaces it.
  const Scenario old =
      write("offset.xml",
            "    <numeric name=\"rapr_qpos_offset_rad\" size=\"9\" data=\"0 0 0 0 0 0 0 0 0\"/>\n");
  const RunResult bad = RunScenario(old, o);
  CHECK_FALSE(bad.completed);
  CHECK_THAT(bad.error, Catch::Matchers::Contains("rapr_qpos_offset_rad") &&
                            Catch::Matchers::Contains("encoder_zero_offset_rad"));
}

TEST_CASE(
    "session: the plant's post-step handle F/T equals MuJoCo's in-step sensors, tick for tick",
    "[session]") {
  // The committed scene has no F/T sensors (issue 13): the plant computes the handle's reading
  // after each step (scene::LeafSiteForceTorque). The same scene with MuJoCo's <force>/<torque>
  // sensors added must log the same rows, under a hand pushing the handle.
  std::ifstream in(kSrc + "/scenes/rapr9.xml");
  std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  REQUIRE(xml.find("<sensor>") == std::string::npos);
  const std::string dir = Tmp("ft");
  fs::create_directories(dir + "/robot");
  fs::copy_file(kSrc + "/scenes/robot/rapr9.yaml", dir + "/robot/rapr9.yaml");
  auto run = [&](const std::string& name, const std::string& scene_xml) {
    std::ofstream(dir + "/" + name + ".xml") << scene_xml;
    std::ofstream(dir + "/" + name + ".yaml")
        << "name: " << name << "\nscene: " << name << ".xml\n"
        << "phases:\n  - name: push\n    mode: collaborative\n    duration_s: 0.3\n"
        << "    operator: {type: hand, stiffness_N_per_m: 200, damping_Ns_per_m: 20,\n"
        << "               path: [{offset_m: [0.02, 0.01, 0], duration_s: 0.3}]}\n";
    RunOptions o;
    o.out_dir = dir + "/" + name + "_run";
    o.progress = false;
    const RunResult r = RunScenario(LoadScenario(dir + "/" + name + ".yaml", kSrc), o);
    INFO(r.error);
    REQUIRE(r.completed);
    return ReadLog(o.out_dir);
  };
  std::string with = xml;
  with.replace(with.find("  <custom>"), 0,
               "  <sensor>\n    <force name=\"handle_force\" site=\"handle_ft\"/>\n"
               "    <torque name=\"handle_torque\" site=\"handle_ft\"/>\n  </sensor>\n");
  const LogTable a = run("post_step", xml), b = run("in_step", with);
  REQUIRE(a.rows() == b.rows());
  REQUIRE(a.rows() > 500);
  REQUIRE(a.names == b.names);
  double peak_fx = 0;
  for (size_t c = 0; c < a.names.size(); ++c) {
    if (a.names[c].find("wall") != std::string::npos) continue;
    INFO("column " << a.names[c]);
    for (size_t r = 0; r < a.rows(); ++r) {
      const double x = a.columns[c][r], y = b.columns[c][r];
      if (!(x == y || (std::isnan(x) && std::isnan(y)))) {
        INFO("row " << r << ": " << x << " vs " << y);
        FAIL_CHECK("differs");
        break;
      }
    }
  }
  for (double f : a.col("ft_fx_N")) peak_fx = std::max(peak_fx, std::abs(f));
  CHECK(peak_fx > 0.5);  // the hand loaded the handle
}
