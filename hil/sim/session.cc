#include "hil/sim/session.h"

#include <chrono>
#include <cmath>

namespace rapr::sim {

Session::Session(const Scenario& sc, TickDriver* driver) : sc_(sc), driver_(driver) {}

void Session::AddObserver(SessionObserver* o, int every_n) {
  observers_.push_back({o, static_cast<uint64_t>(every_n < 1 ? 1 : every_n)});
}

uint64_t Session::phase_ticks(size_t pi) const noexcept {
  return static_cast<uint64_t>(std::llround(sc_.phases[pi].duration_s / (sc_.period_us * 1e-6)));
}

uint64_t Session::TotalTicks(const Scenario& sc) noexcept {
  return static_cast<uint64_t>(std::llround(sc.duration_s() / (sc.period_us * 1e-6)));
}

SessionResult Session::Run(const SessionOptions& opt) {
  SessionResult res;
  const int64_t period_ns = int64_t{sc_.period_us} * 1000;
  std::unique_ptr<rt::Pacer> pacer;
  int64_t wake_ns = 0;
  if (opt.realtime) {
    rt::RtReport& R = res.realtime;
    const uint64_t total = total_ticks();
    R.latency_name = opt.realtime_latency_name;
    R.wake_late_ns.Reserve(total);
    R.period_ns.Reserve(total);
    R.sync_to_feedback_ns.Reserve(total);
    rt::EnterRealtime(&R);
    pacer = std::make_unique<rt::Pacer>(period_ns);
  }
  for (auto& e : observers_) e.observer->OnStart(*this);
  const auto wall_t0 = std::chrono::steady_clock::now();
  bool stop = false;
  tick_ = 0;
  TickRow row;
  for (size_t pi = 0; pi < sc_.phases.size() && !stop; ++pi) {
    phase_ = pi;
    driver_->BeginPhase(pi, sc_.phases[pi]);
    for (auto& e : observers_) e.observer->OnPhaseBegin(*this, pi);
    const uint64_t n = phase_ticks(pi);
    const double t0 = driver_->time_s();
    TickRow last;
    for (uint64_t k = 0; k < n; ++k) {
      if (opt.stop && opt.stop->load()) {
        stop = res.interrupted = true;
        break;
      }
      int64_t late_ns = 0;
      if (pacer) {
        late_ns = pacer->WaitNext();
        const int64_t now = rt::MonotonicNs();
        res.realtime.wake_late_ns.Add(late_ns);
        if (wake_ns) res.realtime.period_ns.Add(now - wake_ns);
        wake_ns = now;
      }
      row = TickRow{};
      row.tick = tick_ + 1;
      row.phase = static_cast<uint32_t>(pi);
      row.phase_time_s = driver_->time_s() - t0;
      const TickStatus st = driver_->Tick(&row);
      if (pacer) {
        rt::RtReport& R = res.realtime;
        const int64_t done = rt::MonotonicNs();
        R.sync_to_feedback_ns.Add(done - wake_ns);
        ++R.cycles;
        // The tick's work must end within one period of its deadline (a late wake-up counts).
        if (done - wake_ns + late_ns > period_ns) ++R.deadline_misses;
      }
      if (st != TickStatus::kOk) {
        // No valid row (a diverged step, an ended run): not observed.
        (st == TickStatus::kFailed ? res.failed : res.stopped) = stop = true;
        res.error = driver_->error();
        break;
      }
      ++tick_;
      for (auto& e : observers_)
        if (e.every == 1 || tick_ % e.every == 1 % e.every) e.observer->OnTick(*this, row);
      last = row;
    }
    driver_->EndPhase(pi);
    for (auto& e : observers_) e.observer->OnPhaseEnd(*this, pi, last);
  }
  res.ticks = tick_;
  res.completed = !stop;
  res.sim_time_s = driver_->time_s();
  res.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_t0).count();
  for (auto& e : observers_) e.observer->OnEnd(*this, res);
  return res;
}

}  // namespace rapr::sim
