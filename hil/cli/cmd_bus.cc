// `rapr bus timing`: worst-case wire time and bus load per cycle for a topology.
// `rapr bench transports`: us per cycle and frames/s per transport for nine drives' frames.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "hil/bus/bus_config.h"
#include "hil/bus/bus_spec.h"
#include "hil/bus/can_timing.h"
#include "hil/bus/inproc_transport.h"
#include "hil/bus/socketcan_transport.h"
#include "hil/bus/transport.h"
#include "hil/cli/command_registry.h"
#ifdef RAPR_BUS_HAVE_DDS
#include "hil/bus/dds_transport.h"
#endif

namespace rapr::cli {
namespace {

using namespace rapr::bus;

// Computes every bus first (so bad input fails before anything is printed), then prints the table.
void PrintTiming(const std::vector<BusTopology>& buses, const CycleTraffic& t, double period_us,
                 bool* all_fit) {
  std::vector<CycleLoad> loads;
  for (const BusTopology& b : buses) loads.push_back(ComputeCycleLoad(b, t, period_us));
  std::printf("%-6s %6s %9s %9s %9s %9s %9s %10s %9s %7s  %s\n", "bus", "drives", "sync_us",
              "rpdo_B", "rpdo_us", "tpdo_B", "tpdo_us", "cycle_us", "budget", "load", "fits");
  *all_fit = true;
  for (const CycleLoad& c : loads) {
    std::printf("%-6s %6d %9.3f %9u %9.3f %9u %9.3f %10.3f %9.1f %6.1f%%  %s\n", c.bus.c_str(),
                c.drives, c.sync_us, c.rpdo_wire_len, c.rpdo_us, c.tpdo_wire_len, c.tpdo_us,
                c.total_us, c.budget_us, 100.0 * c.load, c.fits() ? "yes" : "NO");
    *all_fit = *all_fit && c.fits();
  }
}

CommandRegistrar reg_bus(60, [](CLI::App& app, int* exit_code) {
  auto* bus = app.add_subcommand("bus", "Bus topology tools");
  bus->require_subcommand(1);
  auto* timing = bus->add_subcommand(
      "timing", "Worst-case wire time and bus load per cycle (Linux can/length.h bit counts)");
  struct Opts {
    std::string topology = "default";
    std::string config;
    int buses = 0, drives_per_bus = 0;
    double nominal_bps = 1e6, data_bps = 8e6, period_us = 500;
    std::string rpdo = "full";
    bool classic = false, no_brs = false, sync_fd = false;
    int sync_len = 0;
    std::string pdo_profile;  ///< "" (the --rpdo maps), fd or classic (the drive's profiles)
  };
  auto o = std::make_shared<Opts>();
  timing
      ->add_option("--topology", o->topology,
                   "default (one CAN FD bus per leg, 3 drives each), single (9 drives on one bus), "
                   "or custom (--buses, --drives-per-bus)")
      ->check(CLI::IsMember({"default", "single", "custom"}));
  timing->add_option("--config", o->config,
                     "Bus configuration file (scenes/buses/*.yaml): buses, rates, FD/classic and "
                     "nodes from the file (the rate and kind options are then ignored)");
  timing->add_option("--buses", o->buses, "custom: number of buses")->check(CLI::Range(1, 16));
  timing->add_option("--drives-per-bus", o->drives_per_bus, "custom: drives on each bus")
      ->check(CLI::Range(1, 127));
  timing->add_option("--nominal", o->nominal_bps, "nominal bit rate, bit/s")
      ->check(CLI::Range(1e3, 1e7))
      ->check(kFiniteNumber);
  timing->add_option("--data", o->data_bps, "CAN FD data bit rate, bit/s")
      ->check(CLI::Range(1e3, 2e7))
      ->check(kFiniteNumber);
  timing->add_option("--period-us", o->period_us, "cycle period (budget), us")
      ->check(CLI::Range(1.0, 1e6))
      ->check(kFiniteNumber);
  timing
      ->add_option("--rpdo", o->rpdo,
                   "RPDO map: full (6040h,607Ah,60FFh,6071h,6072h,6060h = 15 B) or compact "
                   "(6040h,6071h = 4 B)")
      ->check(CLI::IsMember({"full", "compact"}));
  timing->add_flag("--classic", o->classic, "classic CAN instead of CAN FD");
  timing->add_flag("--no-brs", o->no_brs, "CAN FD without bit-rate switch");
  timing->add_flag("--sync-fd", o->sync_fd,
                   "send SYNC as a CAN FD frame (default: classic, CiA 301)");
  timing->add_option("--sync-len", o->sync_len, "SYNC payload bytes (0, or 1 with a counter)")
      ->check(CLI::Range(0, 1));
  timing
      ->add_option("--pdo-profile", o->pdo_profile,
                   "The drives' default PDO profile (`rapr plant|node --pdo-profile`): fd (RPDO1 "
                   "15 B, TPDO1 9 B, CAN FD) or classic (RPDO1 6040h,6071h = 4 B, TPDO1 "
                   "6041h,6064h,6077h = 8 B, classic CAN frames); overrides --rpdo and --classic")
      ->check(CLI::IsMember({"fd", "classic"}));
  timing->callback([o, exit_code]() {
    if (o->pdo_profile == "classic") o->classic = true;
    std::vector<BusTopology> buses;
    if (!o->config.empty()) {
      try {
        for (const auto& e : LoadBusConfig(o->config).buses) buses.push_back(e.topology);
      } catch (const BusConfigError& e) {
        throw Exit{kExitBadInput, e.what()};
      }
    } else if (o->topology == "default") {
      buses = DefaultTopology();
    } else if (o->topology == "single") {
      buses = SingleBusTopology();
    } else {
      if (o->buses == 0 || o->drives_per_bus == 0)
        throw Exit{kExitBadInput,
                   "bus timing: --topology custom needs --buses and --drives-per-bus"};
      uint8_t node = 1;
      for (int i = 0; i < o->buses; ++i) {
        BusTopology b;
        b.name = "bus" + std::to_string(i);
        for (int k = 0; k < o->drives_per_bus; ++k) b.nodes.push_back(node++);
        buses.push_back(b);
      }
    }
    if (o->config.empty())
      for (auto& b : buses) {
        b.rates =
            BitRates{static_cast<uint32_t>(o->nominal_bps), static_cast<uint32_t>(o->data_bps)};
        b.fd = !o->classic;
        b.brs = !o->classic && !o->no_brs;
      }
    CycleTraffic t;
    t.rpdo_len = o->rpdo == "full" ? kRpdoFullLen : kRpdoCompactLen;
    t.tpdo_len = kTpdoCompactLen;
    std::string rpdo_desc = o->rpdo, tpdo_desc = "6041h,6064h,606Ch,6077h";
    if (o->pdo_profile == "fd") {  // the FD profile's defaults as the drive has them
      t.rpdo_len = kRpdoFullLen;
      t.tpdo_len = 9;
      rpdo_desc = "fd profile RPDO1";
      tpdo_desc = "fd profile TPDO1 6041h,6064h,6077h,6061h";
    } else if (o->pdo_profile == "classic") {
      t.rpdo_len = kRpdoCompactLen;
      t.tpdo_len = 8;
      rpdo_desc = "classic profile RPDO1 6040h,6071h";
      tpdo_desc = "classic profile TPDO1 6041h,6064h,6077h";
    }
    t.sync_fd = o->sync_fd;
    t.sync_len = static_cast<uint8_t>(o->sync_len);
    bool fit = true;
    try {
      for (const BusTopology& b : buses) ComputeCycleLoad(b, t, o->period_us);  // validate first
    } catch (const BusError& e) {
      throw Exit{kExitBadInput, std::string("bus timing: ") + e.what()};
    }
    if (o->config.empty()) {
      std::printf(
          "# worst-case bit stuffing (Linux can/length.h), %s, nominal %.0f bit/s, data %.0f "
          "bit/s\n",
          o->classic ? "classic CAN" : (o->no_brs ? "CAN FD without BRS" : "CAN FD with BRS"),
          o->nominal_bps, o->data_bps);
    } else {
      std::printf("# worst-case bit stuffing (Linux can/length.h), buses from %s:\n",
                  o->config.c_str());
      for (const BusTopology& b : buses)
        std::printf("#   %s: %s, nominal %u bit/s, data %u bit/s, %zu drives\n", b.name.c_str(),
                    b.fd ? (b.brs ? "CAN FD with BRS" : "CAN FD without BRS") : "classic CAN",
                    b.rates.nominal_bps, b.rates.data_bps, b.nodes.size());
    }
    std::printf(
        "# per cycle and bus: 1 SYNC (%u B, %s) + per drive 1 RPDO (%s, %u B) + 1 TPDO "
        "(%s, %u B)\n",
        t.sync_len, t.sync_fd && !o->classic ? "FD" : "classic", rpdo_desc.c_str(), t.rpdo_len,
        tpdo_desc.c_str(), t.tpdo_len);
    PrintTiming(buses, t, o->period_us, &fit);
    std::printf("%s\n", fit ? "all buses fit the cycle" : "a bus does NOT fit the cycle");
    *exit_code = fit ? kExitOk : kExitFailed;
  });
});

// ---------------------------------------------------------------------------------------------------
// rapr bench transports

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

TimedFrame Make(uint32_t cob, uint8_t len, uint32_t seq) {
  TimedFrame t;
  t.frame.can_id = cob;
  t.frame.len = len;
  t.frame.flags = (cob == 0x080) ? 0 : (canopen::kFlagFd | canopen::kFlagBrs);
  for (uint8_t i = 0; i < len; ++i) t.frame.data[i] = static_cast<uint8_t>(seq + i);
  t.time_ns = seq;
  return t;
}

// The master's half of a cycle: SYNC + 9 RPDO (16 B) out. Returns false on timeout.
bool SendCommands(Transport& m, uint32_t c, Clock::time_point deadline) {
  TimedFrame out[10];
  out[0] = Make(0x080, 0, c);
  for (uint32_t n = 1; n <= 9; ++n) out[n] = Make(0x200 + n, 16, c);
  size_t sent = 0;
  while (sent < 10) {
    sent += m.Send(Span<const TimedFrame>(out + sent, 10 - sent));
    if (sent < 10 && Clock::now() > deadline) return false;
  }
  return true;
}
// Receives exactly `want` frames (spinning); false on timeout.
// block: wait with Transport::WaitReadable (DDS, across processes) instead of spinning.
// Spins `spin_us` before blocking: a wake-up through the middleware costs more than a short spin.
int spin_us = 0;
bool ReceiveN(Transport& t, size_t want, Clock::time_point deadline, bool block = false) {
  TimedFrame in[32];
  const auto spin_start = Clock::now();
  size_t got = 0;
  while (got < want) {
    const size_t n = t.Receive(Span<TimedFrame>(in, std::min<size_t>(32, want - got)));
    got += n;
    if (n == 0) {
      if (Clock::now() > deadline) return false;
      if (!block) {
        std::this_thread::yield();
      } else if (Clock::now() - spin_start > std::chrono::microseconds(spin_us)) {
        t.WaitReadable(100'000'000);
      }
    }
  }
  return true;
}
// The drives' half: 9 TPDO (12 B) back.
bool SendReplies(Transport& d, uint32_t c, Clock::time_point deadline) {
  TimedFrame out[9];
  for (uint32_t n = 1; n <= 9; ++n) out[n - 1] = Make(0x180 + n, 12, c);
  size_t sent = 0;
  while (sent < 9) {
    sent += d.Send(Span<const TimedFrame>(out + sent, 9 - sent));
    if (sent < 9 && Clock::now() > deadline) return false;
  }
  return true;
}

struct Result {
  bool ok = false;
  std::string note;
  double us_per_cycle = 0, frames_per_s = 0;
  int cycles = 0;
};

// Lockstep in one thread: master -> drives -> master, `cycles` times.
// With a wire-delay bus, its clock is put far ahead so that every frame is receivable at once: this
// measures the transport's CPU cost; the modelled busy time is reported beside it.
Result LockstepCycles(Transport& m, Transport& d, int cycles, InProcessBus* advance = nullptr) {
  Result r;
  if (advance) advance->AdvanceTo(INT64_MAX / 2);
  const auto deadline = Clock::now() + std::chrono::seconds(60);
  const int warm = std::max(10, cycles / 20);
  Clock::time_point t0;
  for (int c = 0; c < warm + cycles; ++c) {
    if (c == warm) t0 = Clock::now();
    if (!SendCommands(m, c, deadline) || !ReceiveN(d, 10, deadline) ||
        !SendReplies(d, c, deadline) || !ReceiveN(m, 9, deadline)) {
      r.note = "cycle " + std::to_string(c) + " timed out";
      return r;
    }
  }
  const double s = Seconds(t0, Clock::now());
  r.ok = true;
  r.cycles = cycles;
  r.us_per_cycle = 1e6 * s / cycles;
  r.frames_per_s = 19.0 * cycles / s;
  return r;
}

void PrintRow(const std::string& name, const Result& r, double baseline_us) {
  if (!r.ok) {
    std::printf("  %-34s not measured: %s\n", name.c_str(), r.note.c_str());
    return;
  }
  std::printf("  %-34s %10.2f us/cycle %12.0f frames/s %8.1fx in-process   (%d cycles)%s%s\n",
              name.c_str(), r.us_per_cycle, r.frames_per_s,
              baseline_us > 0 ? r.us_per_cycle / baseline_us : 1.0, r.cycles,
              r.note.empty() ? "" : "  ", r.note.c_str());
}

#ifdef RAPR_BUS_HAVE_DDS
// Runs `fn` in a child process (its own DDS participant); returns the pid.
template <class Fn>
pid_t Spawn(Fn fn) {
  std::fflush(stdout);
  const pid_t pid = ::fork();
  if (pid == 0) {
    int rc = 1;
    try {
      rc = fn();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench child: %s\n", e.what());
    }
    std::fflush(stdout);
    ::_exit(rc);
  }
  return pid;
}

int ReapChild(pid_t pid, int timeout_s) {
  for (int i = 0; i < timeout_s * 100; ++i) {
    int st = 0;
    if (::waitpid(pid, &st, WNOHANG) == pid) return WIFEXITED(st) ? WEXITSTATUS(st) : 128;
    ::usleep(10000);
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  return 124;
}

// The drives side in another process: answers each SYNC + 9 RPDO with 9 TPDO; "ping" frames 0x7E0
// are echoed as 0x7E1; a frame 0x7FF ends it.
int DdsResponder(const DdsOptions& o) {
  DdsTransport d("bench", "drives", {}, o);
  d.Open();
  if (!d.WaitForPeers(1, 20000)) return 2;
  TimedFrame in[32];
  int rpdos = 0;
  uint32_t cycle = 0;
  const auto deadline = Clock::now() + std::chrono::seconds(120);
  auto last = Clock::now();
  for (;;) {
    const size_t n = d.Receive(Span<TimedFrame>(in, 32));
    if (n) last = Clock::now();
    for (size_t i = 0; i < n; ++i) {
      const uint16_t id = in[i].frame.cob_id();
      if (id == 0x7FF) return 0;
      if (id == 0x7E0) {
        TimedFrame e = in[i];
        e.frame.can_id = 0x7E1;
        while (d.Send(Span<const TimedFrame>(&e, 1)) != 1) std::this_thread::yield();
      } else if (id == 0x080) {
        cycle = static_cast<uint32_t>(in[i].time_ns);
        rpdos = 0;
      } else if (id >= 0x201 && id <= 0x209 && ++rpdos == 9) {
        if (!SendReplies(d, cycle, deadline)) return 3;
      }
    }
    if (n == 0) {
      const auto now = Clock::now();
      if (now > deadline) return 4;
      if (now - last > std::chrono::microseconds(spin_us)) d.WaitReadable(100'000'000);
    }
  }
}

// The same responder answering from Cyclone's receive thread (DdsTransport::SetReceiveCallback,
// a data-available listener: no hop to an application thread, as `ddsperf pong listener`).
struct ListenerResponder {
  DdsTransport* d = nullptr;
  int rpdos = 0;
  uint32_t cycle = 0;
  std::atomic<int> done{0};  // 1 stop frame seen, 3 a reply timed out
};
void OnResponderFrames(void* ctx, const TimedFrame* in, size_t n) {
  auto* r = static_cast<ListenerResponder*>(ctx);
  for (size_t i = 0; i < n; ++i) {
    const uint16_t id = in[i].frame.cob_id();
    if (id == 0x7FF) {
      r->done = 1;
    } else if (id == 0x7E0) {
      TimedFrame e = in[i];
      e.frame.can_id = 0x7E1;
      while (r->d->Send(Span<const TimedFrame>(&e, 1)) != 1) std::this_thread::yield();
    } else if (id == 0x080) {
      r->cycle = static_cast<uint32_t>(in[i].time_ns);
      r->rpdos = 0;
    } else if (id >= 0x201 && id <= 0x209 && ++r->rpdos == 9) {
      if (!SendReplies(*r->d, r->cycle, Clock::now() + std::chrono::seconds(10))) r->done = 3;
    }
  }
}
int DdsListenerResponder(const DdsOptions& o) {
  DdsTransport d("bench", "drives", {}, o);
  ListenerResponder r;
  r.d = &d;
  d.SetReceiveCallback(&OnResponderFrames, &r);
  d.Open();
  if (!d.WaitForPeers(1, 20000)) return 2;
  const auto deadline = Clock::now() + std::chrono::seconds(120);
  while (r.done == 0) {
    if (Clock::now() > deadline) return 4;
    ::usleep(2000);
  }
  const int rc = r.done == 1 ? 0 : 3;
  d.Close();  // waits for a running listener
  return rc;
}

struct PingPong {
  bool ok = false;
  double median_us = 0, p90_us = 0;
};

PingPong DdsPingPong(Transport& m, int rounds) {
  PingPong p;
  std::vector<double> rtt;
  rtt.reserve(rounds);
  const auto deadline = Clock::now() + std::chrono::seconds(60);
  for (int i = 0; i < rounds + 100; ++i) {
    TimedFrame f = Make(0x7E0, 64, i);
    const auto t0 = Clock::now();
    if (m.Send(Span<const TimedFrame>(&f, 1)) != 1) return p;
    if (!ReceiveN(m, 1, deadline, true)) return p;
    if (i >= 100) rtt.push_back(1e6 * Seconds(t0, Clock::now()));
  }
  std::sort(rtt.begin(), rtt.end());
  p.ok = true;
  p.median_us = rtt[rtt.size() / 2];
  p.p90_us = rtt[rtt.size() * 9 / 10];
  return p;
}

// Ping-pong with the ping side in Cyclone's receive thread as well (both ends listeners, as
// `ddsperf ping listener` / `pong listener`): the callback takes the echo, records the round trip
// and sends the next ping; no application thread on the path.
struct ListenerPing {
  DdsTransport* t = nullptr;
  int rounds = 0, warm = 100;
  uint32_t next = 0;
  Clock::time_point t0;
  std::vector<double> rtt;
  std::atomic<bool> done{false};
};
void OnPingFrames(void* ctx, const TimedFrame* in, size_t n) {
  auto* p = static_cast<ListenerPing*>(ctx);
  for (size_t i = 0; i < n; ++i) {
    if (p->done || in[i].frame.cob_id() != 0x7E1 || in[i].time_ns != p->next) continue;
    const auto now = Clock::now();
    if (static_cast<int>(p->next) >= p->warm) p->rtt.push_back(1e6 * Seconds(p->t0, now));
    if (static_cast<int>(++p->next) >= p->warm + p->rounds) {
      p->done = true;
      return;
    }
    TimedFrame f = Make(0x7E0, 64, p->next);
    p->t0 = Clock::now();
    while (p->t->Send(Span<const TimedFrame>(&f, 1)) != 1) std::this_thread::yield();
  }
}
PingPong DdsListenerPingPong(const DdsOptions& o, int rounds) {
  PingPong pp;
  ListenerPing p;
  p.rounds = rounds;
  p.rtt.reserve(static_cast<size_t>(rounds));
  ReceiveConfig only_echo;
  only_echo.filters = {{0x7E1, 0x7FF}};
  DdsTransport t("bench", "pinger", only_echo, o);
  p.t = &t;
  t.SetReceiveCallback(&OnPingFrames, &p);
  t.Open();
  if (!t.WaitForPeers(1, 20000)) return pp;
  ::usleep(200000);  // discovery settles (the responder's reader matches ours too)
  TimedFrame f = Make(0x7E0, 64, 0);
  p.t0 = Clock::now();
  if (t.Send(Span<const TimedFrame>(&f, 1)) != 1) return pp;
  const auto deadline = Clock::now() + std::chrono::seconds(30);
  while (!p.done && Clock::now() < deadline) ::usleep(1000);
  const bool ok = p.done;
  t.Close();  // waits for a running listener
  if (!ok || p.rtt.empty()) return pp;
  std::sort(p.rtt.begin(), p.rtt.end());
  pp.ok = true;
  pp.median_us = p.rtt[p.rtt.size() / 2];
  pp.p90_us = p.rtt[p.rtt.size() * 9 / 10];
  return pp;
}

// ddsperf ping-pong (cyclonedds-tools) on the same config, domain `domain`: median of the
// per-second medians its ping side prints, as a ROUND TRIP. Returns <0 when it cannot be run.
// mode: "listener" (ddsperf's default: replies from Cyclone's receive thread) or "waitset" (wakes
// an application thread, as our transports' WaitReadable does).
// ddsperf prints half the round trip: its pong handler records (now - ping source timestamp) / 2
// (src/tools/ddsperf/ddsperf.c of Cyclone 0.10.2, process_pong -> update_roundtrip), i.e. the
// one-way latency. Our ping-pong figures are full round trips, so the printed figure is doubled
// here to compare like with like (the printed one-way figure is kept in *one_way_us).
double DdsperfMedianUs(uint32_t domain, int seconds, const std::string& mode, std::string* why,
                       double* one_way_us) {
  if (std::system("command -v ddsperf >/dev/null 2>&1") != 0) {
    *why = "ddsperf not found (apt-get install cyclonedds-tools)";
    return -1;
  }
  const std::string d = std::to_string(domain), dur = std::to_string(seconds);
  const std::string cmd = "(ddsperf -D " + std::to_string(seconds + 2) + " -i " + d + " pong " +
                          mode + " >/dev/null 2>&1 &) ; ddsperf -D " + dur + " -i " + d +
                          " ping size 88 " + mode + " 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) {
    *why = "popen failed";
    return -1;
  }
  std::vector<double> medians;
  char line[512];
  while (std::fgets(line, sizeof line, p)) {
    const char* m = std::strstr(line, " 50% ");
    if (m && std::strstr(line, " cnt ")) medians.push_back(std::atof(m + 5));
  }
  ::pclose(p);
  if (medians.empty()) {
    *why = "ddsperf printed no round-trip figures (no pong peer matched?)";
    return -1;
  }
  std::sort(medians.begin(), medians.end());
  *one_way_us = medians[medians.size() / 2];
  return 2.0 * *one_way_us;  // round trip (see above)
}
#endif

// $RAPR_BENCH_TRANSPORTS (e.g. "inproc,socketcan") limits the transports measured; default all.
bool Wanted(const char* name) {
  const char* e = std::getenv("RAPR_BENCH_TRANSPORTS");
  if (!e || !*e) return true;
  const std::string list = std::string(",") + e + ",";
  return list.find(std::string(",") + name + ",") != std::string::npos;
}

int BenchTransports(int scale) {
  if (const char* e = std::getenv("RAPR_BENCH_SPIN_US")) spin_us = std::atoi(e);
  std::printf(
      "# nine drives per cycle: 1 SYNC + 9 RPDO (16 B FD) out, 9 TPDO (12 B FD) back = 19 frames; "
      "lockstep (no wall-clock pacing); this machine, shared and noisy\n");
  Result base;
  {  // always: the baseline
    InProcessBus bus("bench");
    InProcessTransport m(bus, "master", ReceiveConfig{MasterFilters(), kCanErrMask}),
        d(bus, "drives");
    m.Open();
    d.Open();
    base = LockstepCycles(m, d, 200000 * scale);
    PrintRow("inproc (baseline)", base, 0);
  }
  if (Wanted("inproc")) {
    InProcessBus::Options o;
    o.model_wire_delay = true;
    InProcessBus bus("bench", o);
    InProcessTransport m(bus, "master", ReceiveConfig{MasterFilters(), kCanErrMask}),
        d(bus, "drives");
    m.Open();
    d.Open();
    Result r = LockstepCycles(m, d, 200000 * scale, &bus);
    if (r.ok) {
      char note[96];
      std::snprintf(note, sizeof note,
                    "modelled wire busy %.1f us/cycle (all nine drives on one bus)",
                    bus.busy_ns() / 1e3 / (r.cycles + std::max(10, r.cycles / 20)));
      r.note = note;
    }
    PrintRow("inproc + modelled wire delays", r, base.us_per_cycle);
  }
  if (Wanted("socketcan")) {
    Result r;
    try {
      SocketCanTransport m("vcan0", ReceiveConfig{MasterFilters(), kCanErrMask}), d("vcan0");
      m.Open();
      d.Open();
      r = LockstepCycles(m, d, 20000 * scale);
      r.note = "(vcan0, both endpoints in this process)";
    } catch (const BusError& e) {
      r.note = std::string(e.what()) + " -- no SocketCAN figure from this host";
    }
    PrintRow("socketcan", r, base.us_per_cycle);
  }
#ifdef RAPR_BUS_HAVE_DDS
  if (Wanted("dds")) {
    const char* uri = std::getenv("CYCLONEDDS_URI");
    if (!uri) {
      ::setenv("CYCLONEDDS_URI", "file://" RAPR_DDS_LOOPBACK_XML_STR, 1);
      uri = std::getenv("CYCLONEDDS_URI");
    }
    std::printf(
        "  (dds: CYCLONEDDS_URI=%s; the drives side is a second process with its own "
        "participant)\n",
        uri);
    auto run_pair = [&](bool listener, Result* r_out, PingPong* pp_out, PingPong* pp_both) {
      DdsOptions o;
      o.domain_id = 0;
      o.partition = "rapr-bench-" + std::to_string(::getpid()) + (listener ? "-l" : "-w");
      const pid_t child =
          Spawn([&] { return listener ? DdsListenerResponder(o) : DdsResponder(o); });
      Result& r = *r_out;
      PingPong& pp = *pp_out;
      {
        DdsTransport m("bench", "master", {}, o);
        m.Open();
        if (!m.WaitForPeers(1, 20000)) {
          r.note = "no DDS peer matched within 20 s";
        } else {
          const auto deadline = Clock::now() + std::chrono::seconds(60);
          const int cycles = 5000 * scale, warm = 200;
          Clock::time_point t0;
          r.ok = true;
          for (int c = 0; c < warm + cycles && r.ok; ++c) {
            if (c == warm) t0 = Clock::now();
            TimedFrame in[32];
            r.ok = SendCommands(m, c, deadline) && ReceiveN(m, 9, deadline, true);
            (void)in;
          }
          if (r.ok) {
            const double s = Seconds(t0, Clock::now());
            r.cycles = cycles;
            r.us_per_cycle = 1e6 * s / cycles;
            r.frames_per_s = 19.0 * cycles / s;
            r.note = "= the transport's whole share: no plant compute in this loop";
          } else {
            r.note = "a cycle timed out";
          }
          pp = DdsPingPong(m, 2000 * scale);
          if (listener && pp_both) *pp_both = DdsListenerPingPong(o, 2000 * scale);
        }
        TimedFrame stop = Make(0x7FF, 0, 0);
        m.Send(Span<const TimedFrame>(&stop, 1));
        const int crc = ReapChild(child, 10);
        if (crc != 0 && r.ok) r.note += " (responder exit " + std::to_string(crc) + ")";
      }
    };
    Result r, rl;
    PingPong pp, ppl, ppb;
    run_pair(false, &r, &pp, nullptr);
    run_pair(true, &rl, &ppl, &ppb);
    PrintRow("dds (two processes, loopback)", r, base.us_per_cycle);
    PrintRow("dds, drives side in the listener", rl, base.us_per_cycle);
    std::string why, why_ws;
    double ow = 0, ow_ws = 0;
    const double ddsperf = DdsperfMedianUs(7, 3, "listener", &why, &ow);
    ::usleep(300000);  // let the first pong exit
    const double ddsperf_ws = DdsperfMedianUs(8, 3, "waitset", &why_ws, &ow_ws);
    auto print_pp = [](const char* label, const PingPong& p) {
      if (p.ok)
        std::printf("  %-34s median %8.1f us  p90 %8.1f us (one 64-byte frame there and back)\n",
                    label, p.median_us, p.p90_us);
      else
        std::printf("  %-34s not measured: no echo\n", label);
    };
    print_pp("dds frame ping-pong (waitset)", pp);
    print_pp("dds ping-pong, echo in listener", ppl);
    print_pp("dds ping-pong, both in listeners", ppb);
    auto print_ddsperf = [&](const char* label, double v, double one_way, const std::string& w) {
      if (v > 0)
        std::printf(
            "  %-34s median %8.1f us  round trip (ddsperf ping size 88 / pong, same run; it "
            "prints half: %.1f us)\n",
            label, v, one_way);
      else
        std::printf("  %-34s not measured: %s\n", label, w.c_str());
      for (const auto* p : {&pp, &ppl, &ppb})
        if (p->ok && v > 0)
          std::printf("  %-34s %.2fx round trip / round trip (target <= 2x)\n",
                      (std::string(p == &pp    ? "waitset"
                                   : p == &ppl ? "echo in listener"
                                               : "both in listeners") +
                       " / " + label)
                          .c_str(),
                      p->median_us / v);
    };
    print_ddsperf("ddsperf listener", ddsperf, ow, why);
    print_ddsperf("ddsperf waitset", ddsperf_ws, ow_ws, why_ws);
  }
#else
  std::printf("  %-34s not measured: built without DDS (RAPR_WITH_DDS=OFF)\n", "dds");
#endif
  return kExitOk;
}

BenchRegistrar bench_transports(
    "transports",
    "per transport: us per cycle and frames/s for nine drives; DDS ping-pong vs ddsperf",
    BenchTransports);

}  // namespace
}  // namespace rapr::cli
