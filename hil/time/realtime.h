// Real-time pacing and figures for `rapr run --realtime`, the split processes and `rapr bench
// realtime`: absolute 2 kHz deadlines (clock_nanosleep CLOCK_MONOTONIC TIMER_ABSTIME), SCHED_FIFO
// and mlockall when permitted, and preallocated sample sets (period jitter, SYNC -> last feedback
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
  std::string notes;  ///< what was not permitted
  uint64_t cycles = 0, deadline_misses = 0;
  SampleSet wake_late_ns;         ///< actual wake-up - deadline
  SampleSet period_ns;            ///< between successive wake-ups
  SampleSet sync_to_feedback_ns;  ///< SYNC sent -> last TPDO received (controller)
  std::string latency_name = "SYNC -> last feedback";  ///< what sync_to_feedback_ns measures
  std::string Format() const;
};

/// Tries SCHED_FIFO (priority `prio`) and mlockall(MCL_CURRENT | MCL_FUTURE); records what worked
/// and a note naming what did not (e.g. "SCHED_FIFO not permitted (EPERM)").
void EnterRealtime(RtReport* report, int prio = 80);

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
