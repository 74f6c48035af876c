// `rapr plant`: the plant's half of the session loop (hil/sim/session.h) over the buses: MuJoCo
// (PlantHalf: the scenario's scene and operator) and the nine emulated SGD7S drives (DriveBank).
#include <signal.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "drives/drive_bank.h"
#include "hil/sim/faults.h"
#include "hil/sim/plant_half.h"
#include "hil/sim/run_log.h"
#include "hil/sim/session.h"
#include "hil/split/lockstep_bus.h"
#include "hil/split/split_common.h"
#include "hil/split/split_faults.h"
#include "hil/split/split_run.h"
#include "plugin/tick/controller_side.h"
#include "plugin/tick/drive_config.h"

namespace rapr::split {

namespace {

constexpr size_t kMaxFramesPerBus = 512;

// One plant tick over the buses (lockstep: the controller's cycle marker starts it; real time:
// its SYNC).
class PlantDriver final : public sim::TickDriver {
 public:
  /// `faults` / `recorder`: the scenario's plant-side faults and their metrics (null: none).
  PlantDriver(const SplitOptions& opt, sim::PlantHalf* plant, drives::DriveBank* bank,
              LockstepBus* bus, uint32_t period_us, sim::FaultInjection* faults,
              PlantFaultRecorder* recorder)
      : opt_(opt),
        plant_(plant),
        bank_(bank),
        bus_(bus),
        period_us_(period_us),
        faults_(faults),
        rec_(recorder) {
    inbox_.resize(static_cast<size_t>(bus->num_buses()));
    for (auto& v : inbox_) v.reserve(kMaxFramesPerBus);
    for (int k = 0; k < 9; ++k) {
      drive_bus_[k] = bus->BusOf(bank->config().node_ids[k]);
      tx_[k] = &bus->port(drive_bus_[k]);
    }
    timeout_ns_ = opt.realtime ? int64_t{opt.loss_cycles} * period_us * 1000
                               : int64_t{opt.peer_timeout_ms} * 1'000'000;
  }

  auto OnFrame() {
    return [this](int b, const canopen::Frame& f) {
      auto& v = inbox_[static_cast<size_t>(b)];
      if (v.size() < v.capacity()) v.push_back(f);
      if (f.cob_id() == 0x080) sync_seen_ = true;
    };
  }

  // Boot: the drives answer the master over the bus, physics frozen (they sample a zero joint
  // state, as CanopenDriveSystem::Reset). @return 0 or an exit code with *why.
  int Boot(std::string* why) {
    bank_->PowerOn();
    for (cycle_ = 1;; ++cycle_) {
      uint8_t flags = 0;
      WaitResult w = bus_->WaitCycle(cycle_, int64_t{opt_.peer_timeout_ms} * 1'000'000 * 10, &flags,
                                     OnFrame());
      if (w != WaitResult::kOk || (flags & (kMarkerAbort | kMarkerEnd))) {
        *why = "plant: the controller " +
               std::string(w == WaitResult::kOk ? "aborted" : "vanished") +
               " during the boot (cycle " + std::to_string(cycle_) + ")";
        return w == WaitResult::kOk ? kExitFailed : kExitPeerLost;
      }
      Deliver();
      bank_->Process(period_us_, tx_, &applied_);
      if (flags & kMarkerBootDone) {
        plant_->JointState(&state_);
        // The in-process tick 1 begins with its faults, then the encoders' sample.
        if (faults_) faults_->Advance(1, plant_->model());
        running_ = true;
        SampleAndSend();
        return 0;
      }
      SampleAndSend();
    }
  }

  void BeginPhase(size_t, const sim::Phase& phase) override { plant_->BeginPhase(phase); }

