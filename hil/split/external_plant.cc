// `rapr plant --clock sync|wall` (external_plant.h): the plant and its drives for any CANopen
// master, and the replay of its commands through the in-process path.
#include "hil/split/external_plant.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "drives/canopen_drive_system.h"
#include "drives/drive_bank.h"
#include "hil/bus/bus_spec.h"
#include "hil/bus/fault_transport.h"
#include "hil/bus/transport_port.h"
#include "hil/sim/faults.h"
#include "hil/sim/plant_half.h"
#include "hil/sim/run_log.h"
#include "hil/sim/runner.h"
#include "hil/sim/session.h"
#include "hil/split/split_common.h"
#include "hil/split/split_faults.h"
#include "hil/time/realtime.h"
#include "hil/time/rt_report_json.h"
#include "plugin/tick/controller_side.h"
#include "plugin/tick/drive_config.h"

namespace rapr::split {

namespace {

using json = nlohmann::json;
constexpr uint16_t kSyncCob = 0x080;

const char* ClockName(ExternalClock c) { return c == ExternalClock::kSync ? "sync" : "wall"; }

// One recorded tick: what each drive ran the tick with (after the SYNC applied its RPDOs).
struct CommandRow {
  uint64_t tick = 0;
  std::array<uint16_t, 9> controlword{};
  std::array<int8_t, 9> mode{};
  std::array<int16_t, 9> torque_per_mille{};
};

// Platform hold and drive figures of a plant-only run (the controller's estimate is not here).
class PlantMetrics final : public sim::SessionObserver {
 public:
  explicit PlantMetrics(const drives::DriveBank* bank) : bank_(bank) {}
  void OnTick(sim::Session&, const sim::TickRow& r) noexcept override {
    if (ticks_ == 0) p0_ = r.pose_true;
    ++ticks_;
    bool enabled = true;
    for (int k = 0; k < drives::kNumJoints; ++k)
      enabled &= bank_->drive(k).state() == cia402::State::kOperationEnabled;
    if (enabled) {
      ++enabled_ticks_;
      drift_enabled_ = std::fmax(drift_enabled_, (r.pose_true.p_WP_W - p0_.p_WP_W).norm());
    }
    drift_ = std::fmax(drift_, (r.pose_true.p_WP_W - p0_.p_WP_W).norm());
    const Eigen::AngleAxisd aa(p0_.R_WB.transpose() * r.pose_true.R_WB);
    rot_ = std::fmax(rot_, std::fabs(aa.angle()) * 180.0 / M_PI);
    for (double t : r.tau_applied_Nm) peak_ = std::fmax(peak_, std::fabs(t));
    fault_ticks_ += r.drive_state_fault_mask != 0;
    no_sync_ += !r.sync_seen;
    closure_ = std::fmax(closure_, r.closure_violation_m);
    last_drift_ = (r.pose_true.p_WP_W - p0_.p_WP_W).norm();
  }
  std::map<std::string, double> Finish() const {
    return {{"ticks", static_cast<double>(ticks_)},
            {"platform_drift_max_m", drift_},
            {"platform_drift_max_all_enabled_m", drift_enabled_},
            {"ticks_all_enabled", static_cast<double>(enabled_ticks_)},
            {"platform_drift_final_m", last_drift_},
            {"platform_rotation_max_deg", rot_},
            {"peak_applied_torque_Nm", peak_},
            {"fault_ticks", static_cast<double>(fault_ticks_)},
            {"ticks_without_sync", static_cast<double>(no_sync_)},
            {"closure_violation_max_m", closure_}};
  }

