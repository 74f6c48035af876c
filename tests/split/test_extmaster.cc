// `rapr plant --clock sync` for an external master, over in-process buses in this process: the
// master here is written from raw CANopen frames (NMT, expedited SDO, SYNC, 4-byte RPDO1 of the
// classic profile, TPDO1), not with the project's drives::Master. Checks: the nine drives boot and
// walk to Operation enabled, gravity torques hold the platform, a quick stop reaches every drive,
// NMT Stop ends the run; the run is deterministic whatever the master thread's pace; its log equals
// the replay of its commands through the in-process path (our master, MemoryBus) to 1e-9, and a
// replay of altered commands does not.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <unistd.h>

#include "hil/bus/bus_spec.h"
#include "hil/bus/transport_port.h"
#include "hil/sim/log_reader.h"
#include "hil/split/external_plant.h"
#include "hil/split/log_compare.h"
#include "tests/common/alloc_counter.h"

namespace {

namespace fs = std::filesystem;
using rapr::canopen::Frame;
const std::string kSrcX = RAPR_SOURCE_DIR_STR;
const std::string kHold = kSrcX + "/tests/extmaster/hold.yaml";

// Gravity at home, joint side (README check values: 0.561418816, 0.667311237, 0.649061171 N m
// per leg) / belt 72/34 / rated 5 N m, in per mille, rounded.
constexpr int16_t kGravityPerMille[3] = {53, 63, 61};

Frame Make(uint16_t id, const void* d, uint8_t len) {
  Frame f;
  f.can_id = id;
  f.len = len;
  if (len) std::memcpy(f.data, d, len);
  return f;
}

// A raw-frame CANopen master on three in-process buses (nodes 1-3, 4-6, 7-9).
class RawMaster {
 public:
  explicit RawMaster(rapr::bus::InProcessHub* hub) {
    for (int b = 0; b < 3; ++b) {
      rapr::bus::ReceiveConfig rx;
      rx.error_mask = 0;
      t_[b] = rapr::bus::MakeTransport(rapr::bus::ParseBusSpec("inproc:leg" + std::to_string(b)),
                                       "master", rx, hub);
      t_[b]->Open();
      p_[b] = std::make_unique<rapr::bus::TransportPort>(*t_[b], 1024, 1024);
    }
  }
  ~RawMaster() {
    for (int b = 0; b < 3; ++b) {
      p_[b].reset();
      t_[b]->Close();
    }
  }
  void Send(int b, const Frame& f) {
    p_[b]->Send(f);
    p_[b]->Flush();
  }
  // Frames of bus b until pred is true (false after 5 s).
  template <class P>
  bool Until(int b, P pred) {
    for (int i = 0; i < 5000; ++i) {
      Frame f;
      while (p_[b]->Receive(&f)) {
        if (f.cob_id() > 0x080 && f.cob_id() <= 0x0FF && f.data[0] | f.data[1]) ++emcy_;
        if (pred(f)) return true;
      }
      t_[b]->WaitReadable(1'000'000);
    }
    return false;
  }
  bool Sdo(int node, uint16_t index, uint8_t sub, uint32_t v, int size) {
    const uint8_t cmd = size == 1 ? 0x2F : size == 2 ? 0x2B : 0x23;
    uint8_t d[8] = {cmd, static_cast<uint8_t>(index), static_cast<uint8_t>(index >> 8), sub};
    std::memcpy(d + 4, &v, 4);
    const int b = (node - 1) / 3;
    Send(b, Make(0x600 + node, d, 8));
    bool ok = false;
    const bool got = Until(b, [&](const Frame& f) {
      if (f.cob_id() != 0x580 + node) return false;
      ok = f.data[0] == 0x60;
      return true;
    });
    return got && ok;
  }
  // One cycle: SYNC then RPDO1 (controlword, torque) per bus, then every TPDO1.
  bool Cycle(const uint16_t* cw, const int16_t* tq, uint16_t* sw, int32_t* pos) {
    for (int b = 0; b < 3; ++b) {
      p_[b]->Send(Make(0x080, nullptr, 0));
      for (int n = 3 * b + 1; n <= 3 * b + 3; ++n) {
        uint8_t d[4];
        std::memcpy(d, &cw[n - 1], 2);
        std::memcpy(d + 2, &tq[n - 1], 2);
        p_[b]->Send(Make(0x200 + n, d, 4));
      }
      p_[b]->Flush();
      if (slow_) std::this_thread::sleep_for(std::chrono::microseconds(1500));
    }
    for (int b = 0; b < 3; ++b) {
      int got = 0;
      if (!Until(b, [&](const Frame& f) {
            const int n = f.cob_id() - 0x180;
            if (n < 3 * b + 1 || n > 3 * b + 3 || f.len != 8) return false;
            std::memcpy(&sw[n - 1], f.data, 2);
            std::memcpy(&pos[n - 1], f.data + 2, 4);
            return ++got == 3;
          }))
        return false;
    }
    return true;
  }
  int emcy_ = 0;
  bool slow_ = false;