  sim::TickStatus Tick(sim::TickRow* row) noexcept override {
    if (loss_.Exhausted(opt_.loss_cycles)) return sim::TickStatus::kEnd;
    if (!loss_.lost) {
      if (static_cast<int64_t>(row->tick) == opt_.die_at_tick) ::raise(SIGKILL);
      uint8_t flags = 0;
      sync_seen_ = false;
      ++cycle_;
      // The first tick's SYNC follows the controller's start of pacing: the lockstep timeout.
      const int64_t timeout =
          row->tick == 1 ? int64_t{opt_.peer_timeout_ms} * 1'000'000 : timeout_ns_;
      const WaitResult w = bus_->WaitCycle(cycle_, timeout, &flags, OnFrame());
      if (w == WaitResult::kOk && (flags & kMarkerEnd)) {
        ended_ = true;
        return sim::TickStatus::kEnd;
      }
      if (w != WaitResult::kOk || (flags & kMarkerAbort)) {
        loss_.Declare(static_cast<int64_t>(row->tick) - 1,
                      w == WaitResult::kTimeout    ? "no SYNC/marker within the timeout"
                      : w == WaitResult::kSequence ? "cycle sequence broken"
                                                   : "controller aborted");
        if (!opt_.quiet)
          std::fprintf(stderr,
                       "plant: controller lost after tick %lld (%s): drives run on without SYNC\n",
                       static_cast<long long>(loss_.detected_tick), loss_.why);
      }
      Deliver();
    }
    bank_->Process(faults_ ? faults_->JitterElapsed(period_us_) : period_us_, tx_, &applied_);
    if (bank_->fault_mask() == 0x1FF) loss_.MarkSafe();
    plant_->ApplyOperator(row->phase_time_s, row);
    if (faults_) faults_->ApplyForces(plant_->data(), &row->op_force_N);
    const bool ok = plant_->Step(&applied_, row);
    row->tau_applied_Nm = applied_.torque_Nm;
    row->drive_state_fault_mask = bank_->fault_mask();
    row->sync_seen = sync_seen_;
    if (rec_) rec_->Record(*row, *bank_);
    // The next tick's faults begin before the encoders sample (the in-process tick's order).
    if (faults_) faults_->Advance(row->tick + 1, plant_->model());
    plant_->JointState(&state_);
    if (!ok) {
      bus_->SendMarkers(cycle_, kMarkerAbort, 0);
      std::snprintf(error_, sizeof error_, "plant: the simulation diverged at t = %.6f s",
                    plant_->time_s());
      return sim::TickStatus::kFailed;
    }
    if (!loss_.lost) {
      SampleAndSend();
    } else {
      // Without SYNC no TPDO is due; EMCYs from Process go out.
      for (int b = 0; b < bus_->num_buses(); ++b) bus_->port(b).Flush();
    }
    return sim::TickStatus::kOk;
  }

  double time_s() const noexcept override { return plant_->time_s(); }
  std::string error() const override { return error_; }
  sim::PlantHalf* plant() noexcept override { return plant_; }

  const detail::PeerLoss& loss() const { return loss_; }
  bool ended() const { return ended_; }
  uint32_t cycle() const { return cycle_; }
  const drives::PlantJointTorque& applied() const { return applied_; }

 private:
  // A bus's frames go to each of its drives in turn (as MemoryBus does).
  void Deliver() noexcept {
    for (int k = 0; k < 9; ++k)
      for (const canopen::Frame& f : inbox_[static_cast<size_t>(drive_bus_[k])])
        bank_->Deliver(k, f, *tx_[k]);
    for (auto& v : inbox_) v.clear();
  }
  void SampleAndSend() noexcept {
    if (faults_ && running_) {
      drives::PlantJointState s;
      faults_->FilterSample(state_, &s);
      bank_->Sample(s, tx_);
    } else {
      bank_->Sample(state_, tx_);
    }
    bus_->SendMarkers(cycle_, 0, static_cast<int64_t>(std::llround(plant_->time_s() * 1e9)));
  }