 private:
  const drives::DriveBank* bank_;
  uint64_t ticks_ = 0, fault_ticks_ = 0, no_sync_ = 0, enabled_ticks_ = 0;
  sim::Pose p0_;
  double drift_enabled_ = 0, drift_ = 0, rot_ = 0, peak_ = 0, closure_ = 0, last_drift_ = 0;
};

// The buses for an external master: one endpoint per spec, the nodes split evenly, receiving
// what a drive receives (NMT, SYNC, its RPDOs and SDO requests, heartbeats).
class Buses {
 public:
  /// `faults` (may be null): every frame sent or received on bus b crosses bus::FaultTransport
  /// with this injector and bus index b (the master is not ours: both directions are filtered
  /// here).
  Buses(const std::vector<std::string>& specs, bus::InProcessHub* hub,
        bus::FaultInjector* faults = nullptr) {
    if (specs.empty()) throw bus::BusError("plant: no --bus given");
    if (drives::kNumJoints % static_cast<int>(specs.size()) != 0)
      throw bus::BusError("plant: " + std::to_string(specs.size()) +
                          " buses: the nine drives must split evenly (1, 3 or 9 --bus options)");
    per_bus_ = drives::kNumJoints / static_cast<int>(specs.size());
    for (size_t b = 0; b < specs.size(); ++b) {
      bus::ReceiveConfig rx;
      for (int k = 0; k < per_bus_; ++k) {
        auto f = bus::DriveNodeFilters(static_cast<uint8_t>(1 + b * per_bus_ + k));
        rx.filters.insert(rx.filters.end(), f.begin(), f.end());
      }
      rx.filters.push_back({0x700, 0x780});  // heartbeats 0x700..0x77F (consumer 0x1016)
      rx.error_mask = 0;
      transports_.push_back(bus::MakeTransport(bus::ParseBusSpec(specs[b]), "plant", rx, hub));
      transports_.back()->Open();
      bus::Transport* t = transports_.back().get();
      if (faults) {
        faulty_.push_back(
            std::make_unique<bus::FaultTransport>(*t, *faults, static_cast<int>(b), 1024));
        t = faulty_.back().get();
      }
      ports_.push_back(std::make_unique<bus::TransportPort>(*t, 1024, 512));
    }
  }
  ~Buses() {
    ports_.clear();
    faulty_.clear();
    for (auto& t : transports_) t->Close();
  }
  int size() const noexcept { return static_cast<int>(ports_.size()); }
  int BusOf(int joint) const noexcept { return joint / per_bus_; }
  bus::TransportPort& port(int b) noexcept { return *ports_[static_cast<size_t>(b)]; }
  void Wait(int b, int64_t ns) noexcept {
    if (ns > 0) ports_[static_cast<size_t>(b)]->transport().WaitReadable(ns);
  }
  void FlushAll(int64_t time_ns) noexcept {
    for (auto& p : ports_) {
      p->SetTime(time_ns);
      p->Flush();
    }
  }

 private:
  int per_bus_ = 3;
  std::vector<std::unique_ptr<bus::Transport>> transports_;
  std::vector<std::unique_ptr<bus::FaultTransport>> faulty_;
  std::vector<std::unique_ptr<bus::TransportPort>> ports_;
};

class ExternalPlantDriver final : public sim::TickDriver {
 public:
  ExternalPlantDriver(const ExternalPlantOptions& o, sim::PlantHalf* plant, drives::DriveBank* bank,
                      Buses* buses, uint32_t period_us, uint64_t max_ticks,
                      sim::FaultInjection* faults, PlantFaultRecorder* recorder)
      : o_(o),
        plant_(plant),
        bank_(bank),
        buses_(buses),
        period_us_(period_us),
        faults_(faults),
        rec_(recorder) {
    for (int k = 0; k < 9; ++k) {
      drive_bus_[k] = buses->BusOf(k);
      tx_[k] = &buses->port(drive_bus_[k]);
      auto& od = bank->drive(k).od();
      cw_[k] = od.Find(0x6040, 0);
      mode_[k] = od.Find(0x6061, 0);
      torque_[k] = od.Find(0x6071, 0);
    }
    synced_.assign(static_cast<size_t>(buses->size()), false);
    commands_.reserve(max_ticks + 1);
    if (o.clock == ExternalClock::kWall) {
      rt_.used = true;
      rt_.latency_name = "SYNC received -> its TPDOs sent (plant)";
      rt_.wake_late_ns.Reserve(max_ticks + 200000);
      rt_.period_ns.Reserve(max_ticks + 200000);
      rt_.sync_to_feedback_ns.Reserve(max_ticks + 200000);
    }
  }

  // Frozen physics until the start condition. @return 0 or an exit code with *why.
  int Boot(std::string* why) {
    bank_->PowerOn();
    plant_->JointState(&state_);
    last_wall_ns_ = time::MonotonicNs();
    const int64_t give_up = last_wall_ns_ + int64_t{o_.split.start_timeout_ms} * 1'000'000;
    if (o_.clock == ExternalClock::kWall) {
      time::EnterRealtime(&rt_);
      pacer_ = std::make_unique<time::Pacer>(int64_t{period_us_} * 1000);
    }
    // Boot-up frames go out at once (a master may be waiting for them).
    bank_->Process(0, tx_, &applied_);
    buses_->FlushAll(0);
    for (;;) {
      if (StartConditionHolds()) {
        // Tick 1 begins with its faults (the in-process order); from now on they act.
        if (faults_) faults_->Advance(1, plant_->model());
        running_ = faults_ != nullptr;
        return 0;
      }
      if (time::MonotonicNs() > give_up) {
        *why = "plant: the physics did not start within " +
               std::to_string(o_.split.start_timeout_ms) + " ms: " + DriveStates() +
               " (start condition: " + StartName() + ")";
        return kExitPeerLost;
      }
      if (o_.clock == ExternalClock::kSync) {
        const int r = WaitSyncCycle(o_.split.start_timeout_ms);
        if (r < 0) continue;  // no SYNC yet: the pre-SYNC wall clock ran the drives
        RunCycle(false, nullptr);
      } else {
        WallWait();
        RunCycle(false, nullptr);
      }
      boot_syncs_ = syncs_;
    }
  }