 private:
  std::unique_ptr<rapr::bus::Transport> t_[3];
  std::unique_ptr<rapr::bus::TransportPort> p_[3];
};

struct MasterOutcome {
  bool booted = false, enabled = false, held_cycles_ok = false;
  int quick_stopped = 0;
  int32_t worst_counts = 0;
  int emcy = 0;
};

// The master's whole run: boot, SDO, walk, hold, quick stop, NMT Stop.
MasterOutcome RunRawMaster(rapr::bus::InProcessHub* hub, int hold_cycles, bool slow,
                           uint32_t sync_monitor_us = 500) {
  MasterOutcome out;
  RawMaster m(hub);
  m.slow_ = slow;
  const uint8_t reset[2] = {0x81, 0};
  for (int b = 0; b < 3; ++b) m.Send(b, Make(0x000, reset, 2));
  int booted = 0;
  for (int b = 0; b < 3; ++b) {
    int here = 0;
    if (m.Until(b, [&](const Frame& f) {
          return f.cob_id() > 0x700 && f.len == 1 && f.data[0] == 0 && ++here == 3;
        }))
      booted += 3;
  }
  out.booted = booted == 9;
  for (int n = 1; n <= 9; ++n)
    out.booted &= m.Sdo(n, 0x6060, 0, 10, 1) && m.Sdo(n, 0x1006, 0, sync_monitor_us, 4);
  const uint8_t start[2] = {0x01, 0};
  for (int b = 0; b < 3; ++b) m.Send(b, Make(0x000, start, 2));
  uint16_t cw[9], sw[9] = {};
  int16_t tq[9] = {};
  int32_t pos[9] = {}, pos0[9] = {};
  for (auto& c : cw) c = 0x06;
  for (int i = 0; i < 200 && !out.enabled; ++i) {
    if (!m.Cycle(cw, tq, sw, pos)) return out;
    out.enabled = true;
    for (int k = 0; k < 9; ++k) {
      out.enabled &= (sw[k] & 0x6F) == 0x27;
      cw[k] = (sw[k] & 0x4F) == 0x40 ? 0x06 : (sw[k] & 0x6F) == 0x21 ? 0x07 : 0x0F;
    }
  }
  std::memcpy(pos0, pos, sizeof pos);
  for (int k = 0; k < 9; ++k) {
    cw[k] = 0x0F;
    tq[k] = kGravityPerMille[k % 3];
  }
  out.held_cycles_ok = true;
  for (int i = 0; i < hold_cycles; ++i) {
    if (!m.Cycle(cw, tq, sw, pos)) return out;
    for (int k = 0; k < 9; ++k) {
      out.held_cycles_ok &= (sw[k] & 0x6F) == 0x27;
      out.worst_counts = std::max(out.worst_counts, std::abs(pos[k] - pos0[k]));
    }
  }
  for (int k = 0; k < 9; ++k) {
    cw[k] = 0x02;
    tq[k] = 0;
  }
  bool qs[9] = {};
  for (int i = 0; i < 40; ++i) {
    if (!m.Cycle(cw, tq, sw, pos)) return out;
    for (int k = 0; k < 9; ++k) qs[k] |= (sw[k] & 0x6F) == 0x07 || (sw[k] & 0x4F) == 0x40;
  }
  for (bool q : qs) out.quick_stopped += q;
  const uint8_t stop[2] = {0x02, 0};
  for (int b = 0; b < 3; ++b) m.Send(b, Make(0x000, stop, 2));
  out.emcy = m.emcy_;
  return out;
}

std::string OutDir(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("rapr-extmaster-" + std::to_string(::getpid())) / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

struct Run {
  rapr::split::ExternalPlantResult plant;
  MasterOutcome master;
};

// Counts the plant thread's heap allocations from its 10th tick to its last.
struct TickAllocations final : rapr::sim::SessionObserver {
  void OnTick(rapr::sim::Session&, const rapr::sim::TickRow& r) noexcept override {
    if (r.tick == 10) at10 = rapr::test::ThreadAllocationCount();
    if (r.tick >= 10) last = rapr::test::ThreadAllocationCount();
    ticks = r.tick;
  }
  uint64_t at10 = 0, last = 0, ticks = 0;
};

Run RunPair(const std::string& out, int hold, bool slow,
            rapr::split::ExternalClock clock = rapr::split::ExternalClock::kSync,
            TickAllocations* allocs = nullptr, const std::string& scenario = kHold) {
  rapr::bus::InProcessHub hub;
  for (int b = 0; b < 3; ++b) hub.Get("leg" + std::to_string(b));
  rapr::split::ExternalPlantOptions o;
  o.split.buses = {"inproc:leg0", "inproc:leg1", "inproc:leg2"};
  o.split.scenario_file = scenario;
  o.split.source_dir = kSrcX;
  o.split.out_dir = out;
  o.split.hub = &hub;
  o.split.quiet = true;
  o.split.peer_timeout_ms = 5000;
  o.clock = clock;
  o.pdo_profile = rapr::drives::PdoProfile::kClassic;
  if (allocs) o.observers.push_back(allocs);
  Run r;
  std::thread t([&] { r.plant = rapr::split::RunExternalPlant(o); });
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the plant opens its buses
  // Wall clock: no SYNC monitoring (a test thread on a loaded machine is no real-time master).
  r.master = RunRawMaster(&hub, hold, slow, clock == rapr::split::ExternalClock::kWall ? 0 : 500);
  t.join();
  return r;
}

double MaxDrift(const std::string& csv, size_t rows) {
  rapr::sim::LogTable t = rapr::sim::ReadLog(csv);
  const auto& x = t.col("p_true_x_m");
  const auto& y = t.col("p_true_y_m");
  const auto& z = t.col("p_true_z_m");
  double d = 0;
  for (size_t i = 0; i < std::min(rows, x.size()); ++i)
    d = std::max(d, std::sqrt(std::pow(x[i] - x[0], 2) + std::pow(y[i] - y[0], 2) +
                              std::pow(z[i] - z[0], 2)));
  return d;
}

}  // namespace

TEST_CASE("external master (raw frames, classic PDOs): boot, walk, hold, quick stop, replay",
          "[split][extmaster]") {
  const int hold = 600;
  const std::string dir = OutDir("sync");
  Run r = RunPair(dir, hold, false);
  INFO(r.plant.split.message);
  REQUIRE(r.plant.split.exit_code == 0);
  CHECK(r.master.booted);
  CHECK(r.master.enabled);
  CHECK(r.master.held_cycles_ok);
  CHECK(r.master.quick_stopped == 9);
  CHECK(r.master.emcy == 0);
  // The physics ran one tick per SYNC from the first SYNC after all nine were enabled: the
  // master's hold and its quick stop.
  CHECK(r.plant.split.ticks == hold + 40);
  CHECK(r.plant.syncs == r.plant.boot_syncs + r.plant.split.ticks);
  CHECK(r.master.worst_counts < 350);  // < 1 mrad at the joint
  CHECK(MaxDrift(dir + "/plant.csv", hold) < 1e-3);
  CHECK(fs::exists(dir + "/metrics.json"));
  CHECK(fs::exists(dir + "/report.md"));
  CHECK(fs::exists(dir + "/log.json"));

  SECTION("the same commands replayed through the in-process path: equal to 1e-9") {
    uint64_t ticks = 0;
    const std::string rep = OutDir("replay");
    const std::string err = rapr::split::RunCommandReplay(
        kHold, kSrcX, dir + "/commands.csv", rep, rapr::drives::PdoProfile::kClassic, &ticks);
    REQUIRE(err.empty());
    CHECK(ticks == static_cast<uint64_t>(hold + 1));  // up to the quick stop
    rapr::split::LogComparison c =
        rapr::split::CompareLogs(dir + "/plant.csv", rep + "/plant.csv", 1e-9, false);
    INFO(c.error << " worst " << c.worst);
    CHECK(c.ok);
    CHECK(c.rows == ticks);
    CHECK(c.max_abs_diff <= 1e-9);
  }
  SECTION("a replay of altered commands differs (the comparison can fail)") {
    std::ifstream in(dir + "/commands.csv");
    std::ostringstream alt;
    std::string line;
    int ln = 0;
    while (std::getline(in, line)) {
      if (++ln == 300) {  // tick 299: drive 5's torque + 3 per mille
        std::vector<std::string> f;
        std::stringstream s(line);
        for (std::string x; std::getline(s, x, ',');) f.push_back(x);
        f[3 + 3 * 4] = std::to_string(std::stoi(f[3 + 3 * 4]) + 3);
        line.clear();
        for (size_t i = 0; i < f.size(); ++i) line += (i ? "," : "") + f[i];
      }
      alt << line << "\n";
    }
    const std::string rep = OutDir("replay-alt");
    std::ofstream(rep + "/commands.csv") << alt.str();
    uint64_t ticks = 0;
    REQUIRE(rapr::split::RunCommandReplay(kHold, kSrcX, rep + "/commands.csv", rep + "/out",
                                          rapr::drives::PdoProfile::kClassic, &ticks)
                .empty());
    rapr::split::LogComparison c =
        rapr::split::CompareLogs(dir + "/plant.csv", rep + "/out/plant.csv", 1e-9, false);
    CHECK_FALSE(c.ok);
    CHECK(c.max_abs_diff > 1e-9);
  }
}

TEST_CASE("external master, sync clock: deterministic whatever the master's pace",
          "[split][extmaster]") {
  const std::string a = OutDir("fast"), b = OutDir("slow");
  TickAllocations allocs;
  Run fast = RunPair(a, 200, false, rapr::split::ExternalClock::kSync, &allocs);
  CHECK(allocs.ticks == fast.plant.split.ticks);
  CHECK(allocs.last - allocs.at10 == 0);  // the plant's tick allocates nothing
  Run slow = RunPair(b, 200, true);
  REQUIRE(fast.plant.split.exit_code == 0);
  REQUIRE(slow.plant.split.exit_code == 0);
  // 1.5 ms between the buses' SYNCs (3 x 0x1006): the drives' time is SYNC time, no SYNC loss.
  CHECK(slow.master.emcy == 0);
  CHECK(fast.master.emcy == 0);
  rapr::split::LogComparison c =
      rapr::split::CompareLogs(a + "/plant.csv", b + "/plant.csv", 0.0, true);
  INFO(c.error << " worst " << c.worst);
  CHECK(c.ok);
  CHECK(c.rows == fast.plant.split.ticks);
}

TEST_CASE("external master, wall clock: the drives run on the 2 kHz clock, figures reported",
          "[split][extmaster]") {
  const std::string dir = OutDir("wall");
  Run r = RunPair(dir, 400, false, rapr::split::ExternalClock::kWall);
  INFO(r.plant.split.message);
  REQUIRE(r.plant.split.exit_code == 0);
  CHECK(r.master.enabled);
  CHECK(r.master.held_cycles_ok);
  CHECK(r.master.quick_stopped == 9);
  CHECK(r.plant.split.ticks > 0);
  const rapr::time::RtReport& rt = r.plant.split.rt;
  CHECK(rt.used);
  CHECK(rt.cycles >= r.plant.split.ticks);      // boot cycles and physics ticks on the pacer
  CHECK(rt.sync_to_feedback_ns.size() >= 440);  // a latency sample per SYNC answered
  CHECK(MaxDrift(dir + "/plant.csv", 100) < 1e-3);
  std::ifstream mj(dir + "/metrics.json");
  std::stringstream ss;
  ss << mj.rdbuf();
  CHECK_THAT(ss.str(), Catch::Contains("sync_to_tpdo_us"));
}

TEST_CASE("external plant: bad inputs are refused with the reason", "[split][extmaster]") {
  rapr::split::ExternalPlantOptions o;
  o.split.buses = {"inproc:a", "inproc:b"};
  o.split.scenario_file = kHold;
  o.split.source_dir = kSrcX;
  o.split.out_dir = OutDir("bad");
  rapr::bus::InProcessHub hub;
  o.split.hub = &hub;
  rapr::split::ExternalPlantResult r = rapr::split::RunExternalPlant(o);
  CHECK(r.split.exit_code == rapr::kExitInternal);
  CHECK_THAT(r.split.message, Catch::Contains("split evenly"));
  o.split.buses = {"inproc:a"};
  o.split.scenario_file = kSrcX + "/no/such.yaml";
  r = rapr::split::RunExternalPlant(o);
  CHECK(r.split.exit_code == rapr::kExitBadInput);
  uint64_t ticks = 0;
  const std::string e =
      rapr::split::RunCommandReplay(kHold, kSrcX, kSrcX + "/no/commands.csv", OutDir("bad2"),
                                    rapr::drives::PdoProfile::kFd, &ticks);
  CHECK_THAT(e, Catch::Contains("cannot be read"));
  const std::string bad = OutDir("bad3") + "/commands.csv";
  std::ofstream(bad) << "tick,controlword_1\n1,2,x\n";
  CHECK_THAT(rapr::split::RunCommandReplay(kHold, kSrcX, bad, OutDir("bad4"),
                                           rapr::drives::PdoProfile::kFd, &ticks),
             Catch::Contains(":2: expected 28 integers"));
}

TEST_CASE("external plant: plant-side faults act for any master, controller-side ones refused",
          "[split][extmaster]") {
  // The hold scenario with a drive fault of joint 4 (node 5) at tick 300 of the physics.
  const std::string dir = OutDir("fault");
  std::string yaml;
  {
    std::ifstream in(kHold);
    std::stringstream ss;
    ss << in.rdbuf();
    yaml = ss.str();
  }
  const std::string sc = dir + "/hold_fault.yaml";
  std::ofstream(sc) << yaml
                    << "faults:\n  - {at_tick: 300, kind: drive_fault, cause: overcurrent, "
                       "target: joint:4}\n";
  Run r = RunPair(dir + "/out", 600, false, rapr::split::ExternalClock::kSync, nullptr, sc);
  INFO(r.plant.split.message);
  REQUIRE(r.plant.split.exit_code == 0);
  CHECK(r.master.emcy >= 1);  // the drive's EMCY 0x2300 reached the master
  const rapr::sim::LogTable t = rapr::sim::ReadLog(dir + "/out/plant.csv");
  const auto& tick = t.col("tick");
  const auto& mask = t.col("drive_state_fault_mask");
  REQUIRE(t.rows() > 300);
  for (size_t i = 0; i < t.rows(); ++i) {
    INFO("tick " << tick[i]);
    if (tick[i] < 300)
      CHECK(mask[i] == 0);
    else
      CHECK((static_cast<int>(mask[i]) & (1 << 4)) != 0);  // from its tick on
  }
  std::ifstream fm(dir + "/out/fault_metrics_plant.json");
  std::stringstream fs_;
  fs_ << fm.rdbuf();
  CHECK(fs_.str().find("\"detect_cycles\": 0") != std::string::npos);
  CHECK(fs_.str().find("0x603F = 0x2300") != std::string::npos);

  // An overrun is the controller's fault: exit 2 naming the key.
  const std::string bad = dir + "/hold_overrun.yaml";
  std::ofstream(bad) << yaml << "faults:\n  - {at_tick: 300, kind: overrun, ticks: 5}\n";
  rapr::split::ExternalPlantOptions o;
  o.split.buses = {"inproc:leg0", "inproc:leg1", "inproc:leg2"};
  o.split.scenario_file = bad;
  o.split.source_dir = kSrcX;
  o.split.out_dir = dir + "/bad";
  o.split.quiet = true;
  const rapr::split::ExternalPlantResult b = rapr::split::RunExternalPlant(o);
  CHECK(b.split.exit_code == 2);
  CHECK(b.split.message.find("key 'faults[0]': overrun is the controller's fault") !=
        std::string::npos);
}