  const SplitOptions& opt_;
  sim::PlantHalf* plant_;
  drives::DriveBank* bank_;
  LockstepBus* bus_;
  uint32_t period_us_;
  sim::FaultInjection* faults_;
  PlantFaultRecorder* rec_;
  bool running_ = false;  // booted: the encoder faults apply
  std::vector<std::vector<canopen::Frame>> inbox_;
  std::array<int, 9> drive_bus_{};
  std::array<canopen::FrameSink*, 9> tx_{};
  drives::PlantJointState state_;  // zero during boot (CanopenDriveSystem::Reset)
  drives::PlantJointTorque applied_;
  int64_t timeout_ns_ = 0;
  uint32_t cycle_ = 0;
  bool sync_seen_ = false, ended_ = false;
  detail::PeerLoss loss_;
  char error_[128] = "";
};

}  // namespace

SplitResult RunPlant(const SplitOptions& opt) {
  SplitResult res;
  auto fail = [&](int code, const std::string& msg) { return detail::Fail(&res, code, msg); };
  sim::Scenario sc;
  const std::string bad = detail::LoadScenario(opt.scenario_file, opt.source_dir, &sc);
  if (!bad.empty()) return fail(kExitBadInput, bad);
  std::string e;
  sim::PlantHalf::Options po;
  po.scene_out_dir = opt.out_dir;
  po.caller_injects_faults = true;  // below
  std::unique_ptr<sim::PlantHalf> plant = sim::PlantHalf::Create(sc, po, &e);
  if (!plant) return fail(kExitBadInput, e);
  for (const std::string& w : plant->warnings())
    std::fprintf(stderr, "plant: warning: %s\n", w.c_str());
  drives::CanopenDriveSystemConfig dc = tick::CanopenConfigFor(plant->robot(), sc.period_us);
  const std::string fe = detail::CheckFaultScenario(sc, opt);
  if (!fe.empty()) return fail(kExitBadInput, fe);
  // With faults, the drives ride through one lost SYNC as in-process (hil/sim/plant_half.cc);
  // without, the vanished-peer window of 1.5 periods (split_run.h).
  if (!sc.faults.empty()) dc.drive.sync_missing_tolerated = 1;
  std::unique_ptr<drives::DriveBank> bank;
  std::unique_ptr<LockstepBus> bus;
  std::unique_ptr<sim::FaultInjection> faults;
  std::unique_ptr<PlantFaultRecorder> rec;
  // Real time (SCHED_FIFO, mlockall) before the buses open: the transports' threads (Cyclone's
  // receive threads) inherit SCHED_FIFO.
  time::RtReport rt;
  if (opt.realtime) {
    time::EnterRealtime(&rt);
    if (!rt.notes.empty() && !opt.quiet) std::fprintf(stderr, "plant: %s\n", rt.notes.c_str());
  }
  try {
    bank = std::make_unique<drives::DriveBank>(dc.drive_bank());
    MakePlantFaults(sc, *plant, bank.get(), dc.master.master_node_id, &faults, &rec);
    bus = std::make_unique<LockstepBus>(opt.buses, Role::kPlant, opt.hub, WireFaults(faults.get()));
  } catch (const std::exception& ex) {
    return fail(kExitInternal, ex.what());
  }
  sim::RunLog log;
  e = detail::OpenSideLog(opt, "plant", sim::LogSides::kPlant, robot::JointNames(plant->robot()),
                          plant->model()->nq, &log, &res);
  if (!e.empty()) return fail(kExitInternal, e);

  if (!opt.quiet)
    std::fprintf(stderr, "plant: %s, %d bus(es), waiting for a master...\n", sc.name.c_str(),
                 bus->num_buses());
  if (const std::string m = detail::MeetPeer(opt, bus.get(), "plant", "controller"); !m.empty())
    return fail(kExitInternal, m);
  PlantDriver driver(opt, plant.get(), bank.get(), bus.get(), dc.period_us, faults.get(),
                     rec.get());
  std::string why;
  if (const int rc = driver.Boot(&why)) return fail(rc, why);
  res.boot_cycles = driver.cycle();
  if (!opt.quiet) std::fprintf(stderr, "plant: booted in %u cycles, stepping\n", driver.cycle());

  std::string le;
  const sim::SessionResult sr =
      detail::RunSide(sc, &driver, &log, driver.loss(), &res, &le, opt.plant_observers);
  if (rec) {
    const std::string we =
        rec->Write((std::filesystem::path(opt.out_dir) / kPlantFaultFile).string());
    if (!we.empty() && le.empty()) le = we;
  }
  if (sr.failed) return fail(kExitFailed, sr.error);
  if (!le.empty()) return fail(kExitInternal, le);
  const detail::PeerLoss& loss = driver.loss();
  if (loss.lost) {
    char buf[640];
    std::snprintf(
        buf, sizeof buf,
        "plant: controller lost after tick %lld (%s); safe stop: drives in fault mask 0x%03X, "
        "EMCY 0x%04X (node 1), applied torque %.3g N·m; all drives in fault %d cycle(s) after the "
        "loss (%d logged)",
        static_cast<long long>(loss.detected_tick), loss.why, bank->fault_mask(),
        bank->drive(0).error_code(), driver.applied().torque_Nm[0], loss.safe_stop_cycles,
        std::min(loss.cycles, opt.loss_cycles));
    res.message = buf;
    res.exit_code = kExitPeerLost;
    return res;
  }
  if (!driver.ended()) {
    // The scenario is over here too: wait for the controller's end marker.
    uint8_t flags = 0;
    bus->WaitCycle(driver.cycle() + 1, int64_t{opt.peer_timeout_ms} * 1'000'000, &flags,
                   [](int, const canopen::Frame&) {});
  }
  res.message = "plant: " + std::to_string(res.ticks) + " ticks, boot " +
                std::to_string(res.boot_cycles) + " cycles";
  return res;
}

}  // namespace rapr::split