  void BeginPhase(size_t, const sim::Phase& phase) override { plant_->BeginPhase(phase); }

  sim::TickStatus Tick(sim::TickRow* row) noexcept override {
    if (ended_) return sim::TickStatus::kEnd;
    if (o_.clock == ExternalClock::kSync) {
      const int r = WaitSyncCycle(o_.split.peer_timeout_ms);
      if (ended_) return sim::TickStatus::kEnd;
      if (r < 0) {
        lost_ = true;
        std::snprintf(error_, sizeof error_,
                      "plant: no SYNC on every bus within %d ms after tick %llu: master lost",
                      o_.split.peer_timeout_ms, static_cast<unsigned long long>(row->tick - 1));
        return sim::TickStatus::kEnd;
      }
    } else {
      WallWait();
      if (ended_) return sim::TickStatus::kEnd;
    }
    if (!RunCycle(true, row)) return sim::TickStatus::kFailed;
    return sim::TickStatus::kOk;
  }

  double time_s() const noexcept override { return plant_->time_s(); }
  std::string error() const override { return error_; }
  sim::PlantHalf* plant() noexcept override { return plant_; }

  bool lost() const { return lost_; }
  bool ended() const { return ended_; }
  uint64_t syncs() const { return syncs_; }
  uint64_t boot_syncs() const { return boot_syncs_; }
  uint64_t frames_in() const { return frames_in_; }
  const std::vector<CommandRow>& commands() const { return commands_; }
  time::RtReport& rt() { return rt_; }

 private:
  bool Enabled(int k) const noexcept {
    return bank_->drive(k).state() == cia402::State::kOperationEnabled;
  }
  bool StartConditionHolds() const noexcept {
    switch (o_.start) {
      case PhysicsStart::kImmediate:
        return true;
      case PhysicsStart::kAnyEnabled:
        for (int k = 0; k < 9; ++k)
          if (Enabled(k)) return true;
        return false;
      case PhysicsStart::kAllEnabled:
        for (int k = 0; k < 9; ++k)
          if (!Enabled(k)) return false;
        return true;
    }
    return false;
  }
  std::string StartName() const {
    return o_.start == PhysicsStart::kAllEnabled   ? "all drives in Operation enabled"
           : o_.start == PhysicsStart::kAnyEnabled ? "one drive in Operation enabled"
                                                   : "immediate";
  }
  std::string DriveStates() const {
    std::ostringstream s;
    s << "drive statuswords";
    for (int k = 0; k < 9; ++k) {
      char b[16];
      std::snprintf(b, sizeof b, " %d:0x%04X", bank_->drive(k).node_id(),
                    bank_->drive(k).statusword());
      s << b;
    }
    return s.str();
  }

  // Hands a frame of bus b to that bus's drives. True when it is a SYNC.
  bool Deliver(int b, const canopen::Frame& f) noexcept {
    ++frames_in_;
    for (int k = 0; k < 9; ++k)
      if (drive_bus_[k] == b) bank_->Deliver(k, f, *tx_[k]);
    const uint16_t id = f.cob_id();
    if (id == 0x000 && f.len >= 2 && f.data[1] == 0 && started_ &&
        (f.data[0] == 0x02 || f.data[0] == 0x81 || f.data[0] == 0x82))
      ended_ = true;  // the master stops / resets every node: its clean end of the run
    return id == kSyncCob && !(f.can_id & 0xE0000000u);
  }

