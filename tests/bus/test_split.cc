// Controller and drives as two processes: this binary re-executes itself ("[.split-drives]") as the
// drives side on three buses (3 drives each), and the test drives 2000 lockstep cycles against it,
// checking every reply. Over SocketCAN (vcan0..vcan2, in the QEMU guest) and over Cyclone DDS.
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "hil/bus/socketcan_transport.h"
#include "hil/bus/transport_port.h"
#include "transport_checks.h"
#ifdef RAPR_BUS_HAVE_DDS
#include "hil/bus/dds_transport.h"
#endif

extern char** environ;

using namespace rapr::bus;

namespace {

constexpr int kBuses = 3;
constexpr int kDrivesPerBus = 3;
constexpr uint16_t kStop = 0x7FF;

int64_t NowNs() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

// What drive `node` answers to cycle `c`: a 12-byte TPDO1 derived from the RPDO it got.
void Reply(const rapr::canopen::Frame& rpdo, rapr::canopen::Frame* tpdo) {
  const uint8_t node = static_cast<uint8_t>(rpdo.cob_id() - 0x200);
  *tpdo = rapr::canopen::Frame{};
  tpdo->can_id = 0x180u + node;
  tpdo->len = 12;
  tpdo->flags = rapr::canopen::kFlagFd | rapr::canopen::kFlagBrs;
  for (int i = 0; i < 12; ++i)
    tpdo->data[i] = static_cast<uint8_t>(rpdo.data[i % 16] ^ (0x5A + node));
}

std::vector<std::unique_ptr<Transport>> MakeBuses(const std::string& kind,
                                                  const std::string& partition, bool master) {
  std::vector<std::unique_ptr<Transport>> t;
  for (int b = 0; b < kBuses; ++b) {
    ReceiveConfig rx;
    if (master) rx = ReceiveConfig{MasterFilters(), kCanErrMask};
    if (kind == "socketcan") {
      t.push_back(std::make_unique<SocketCanTransport>("vcan" + std::to_string(b), rx));
#ifdef RAPR_BUS_HAVE_DDS
    } else if (kind == "dds") {
      DdsOptions o;
      o.partition = partition;
      t.push_back(std::make_unique<DdsTransport>("leg" + std::to_string(b),
                                                 master ? "master" : "drives", rx, o));
#endif
    } else {
      throw BusError("split test: unknown transport kind '" + kind + "'");
    }
    t.back()->Open();
  }
  return t;
}

bool WaitPeers(std::vector<std::unique_ptr<Transport>>& t) {
#ifdef RAPR_BUS_HAVE_DDS
  for (auto& x : t) {
    if (auto* d = dynamic_cast<DdsTransport*>(x.get())) {
      if (!d->WaitForPeers(1, 20000)) return false;
    }
  }
#endif
  return true;
}

}  // namespace

TEST_CASE("split: the drives-side process (run by the split tests)", "[.split-drives][guest]") {
  const char* kind = std::getenv("RAPR_SPLIT_KIND");
  const char* part = std::getenv("RAPR_SPLIT_PARTITION");
  REQUIRE(kind != nullptr);
  auto buses = MakeBuses(kind, part ? part : "rapr", false);
  REQUIRE(WaitPeers(buses));
  std::printf("SPLIT_DRIVES_READY\n");
  std::fflush(stdout);
  // Tell the parent the sockets are open (no discovery on CAN: it waits for this file).
  if (const char* ready = std::getenv("RAPR_SPLIT_READY_FILE")) std::fclose(std::fopen(ready, "w"));
  std::vector<std::unique_ptr<TransportPort>> ports;
  for (auto& b : buses) ports.push_back(std::make_unique<TransportPort>(*b));
  int stopped = 0;
  uint64_t replies = 0;
  int rpdos[kBuses] = {};
  const int64_t deadline = NowNs() + 120'000'000'000;
  while (stopped < kBuses && NowNs() < deadline) {
    bool any = false;
    for (int b = 0; b < kBuses; ++b) {
      rapr::canopen::Frame f, r;
      while (ports[b]->Receive(&f)) {
        any = true;
        if (f.cob_id() == kStop) {
          ++stopped;
        } else if (f.cob_id() == 0x080) {
          rpdos[b] = 0;
        } else if (f.cob_id() > 0x200 && f.cob_id() <= 0x209) {
          Reply(f, &r);
          ports[b]->Send(r);
          if (++rpdos[b] == kDrivesPerBus) replies += ports[b]->Flush(true);
        }
      }
    }
    if (!any) buses[0]->WaitReadable(1'000'000);  // 1 ms; the other buses are polled each turn
  }
  std::printf("SPLIT_DRIVES_DONE replies=%llu stopped=%d\n",
              static_cast<unsigned long long>(replies), stopped);
  CHECK(stopped == kBuses);
}

