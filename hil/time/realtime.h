// Real-time pacing and figures for `rapr run --realtime`, the split processes and `rapr bench
// realtime`: absolute 2 kHz deadlines (clock_nanosleep CLOCK_MONOTONIC TIMER_ABSTIME), SCHED_FIFO
// and mlockall when permitted, a CPU wake-up latency request of 0 us (/dev/cpu_dma_latency, as
// cyclictest makes by default), and preallocated sample sets (period jitter, SYNC -> last feedback
// latency) with percentiles and a text histogram.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace rapr::time {

/// Samples in ns; capacity fixed at construction (Add never allocates, drops when full).
class SampleSet {
 public:
  explicit SampleSet(size_t capacity = 0) { v_.reserve(capacity); }
  void Reserve(size_t capacity) { v_.reserve(capacity); }
  void Add(int64_t ns) noexcept {
    if (v_.size() < v_.capacity()) v_.push_back(ns);
  }
  size_t size() const noexcept { return v_.size(); }
  /// p in [0, 1]; sorts a copy (not for the cycle path). 0 when empty.
  int64_t Percentile(double p) const;
  int64_t Max() const;
  /// "p50 12.3 us  p99 45.6 us  max 78.9 us (n = 4000)" and a log2-bucket histogram.
  std::string Summary(const char* name) const;
  std::string Histogram() const;

 private:
  std::vector<int64_t> v_;
};

struct RtReport {
  bool used = false;
  bool sched_fifo = false, mlocked = false;
  /// This process holds a PM QoS CPU latency request of 0 us (/dev/cpu_dma_latency): idle CPUs
  /// poll instead of halting (cpuidle's POLL state), so a wake-up does not wait for a halted CPU.
  bool cpu_latency_qos = false;
  std::string notes;  ///< what was not permitted
  uint64_t cycles = 0, deadline_misses = 0;
  SampleSet wake_late_ns;         ///< actual wake-up - deadline
  SampleSet period_ns;            ///< between successive wake-ups
  SampleSet sync_to_feedback_ns;  ///< SYNC sent -> last TPDO received (controller)
  std::string latency_name = "SYNC -> last feedback";  ///< what sync_to_feedback_ns measures
  /// deadline_misses / cycles in percent; 0 when no cycle ran.
  double miss_percent() const noexcept {
    return cycles ? 100.0 * static_cast<double>(deadline_misses) / static_cast<double>(cycles)
                  : 0.0;
  }
  std::string Format() const;
};

/// Tries SCHED_FIFO (priority `prio`), mlockall(MCL_CURRENT | MCL_FUTURE) and RequestCpuLatency;
/// records what worked and a note naming what did not (e.g. "SCHED_FIFO not permitted (EPERM)").
void EnterRealtime(RtReport* report, int prio = 80);

/// The CPU latency request of EnterRealtime: SetCpuLatencyQos(true), or (false) when the
/// environment sets RAPR_CPU_LATENCY_QOS=0 (the opt-out); sets report->cpu_latency_qos and, when
/// the request could not be made, a note with the reason.
void RequestCpuLatency(RtReport* report);

/// Holds (true) or drops (false) this process's PM QoS CPU latency request of 0 us: the file
/// /dev/cpu_dma_latency open with the 32-bit value 0 written to it (Linux
/// Documentation/power/pm_qos_interface.rst). The request is system-wide (every CPU) and lasts
/// while the file is open: until SetCpuLatencyQos(false) or the process exits. On a virtual
/// machine whose idle CPUs halt into the hypervisor (cpuidle haltpoll with guest_halt_poll_ns = 0,
/// as here) a wake-up of a halted vCPU costs ~100 us; with the request the idle loop polls. The
/// price: idle CPUs stay busy (power, and a host's CPU time), as on any real-time system.
/// @param why receives the reason when the request cannot be made (e.g. "EACCES").
/// @return whether the request is held after the call.
bool SetCpuLatencyQos(bool on, std::string* why = nullptr);

/// For a process that starts real-time runs afterwards (its own, and children it forks, which
/// inherit the environment) and compares them without and with the request (`rapr bench
/// realtime`): on unsets RAPR_CPU_LATENCY_QOS (the runs' RequestCpuLatency makes the request);
/// off sets it to 0 and drops this process's own request (the request is system-wide).
void SetCpuLatencyQosOfRuns(bool on);

/// Absolute-deadline pacing on CLOCK_MONOTONIC.
class Pacer {
 public:
  explicit Pacer(int64_t period_ns);
  /// Sleeps until the next deadline (clock_nanosleep TIMER_ABSTIME); returns the lateness, ns.
  int64_t WaitNext() noexcept;
  int64_t deadline_ns() const noexcept { return next_ns_; }
  int64_t period_ns() const noexcept { return period_ns_; }

 private:
  int64_t period_ns_, next_ns_;
};

int64_t MonotonicNs() noexcept;

}  // namespace rapr::time