  // Drains bus b; sync clock: up to and including its SYNC (the rest waits for the next cycle).
  bool Drain(int b, bool stop_at_sync) noexcept {
    bool any = false;
    canopen::Frame f;
    while (!(stop_at_sync && synced_[static_cast<size_t>(b)]) && buses_->port(b).Receive(&f)) {
      any = true;
      if (Deliver(b, f)) {
        // From the first SYNC on, the drives' time is SYNC time only (no more wall-clock
        // Process before a cycle: a drive that saw a SYNC would time it out on a slow master).
        any_sync_ever_ = true;
        if (sync_first_ns_ == 0) sync_first_ns_ = time::MonotonicNs();
        sync_this_cycle_ = true;
        synced_[static_cast<size_t>(b)] = true;
      }
    }
    if (any) buses_->port(b).Flush();  // SDO answers, boot-up at once
    return any;
  }

  // Sync clock: waits until the SYNC of the cycle arrived on every bus. Before the first SYNC
  // ever, the drives run on the wall clock meanwhile. @return 0, or -1 on timeout (or an end).
  int WaitSyncCycle(int timeout_ms) noexcept {
    const int64_t deadline = time::MonotonicNs() + int64_t{timeout_ms} * 1'000'000;
    int rr = 0;
    for (;;) {
      bool all = true;
      for (int b = 0; b < buses_->size(); ++b) {
        Drain(b, true);
        all &= synced_[static_cast<size_t>(b)];
      }
      if (all) return 0;
      if (ended_) return -1;
      const int64_t now = time::MonotonicNs();
      if (!any_sync_ever_ && !started_) {
        // No SYNC yet: boot-up, heartbeats and SDO timers on the wall clock.
        const int64_t el_us = (now - last_wall_ns_) / 1000;
        if (el_us >= period_us_) {
          bank_->Process(static_cast<uint32_t>(el_us), tx_, &applied_);
          buses_->FlushAll(0);
          last_wall_ns_ = now;
          if (StartConditionHolds()) return -1;  // immediate / enabled over SDO
        }
      }
      if (now > deadline) return -1;
      // Wait on a bus that still lacks its SYNC (short slices: the others may have frames).
      int b = rr++ % buses_->size();
      for (int i = 0; i < buses_->size() && synced_[static_cast<size_t>(b)]; ++i)
        b = (b + 1) % buses_->size();
      buses_->Wait(b, std::min<int64_t>(deadline - now, 300'000));
    }
  }

  // Wall clock: a SYNC is answered at once, as a real drive does: the encoders are sampled (the
  // plant's state after its last step) and the drives that saw it send their SYNC TPDOs.
  void AnswerSyncs() noexcept {
    if (sync_first_ns_ == 0) return;
    Sample();
    buses_->FlushAll(static_cast<int64_t>(std::llround(plant_->time_s() * 1e9)));
    rt_.sync_to_feedback_ns.Add(time::MonotonicNs() - sync_first_ns_);
    sync_first_ns_ = 0;
  }

  // Wall clock: frames as they come until the next deadline.
  void WallWait() noexcept {
    int rr = 0;
    for (;;) {
      for (int b = 0; b < buses_->size(); ++b) Drain(b, false);
      AnswerSyncs();
      const int64_t left = pacer_->deadline_ns() - time::MonotonicNs();
      if (left <= 0) break;
      buses_->Wait(rr++ % buses_->size(), std::min<int64_t>(left, 200'000));
    }
    const int64_t late = pacer_->WaitNext();  // the deadline has passed: returns at once
    const int64_t now = time::MonotonicNs();
    rt_.wake_late_ns.Add(late < 0 ? 0 : late);
    if (last_wake_ns_) rt_.period_ns.Add(now - last_wake_ns_);
    if (late > int64_t{period_us_} * 1000) ++rt_.deadline_misses;
    last_wake_ns_ = now;
    ++rt_.cycles;
    for (int b = 0; b < buses_->size(); ++b) Drain(b, false);
    AnswerSyncs();
  }

  // One drive cycle; with `physics` one plant step and a log row.
  bool RunCycle(bool physics, sim::TickRow* row) noexcept {
    if (sync_this_cycle_) ++syncs_;
    bank_->Process(running_ ? faults_->JitterElapsed(period_us_) : period_us_, tx_, &applied_);
    if (physics) {
      if (commands_.size() < commands_.capacity()) {
        CommandRow c;
        c.tick = row->tick;
        for (int k = 0; k < 9; ++k) {
          c.controlword[k] = static_cast<uint16_t>(canopen::ObjectDictionary::GetInt(*cw_[k]));
          c.mode[k] = static_cast<int8_t>(canopen::ObjectDictionary::GetInt(*mode_[k]));
          c.torque_per_mille[k] =
              static_cast<int16_t>(canopen::ObjectDictionary::GetInt(*torque_[k]));
        }
        commands_.push_back(c);
      }
      started_ = true;
      plant_->ApplyOperator(row->phase_time_s, row);
      if (running_) faults_->ApplyForces(plant_->data(), &row->op_force_N);
      const bool ok = plant_->Step(&applied_, row);
      row->tau_applied_Nm = applied_.torque_Nm;
      row->drive_state_fault_mask = bank_->fault_mask();
      row->sync_seen = sync_this_cycle_;
      if (rec_) rec_->Record(*row, *bank_);
      // The next tick's faults begin before the encoders sample (the in-process order).
      if (running_) faults_->Advance(row->tick + 1, plant_->model());
      if (!ok) {
        std::snprintf(error_, sizeof error_, "plant: the simulation diverged at t = %.6f s",
                      plant_->time_s());
        return false;
      }
      plant_->JointState(&state_);
    }
    // Sync clock: the cycle's TPDOs (sampled after the step). Wall clock: the encoders follow the
    // plant; the TPDOs went out when their SYNC came (AnswerSyncs), so none is due here.
    Sample();
    buses_->FlushAll(static_cast<int64_t>(std::llround(plant_->time_s() * 1e9)));
    sync_this_cycle_ = false;
    sync_first_ns_ = 0;
    std::fill(synced_.begin(), synced_.end(), false);
    return true;
  }

  // The encoders sample state_ (through the encoder faults once the physics runs).
  void Sample() noexcept {
    if (running_) {
      drives::PlantJointState s;
      faults_->FilterSample(state_, &s);
      bank_->Sample(s, tx_);
    } else {
      bank_->Sample(state_, tx_);
    }
  }

  const ExternalPlantOptions& o_;
  sim::PlantHalf* plant_;
  drives::DriveBank* bank_;
  Buses* buses_;
  uint32_t period_us_;
  sim::FaultInjection* faults_;
  PlantFaultRecorder* rec_;
  bool running_ = false;  // the physics runs with faults: they act
  std::array<int, 9> drive_bus_{};
  std::array<canopen::FrameSink*, 9> tx_{};
  std::array<const canopen::OdEntry*, 9> cw_{}, mode_{}, torque_{};
  std::vector<bool> synced_;
  std::vector<CommandRow> commands_;
  drives::PlantJointState state_;
  drives::PlantJointTorque applied_;
  std::unique_ptr<time::Pacer> pacer_;
  time::RtReport rt_;
  int64_t last_wall_ns_ = 0, last_wake_ns_ = 0, sync_first_ns_ = 0;
  uint64_t syncs_ = 0, boot_syncs_ = 0, frames_in_ = 0;
  bool started_ = false, ended_ = false, lost_ = false, sync_this_cycle_ = false,
       any_sync_ever_ = false;
  char error_[160] = "";
};

std::string WriteCommands(const std::string& path, const std::vector<CommandRow>& rows) {
  std::ofstream f(path);
  if (!f) return path + ": cannot be written";
  f << "tick";
  for (int k = 1; k <= 9; ++k)
    f << ",controlword_" << k << ",mode_" << k << ",target_torque_permille_" << k;
  f << "\n";
  for (const CommandRow& r : rows) {
    f << r.tick;
    for (int k = 0; k < 9; ++k)
      f << "," << r.controlword[k] << "," << int{r.mode[k]} << "," << r.torque_per_mille[k];
    f << "\n";
  }
  return f ? "" : path + ": write failed";
}

void WriteSidecars(const std::string& dir, const sim::Scenario& sc, const ExternalPlantOptions& o,
                   const std::map<std::string, double>& M, const ExternalPlantResult& res,
                   const std::string& scene_file) {
  namespace fs = std::filesystem;
  json side = {{"scenario", sc.name},
               {"scenario_file", sc.file},
               {"plant_robot_file", sc.plant_robot_file},
               {"plant_robot_file_fnv1a64", sim::FileHash(sc.plant_robot_file)},
               {"scene_file", scene_file},
               {"rapr_bench_version", RAPR_VERSION_STR},
               {"period_us", sc.period_us},
               {"substeps", sc.substeps},
               {"master", "external"},
               {"clock", ClockName(o.clock)},
               {"pdo_profile", drives::PdoProfileName(o.pdo_profile)},
               {"buses", o.split.buses},
               {"log_file", "plant.csv"},
               {"log_precision", "exact"},
               {"commands_file", "commands.csv"},
               {"columns_units", "in the CSV header names (hil/sim/log_schema.h)"}};
  std::ofstream(fs::path(dir) / "log.json") << side.dump(2) << "\n";
  json mj;
  for (auto& [k, v] : M) mj["metrics"][k] = v;
  mj["scenario"] = sc.name;
  mj["master"] = "external";
  mj["clock"] = ClockName(o.clock);
  mj["syncs"] = res.syncs;
  mj["boot_syncs"] = res.boot_syncs;
  mj["exit_code"] = res.split.exit_code;
  mj["message"] = res.split.message;
  if (res.split.rt.used) mj["realtime"] = time::RtReportJson(res.split.rt, "sync_to_tpdo_us");
  std::ofstream(fs::path(dir) / "metrics.json") << mj.dump(2) << "\n";
  std::ofstream md(fs::path(dir) / "report.md");
  md << "# rapr plant (external master): " << sc.name << "\n\n"
     << sc.description << "\n\n- clock: " << ClockName(o.clock)
     << "\n- PDO profile: " << drives::PdoProfileName(o.pdo_profile) << "\n- " << res.split.ticks
     << " physics ticks of " << sc.period_us << " us, " << res.syncs << " SYNC cycles ("
     << res.boot_syncs << " before the physics started), " << res.frames_in
     << " frames from the master\n- result: " << res.split.message
     << "\n\nThe controller side (estimate, target, tracking error) is the external master's: "
        "only the plant's truth and the drives are measured here.\n\n"
     << "| metric | value |\n|---|---|\n";
  for (const auto& [k, v] : M) md << "| " << k << " | " << v << " |\n";
  if (res.split.rt.used) md << "\n```\n" << res.split.rt.Format() << "```\n";
  md << "\nPer-tick log: `plant.csv` (units in the column names), commands: `commands.csv`, "
        "sidecar `log.json`.\n";
}

}  // namespace

ExternalPlantResult RunExternalPlant(const ExternalPlantOptions& o) {
  ExternalPlantResult res;
  SplitResult& sr = res.split;
  auto fail = [&](int code, const std::string& msg) {
    detail::Fail(&sr, code, msg);
    return res;
  };
  sim::Scenario sc;
  const std::string bad = detail::LoadScenario(o.split.scenario_file, o.split.source_dir, &sc);
  if (!bad.empty()) return fail(kExitBadInput, bad);
  std::error_code ec;
  std::filesystem::create_directories(o.split.out_dir, ec);
  std::string e;
  sim::PlantHalf::Options po;
  po.scene_out_dir = o.split.out_dir;
  po.caller_injects_faults = true;  // the plant-side faults, below
  std::unique_ptr<sim::PlantHalf> plant = sim::PlantHalf::Create(sc, po, &e);
  if (!plant) return fail(kExitBadInput, e);
  for (const std::string& w : plant->warnings())
    std::fprintf(stderr, "plant: warning: %s\n", w.c_str());
  drives::CanopenDriveSystemConfig dc = tick::CanopenConfigFor(plant->robot(), sc.period_us);
  dc.drive.pdo_profile = o.pdo_profile;
  const std::string fe = detail::CheckFaultScenario(sc, o.split);
  if (!fe.empty()) return fail(kExitBadInput, fe);
  for (const sim::FaultSpec& f : sc.faults)
    if (sim::FaultInjection::SideOf(f.kind) == sim::FaultInjection::Side::kController ||
        (f.kind == sim::FaultSpec::Kind::kNan && f.nan_target))
      return fail(kExitBadInput, sc.file + ": key '" + f.key + "': " + f.kind_name +
                                     " is the controller's fault; the external master is not ours");
  if (!sc.faults.empty()) dc.drive.sync_missing_tolerated = 1;  // as in-process
  std::unique_ptr<drives::DriveBank> bank;
  std::unique_ptr<Buses> buses;
  std::unique_ptr<sim::FaultInjection> faults;
  std::unique_ptr<PlantFaultRecorder> rec;
  try {
    bank = std::make_unique<drives::DriveBank>(dc.drive_bank());
    MakePlantFaults(sc, *plant, bank.get(), dc.master.master_node_id, &faults, &rec);
    buses = std::make_unique<Buses>(o.split.buses, o.split.hub, WireFaults(faults.get()));
  } catch (const std::exception& ex) {
    return fail(kExitInternal, ex.what());
  }
  sim::RunLog log;
  e = detail::OpenSideLog(o.split, "plant", sim::LogSides::kPlant,
                          robot::JointNames(plant->robot()), plant->model()->nq, &log, &sr);
  if (!e.empty()) return fail(kExitInternal, e);
  if (!o.split.quiet)
    std::fprintf(stderr,
                 "plant: %s, %d bus(es), clock %s, PDO profile %s, nodes 1..9: waiting for a "
                 "CANopen master (physics starts when %s)\n",
                 sc.name.c_str(), buses->size(), ClockName(o.clock),
                 drives::PdoProfileName(o.pdo_profile),
                 o.start == PhysicsStart::kAllEnabled   ? "all drives are in Operation enabled"
                 : o.start == PhysicsStart::kAnyEnabled ? "a drive is in Operation enabled"
                                                        : "the first cycle runs");
  ExternalPlantDriver driver(o, plant.get(), bank.get(), buses.get(), dc.period_us,
                             sim::Session::TotalTicks(sc), faults.get(), rec.get());
  std::string why;
  if (const int rc = driver.Boot(&why)) {
    log.Close(&e);
    return fail(rc, why);
  }
  res.boot_syncs = driver.boot_syncs();
  if (!o.split.quiet)
    std::fprintf(stderr, "plant: physics starts after %llu SYNC cycles\n",
                 static_cast<unsigned long long>(driver.boot_syncs()));
  PlantMetrics metrics(bank.get());
  sim::Session session(sc, &driver);
  session.AddObserver(&log);
  session.AddObserver(&metrics);
  for (sim::SessionObserver* ob : o.observers) session.AddObserver(ob);
  const sim::SessionResult run = session.Run(sim::SessionOptions{});
  sr.ticks = run.ticks;
  std::string le;
  log.Close(&le);
  res.syncs = driver.syncs();
  res.frames_in = driver.frames_in();
  sr.rt = std::move(driver.rt());
  res.commands_path = (std::filesystem::path(o.split.out_dir) / "commands.csv").string();
  std::string ce = WriteCommands(res.commands_path, driver.commands());
  if (rec && ce.empty())
    ce = rec->Write((std::filesystem::path(o.split.out_dir) / kPlantFaultFile).string());
  if (run.failed) {
    sr.exit_code = kExitFailed;
    sr.message = run.error;
  } else if (!le.empty() || !ce.empty()) {
    sr.exit_code = kExitInternal;
    sr.message = le.empty() ? ce : le;
  } else if (driver.lost()) {
    sr.exit_code = kExitPeerLost;
    sr.peer_lost = true;
    sr.message = driver.error();
  } else {
    sr.message = "plant: " + std::to_string(run.ticks) + " ticks (" +
                 (driver.ended()  ? "the master stopped the nodes"
                  : run.completed ? "scenario complete"
                                  : "stopped") +
                 "), " + std::to_string(res.syncs) + " SYNC cycles, " +
                 std::to_string(res.boot_syncs) + " before the physics started";
  }
  WriteSidecars(o.split.out_dir, sc, o, metrics.Finish(), res, plant->scene_file());
  return res;
}

// ---- replay through the in-process path ----

namespace {

class ReplayDriver final : public sim::TickDriver {
 public:
  ReplayDriver(sim::PlantHalf* plant, drives::CanopenDriveSystem* drives,
               const std::vector<CommandRow>& rows, double belt, double rated_Nm)
      : plant_(plant), drives_(drives), rows_(rows), belt_(belt), rated_(rated_Nm) {}
  void BeginPhase(size_t, const sim::Phase& phase) override { plant_->BeginPhase(phase); }
  sim::TickStatus Tick(sim::TickRow* row) noexcept override {
    const size_t i = static_cast<size_t>(row->tick) - 1;  // rows_[i] is tick i + 1
    if (i >= usable_) return sim::TickStatus::kEnd;
    drives::JointFeedback fb;
    drives_->ReadFeedback(&fb);
    // Our master's RPDO is applied at the next SYNC: write tick i + 2's command now.
    drives::JointCommand cmd;
    if (i + 1 < rows_.size())
      for (int k = 0; k < 9; ++k)
        cmd.torque_Nm[k] = rows_[i + 1].torque_per_mille[k] * 1e-3 * rated_ * belt_;
    drives_->WriteCommand(cmd);
    drives::PlantJointTorque applied;
    drives_->ProcessCycle(period_us_, &applied);
    plant_->ApplyOperator(row->phase_time_s, row);
    const bool ok = plant_->Step(&applied, row);
    row->tau_applied_Nm = applied.torque_Nm;
    row->drive_state_fault_mask = drives_->drive_bank().fault_mask();
    row->sync_seen = true;
    drives::PlantJointState st;
    plant_->JointState(&st);
    drives_->SampleFeedback(st);
    return ok ? sim::TickStatus::kOk : sim::TickStatus::kFailed;
  }
  double time_s() const noexcept override { return plant_->time_s(); }
  sim::PlantHalf* plant() noexcept override { return plant_; }
  size_t usable_ = 0;
  uint32_t period_us_ = 500;

 private:
  sim::PlantHalf* plant_;
  drives::CanopenDriveSystem* drives_;
  const std::vector<CommandRow>& rows_;
  double belt_, rated_;
};

std::string ReadCommands(const std::string& path, std::vector<CommandRow>* rows) {
  std::ifstream f(path);
  if (!f) return path + ": cannot be read";
  std::string line;
  std::getline(f, line);
  if (line.rfind("tick,controlword_1", 0) != 0)
    return path + ":1: not a commands.csv (header 'tick,controlword_1,...' expected)";
  int ln = 1;
  while (std::getline(f, line)) {
    ++ln;
    if (line.empty()) continue;
    std::istringstream s(line);
    CommandRow r;
    char c;
    long long v[28];
    bool ok = true;
    for (int i = 0; i < 28 && ok; ++i) {
      ok = static_cast<bool>(s >> v[i]);
      if (ok && i < 27) ok = static_cast<bool>(s >> c) && c == ',';
    }
    if (!ok) return path + ":" + std::to_string(ln) + ": expected 28 integers";
    r.tick = static_cast<uint64_t>(v[0]);
    for (int k = 0; k < 9; ++k) {
      r.controlword[k] = static_cast<uint16_t>(v[1 + 3 * k]);
      r.mode[k] = static_cast<int8_t>(v[2 + 3 * k]);
      r.torque_per_mille[k] = static_cast<int16_t>(v[3 + 3 * k]);
    }
    rows->push_back(r);
  }
  return "";
}

}  // namespace

std::string RunCommandReplay(const std::string& scenario_file, const std::string& source_dir,
                             const std::string& commands_csv, const std::string& out_dir,
                             drives::PdoProfile profile, uint64_t* ticks) {
  *ticks = 0;
  std::vector<CommandRow> rows;
  if (std::string e = ReadCommands(commands_csv, &rows); !e.empty()) return e;
  if (rows.empty()) return commands_csv + ": no ticks recorded";
  size_t usable = 0;
  for (; usable < rows.size(); ++usable) {
    bool ok = true;
    for (int k = 0; k < 9; ++k)
      ok &= (rows[usable].controlword[k] & 0x008F) == 0x000F && rows[usable].mode[k] == 10;
    if (!ok) break;
  }
  for (int k = 0; k < 9; ++k)
    if (rows[0].torque_per_mille[k] != 0)
      return commands_csv + ":2: the first tick's target torque of drive " + std::to_string(k + 1) +
             " is not 0: our master's boot ends with torque 0, so it cannot replay this run";
  if (usable < 2) return commands_csv + ": fewer than 2 ticks in CST with Enable operation";
  sim::Scenario sc;
  if (std::string e = detail::LoadScenario(scenario_file, source_dir, &sc); !e.empty()) return e;
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  std::string e;
  sim::PlantHalf::Options po;
  po.scene_out_dir = out_dir;
  std::unique_ptr<sim::PlantHalf> plant = sim::PlantHalf::Create(sc, po, &e);
  if (!plant) return e;
  drives::CanopenDriveSystemConfig dc = tick::CanopenConfigFor(plant->robot(), sc.period_us);
  dc.drive.pdo_profile = profile;
  auto drives = std::make_unique<drives::CanopenDriveSystem>(dc);
  if (!drives->booted())
    return std::string("replay: our master did not boot the drives: ") + drives->master().error();
  SplitOptions so;
  so.out_dir = out_dir;
  SplitResult res;
  sim::RunLog log;
  e = detail::OpenSideLog(so, "plant", sim::LogSides::kPlant, robot::JointNames(plant->robot()),
                          plant->model()->nq, &log, &res);
  if (!e.empty()) return e;
  ReplayDriver driver(plant.get(), drives.get(), rows,
                      dc.master_belt_ratio > 0 ? dc.master_belt_ratio : dc.belt_ratio,
                      dc.drive.motor.rated_torque_Nm);
  driver.usable_ = usable;
  driver.period_us_ = dc.period_us;
  sim::Session session(sc, &driver);
  session.AddObserver(&log);
  const sim::SessionResult r = session.Run(sim::SessionOptions{});
  *ticks = r.ticks;
  std::string le;
  log.Close(&le);
  if (r.failed) return "replay: " + r.error;
  return le;
}

}  // namespace rapr::split