namespace {

void RunSplit(const std::string& kind, int cycles) {
  const std::string partition = "rapr-split-" + std::to_string(::getpid());
  ::setenv("RAPR_SPLIT_KIND", kind.c_str(), 1);
  ::setenv("RAPR_SPLIT_PARTITION", partition.c_str(), 1);
  const std::string ready = "/tmp/" + partition + ".ready";
  ::unlink(ready.c_str());
  ::setenv("RAPR_SPLIT_READY_FILE", ready.c_str(), 1);
  char self[4096];
  const ssize_t n = ::readlink("/proc/self/exe", self, sizeof self - 1);
  REQUIRE(n > 0);
  self[n] = '\0';
  char spec[] = "[.split-drives]";
  char* argv[] = {self, spec, nullptr};
  pid_t child = 0;
  REQUIRE(::posix_spawn(&child, self, nullptr, nullptr, argv, environ) == 0);
  auto buses = MakeBuses(kind, partition, true);
  REQUIRE(WaitPeers(buses));
  if (kind == "socketcan") {
    // No discovery on CAN: wait until the child has opened its sockets (it creates the file then;
    // a fixed sleep lost the first cycle when the guest was slow).
    for (int i = 0; i < 3000 && ::access(ready.c_str(), F_OK) != 0; ++i) ::usleep(10000);
    REQUIRE(::access(ready.c_str(), F_OK) == 0);
  }
  std::string failure;
  uint64_t checked = 0;
  for (int c = 0; c < cycles && failure.empty(); ++c) {
    for (int b = 0; b < kBuses; ++b) {
      TimedFrame out[1 + kDrivesPerBus];
      out[0] = rapr::test::MakeFrame(0x080, 0, false, c);
      for (int k = 0; k < kDrivesPerBus; ++k) {
        const uint32_t node = 1 + b * kDrivesPerBus + k;
        out[1 + k] = rapr::test::MakeFrame(0x200 + node, 16, true, c * 16 + node);
      }
      if (buses[b]->Send(Span<const TimedFrame>(out, 1 + kDrivesPerBus)) != 1 + kDrivesPerBus)
        failure = "cycle " + std::to_string(c) + " bus " + std::to_string(b) +
                  ": send failed: " + buses[b]->last_error();
    }
    for (int b = 0; b < kBuses && failure.empty(); ++b) {
      int got = 0;
      const int64_t deadline = NowNs() + 10'000'000'000;
      TimedFrame in[8];
      while (got < kDrivesPerBus && NowNs() < deadline) {
        const size_t m = buses[b]->Receive(Span<TimedFrame>(in, 8));
        for (size_t i = 0; i < m; ++i) {
          const uint32_t node = in[i].frame.cob_id() - 0x180;
          rapr::canopen::Frame expect;
          Reply(rapr::test::MakeFrame(0x200 + node, 16, true, c * 16 + node).frame, &expect);
          if (node < 1u + b * kDrivesPerBus ||
              node > static_cast<uint32_t>((b + 1) * kDrivesPerBus) || in[i].frame.len != 12 ||
              std::memcmp(in[i].frame.data, expect.data, 12) != 0) {
            failure = "cycle " + std::to_string(c) + " bus " + std::to_string(b) +
                      ": wrong reply from 0x" + std::to_string(in[i].frame.can_id);
          }
          ++got;
          ++checked;
        }
        if (m == 0) buses[b]->WaitReadable(1'000'000);
      }
      if (got != kDrivesPerBus && failure.empty())
        failure = "cycle " + std::to_string(c) + " bus " + std::to_string(b) + ": " +
                  std::to_string(got) + " of " + std::to_string(kDrivesPerBus) + " replies";
    }
  }
  for (auto& b : buses) {
    TimedFrame stop = rapr::test::MakeFrame(kStop, 0, false, 0);
    b->Send(Span<const TimedFrame>(&stop, 1));
  }
  int status = 0;
  int waited = 0;
  while (::waitpid(child, &status, WNOHANG) == 0 && waited++ < 3000) ::usleep(10000);
  if (waited >= 3000) {
    ::kill(child, SIGKILL);
    ::waitpid(child, &status, 0);
  }
  CHECK(failure == "");
  CHECK(checked == static_cast<uint64_t>(cycles) * kBuses * kDrivesPerBus);
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
}

}  // namespace

TEST_CASE("vcan: controller and drives as two processes over three vcan buses, 2000 cycles",
          "[vcan]") {
  RunSplit("socketcan", 2000);
}

#ifdef RAPR_BUS_HAVE_DDS
TEST_CASE("dds: controller and drives as two processes over three DDS buses, 2000 cycles",
          "[dds]") {
  RunSplit("dds", 2000);
}
#endif
