// hil/time/realtime.h: the CPU latency request (/dev/cpu_dma_latency) that --realtime makes, and
// its opt-out. Behaviour only: no wall-clock threshold.
#include <fcntl.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <string>

#include <catch2/catch.hpp>

#include "hil/time/realtime.h"

namespace rapr::time {
namespace {

// The system's current CPU latency target (reading the file gives the aggregate of all requests),
// or -1 when the file cannot be read.
int32_t CurrentTargetUs() {
  const int fd = ::open("/dev/cpu_dma_latency", O_RDONLY | O_CLOEXEC);
  if (fd < 0) return -1;
  int32_t v = -1;
  if (::read(fd, &v, sizeof v) != static_cast<ssize_t>(sizeof v)) v = -1;
  ::close(fd);
  return v;
}

bool DeviceWritable() { return ::access("/dev/cpu_dma_latency", W_OK) == 0; }

TEST_CASE("the CPU latency request is held, reported and dropped", "[realtime]") {
  std::string why;
  const bool held = SetCpuLatencyQos(true, &why);
  if (!DeviceWritable()) {
    // Not permitted here (not root, or no PM QoS): refused with the file named, never faked.
    CHECK_FALSE(held);
    CHECK(why.find("/dev/cpu_dma_latency") != std::string::npos);
    return;
  }
  REQUIRE(held);
  CHECK(why.empty());
  CHECK(CurrentTargetUs() == 0);       // the request is in force, system-wide
  CHECK(SetCpuLatencyQos(true));       // idempotent: one request per process
  CHECK_FALSE(SetCpuLatencyQos(false));
  CHECK_FALSE(SetCpuLatencyQos(false));  // dropping twice is harmless
}

// EnterRealtime = SCHED_FIFO + mlockall (not for a test process) + RequestCpuLatency.
TEST_CASE("the request is made unless RAPR_CPU_LATENCY_QOS=0", "[realtime]") {
  const char* before = std::getenv("RAPR_CPU_LATENCY_QOS");
  const std::string saved = before ? before : "";
  unsetenv("RAPR_CPU_LATENCY_QOS");
  RtReport on;
  RequestCpuLatency(&on);
  CHECK(on.cpu_latency_qos == DeviceWritable());
  if (!on.cpu_latency_qos) CHECK(on.notes.find("cpu latency request not made") != std::string::npos);
  CHECK(on.Format().find(std::string("cpu latency request 0 us (/dev/cpu_dma_latency): ") +
                         (on.cpu_latency_qos ? "on" : "off")) != std::string::npos);

  setenv("RAPR_CPU_LATENCY_QOS", "0", 1);
  RtReport off;
  RequestCpuLatency(&off);
  CHECK_FALSE(off.cpu_latency_qos);
  CHECK(off.Format().find("(/dev/cpu_dma_latency): off") != std::string::npos);
  CHECK(off.notes.find("cpu latency") == std::string::npos);  // opted out: not a failure
  if (before)
    setenv("RAPR_CPU_LATENCY_QOS", saved.c_str(), 1);
  else
    unsetenv("RAPR_CPU_LATENCY_QOS");
  SetCpuLatencyQos(false);
}

}  // namespace
}  // namespace rapr::time
