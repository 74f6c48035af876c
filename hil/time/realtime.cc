#include "hil/time/realtime.h"

#include <errno.h>
#include <fcntl.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace rapr::time {

int64_t MonotonicNs() noexcept {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

int64_t SampleSet::Percentile(double p) const {
  if (v_.empty()) return 0;
  std::vector<int64_t> s(v_);
  std::sort(s.begin(), s.end());
  size_t i = static_cast<size_t>(p * static_cast<double>(s.size() - 1) + 0.5);
  return s[std::min(i, s.size() - 1)];
}

int64_t SampleSet::Max() const { return v_.empty() ? 0 : *std::max_element(v_.begin(), v_.end()); }

std::string SampleSet::Summary(const char* name) const {
  char b[256];
  std::snprintf(b, sizeof b, "%-28s p50 %9.1f us   p99 %9.1f us   max %9.1f us   (n = %zu)", name,
                Percentile(0.5) * 1e-3, Percentile(0.99) * 1e-3, Max() * 1e-3, v_.size());
  return b;
}

std::string SampleSet::Histogram() const {
  // Buckets: < 1 us, then powers of two up to >= 8.192 ms.
  constexpr int kB = 15;
  size_t n[kB] = {};
  for (int64_t x : v_) {
    int k = 0;
    int64_t lim = 1000;
    while (k < kB - 1 && x >= lim) {
      lim *= 2;
      ++k;
    }
    ++n[k];
  }
  size_t top = 1;
  for (size_t c : n) top = std::max(top, c);
  std::string out;
  int64_t lo = 0, hi = 1000;
  for (int k = 0; k < kB; ++k) {
    if (n[k]) {
      char b[160];
      int bar = static_cast<int>(50.0 * static_cast<double>(n[k]) / static_cast<double>(top) + 0.5);
      if (k < kB - 1)
        std::snprintf(b, sizeof b, "  %8.1f .. %8.1f us %7zu |%.*s\n", lo * 1e-3, hi * 1e-3, n[k],
                      bar, "##################################################");
      else
        std::snprintf(b, sizeof b, "  %8.1f us and more   %7zu |%.*s\n", lo * 1e-3, n[k], bar,
                      "##################################################");
      out += b;
    }
    lo = hi;
    hi *= 2;
  }
  return out;
}

std::string RtReport::Format() const {
  std::string s;
  char b[256];
  std::snprintf(b, sizeof b,
                "real time: 2 kHz absolute deadlines (clock_nanosleep CLOCK_MONOTONIC "
                "TIMER_ABSTIME), SCHED_FIFO %s, mlockall %s\n",
                sched_fifo ? "on" : "off", mlocked ? "on" : "off");
  s += b;
  s += std::string("cpu latency request 0 us (/dev/cpu_dma_latency): ") +
       (cpu_latency_qos ? "on" : "off") + "\n";
  if (!notes.empty()) s += "note: " + notes + "\n";
  s += "note: figures from this shared 2-core machine (other jobs run alongside), not a real-time "
       "kernel\n";
  std::snprintf(
      b, sizeof b, "cycles %llu, deadline misses %llu (%.3f %%)\n",
      static_cast<unsigned long long>(cycles), static_cast<unsigned long long>(deadline_misses),
      miss_percent());
  s += b;
  const SampleSet* sets[] = {&wake_late_ns, &period_ns, &sync_to_feedback_ns};
  const char* names[] = {"wake-up lateness", "period", latency_name.c_str()};
  for (int i = 0; i < 3; ++i) {
    if (!sets[i]->size()) continue;
    s += sets[i]->Summary(names[i]) + "\n" + sets[i]->Histogram();
  }
  return s;
}

void EnterRealtime(RtReport* r, int prio) {
  r->used = true;
  sched_param sp{};
  sp.sched_priority = prio;
  if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0) {
    r->sched_fifo = true;
  } else {
    r->notes += std::string("SCHED_FIFO not permitted (") + std::strerror(errno) +
                "), running SCHED_OTHER; ";
  }
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    r->mlocked = true;
  } else {
    r->notes += std::string("mlockall failed (") + std::strerror(errno) + "); ";
  }
  RequestCpuLatency(r);
}

void RequestCpuLatency(RtReport* r) {
  const char* qos = std::getenv("RAPR_CPU_LATENCY_QOS");
  if (qos && std::strcmp(qos, "0") == 0) {
    SetCpuLatencyQos(false);
    r->cpu_latency_qos = false;
    return;
  }
  std::string why;
  r->cpu_latency_qos = SetCpuLatencyQos(true, &why);
  if (!r->cpu_latency_qos) r->notes += "cpu latency request not made (" + why + "); ";
}

void SetCpuLatencyQosOfRuns(bool on) {
  if (on) {
    unsetenv("RAPR_CPU_LATENCY_QOS");
  } else {
    setenv("RAPR_CPU_LATENCY_QOS", "0", 1);
    SetCpuLatencyQos(false);
  }
}

namespace {
int g_cpu_latency_fd = -1;  // /dev/cpu_dma_latency while this process holds the request
}  // namespace

bool SetCpuLatencyQos(bool on, std::string* why) {
  if (!on) {
    if (g_cpu_latency_fd >= 0) ::close(g_cpu_latency_fd);
    g_cpu_latency_fd = -1;
    return false;
  }
  if (g_cpu_latency_fd >= 0) return true;
  const int fd = ::open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
  if (fd < 0) {
    if (why) *why = std::string("/dev/cpu_dma_latency: ") + std::strerror(errno);
    return false;
  }
  const int32_t zero_us = 0;
  if (::write(fd, &zero_us, sizeof zero_us) != static_cast<ssize_t>(sizeof zero_us)) {
    if (why) *why = std::string("/dev/cpu_dma_latency: write: ") + std::strerror(errno);
    ::close(fd);
    return false;
  }
  g_cpu_latency_fd = fd;
  return true;
}

Pacer::Pacer(int64_t period_ns) : period_ns_(period_ns), next_ns_(MonotonicNs() + period_ns) {}

int64_t Pacer::WaitNext() noexcept {
  timespec ts{static_cast<time_t>(next_ns_ / 1'000'000'000),
              static_cast<long>(next_ns_ % 1'000'000'000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
  const int64_t late = MonotonicNs() - next_ns_;
  next_ns_ += period_ns_;
  // After a long stall, skip missed deadlines instead of bursting to catch up.
  while (next_ns_ < MonotonicNs()) next_ns_ += period_ns_;
  return late;
}

}  // namespace rapr::time
