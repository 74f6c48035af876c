// `rapr bus timing`: worst-case wire time and bus load per cycle for a topology.
// `rapr bench transports`: us per cycle and frames/s per transport for nine drives' frames.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "hil/bus/can_timing.h"
#include "hil/bus/transport.h"
#include "hil/cli/command_registry.h"

namespace rapr::cli {
namespace {

using namespace rapr::bus;

void PrintTiming(const std::vector<BusTopology>& buses, const CycleTraffic& t, double period_us, bool* all_fit) {
  std::printf("%-6s %6s %9s %9s %9s %9s %9s %10s %9s %7s  %s\n", "bus", "drives", "sync_us", "rpdo_B",
              "rpdo_us", "tpdo_B", "tpdo_us", "cycle_us", "budget", "load", "fits");
  *all_fit = true;
  for (const BusTopology& b : buses) {
    const CycleLoad c = ComputeCycleLoad(b, t, period_us);
    std::printf("%-6s %6d %9.3f %9u %9.3f %9u %9.3f %10.3f %9.1f %6.1f%%  %s\n", c.bus.c_str(), c.drives,
                c.sync_us, c.rpdo_wire_len, c.rpdo_us, c.tpdo_wire_len, c.tpdo_us, c.total_us, c.budget_us,
                100.0 * c.load, c.fits() ? "yes" : "NO");
    *all_fit = *all_fit && c.fits();
  }
}

CommandRegistrar reg_bus(60, [](CLI::App& app, int* exit_code) {
  auto* bus = app.add_subcommand("bus", "Bus topology tools");
  bus->require_subcommand(1);
  auto* timing = bus->add_subcommand("timing", "Worst-case wire time and bus load per cycle (Linux can/length.h bit counts)");
  struct Opts {
    std::string topology = "default";
    int buses = 0, drives_per_bus = 0;
    double nominal_bps = 1e6, data_bps = 8e6, period_us = 500;
    std::string rpdo = "full";
    bool classic = false, no_brs = false, sync_fd = false;
    int sync_len = 0;
  };
  auto o = std::make_shared<Opts>();
  timing->add_option("--topology", o->topology, "default (one CAN FD bus per leg, 3 drives each), single (9 drives on one bus), or custom (--buses, --drives-per-bus)")
      ->check(CLI::IsMember({"default", "single", "custom"}));
  timing->add_option("--buses", o->buses, "custom: number of buses")->check(CLI::Range(1, 16));
  timing->add_option("--drives-per-bus", o->drives_per_bus, "custom: drives on each bus")->check(CLI::Range(1, 127));
  timing->add_option("--nominal", o->nominal_bps, "nominal bit rate, bit/s")->check(CLI::Range(1e3, 1e7));
  timing->add_option("--data", o->data_bps, "CAN FD data bit rate, bit/s")->check(CLI::Range(1e3, 2e7));
  timing->add_option("--period-us", o->period_us, "cycle period (budget), us")->check(CLI::Range(1.0, 1e6));
  timing->add_option("--rpdo", o->rpdo, "RPDO map: full (6040h,607Ah,60FFh,6071h,6072h,6060h = 15 B) or compact (6040h,6071h = 4 B)")
      ->check(CLI::IsMember({"full", "compact"}));
  timing->add_flag("--classic", o->classic, "classic CAN instead of CAN FD");
  timing->add_flag("--no-brs", o->no_brs, "CAN FD without bit-rate switch");
  timing->add_flag("--sync-fd", o->sync_fd, "send SYNC as a CAN FD frame (default: classic, CiA 301)");
  timing->add_option("--sync-len", o->sync_len, "SYNC payload bytes (0, or 1 with a counter)")->check(CLI::Range(0, 1));
  timing->callback([o, exit_code]() {
    std::vector<BusTopology> buses;
    if (o->topology == "default") {
      buses = DefaultTopology();
    } else if (o->topology == "single") {
      buses = SingleBusTopology();
    } else {
      if (o->buses == 0 || o->drives_per_bus == 0)
        throw Exit{kExitBadInput, "bus timing: --topology custom needs --buses and --drives-per-bus"};
      uint8_t node = 1;
      for (int i = 0; i < o->buses; ++i) {
        BusTopology b;
        b.name = "bus" + std::to_string(i);
        for (int k = 0; k < o->drives_per_bus; ++k) b.nodes.push_back(node++);
        buses.push_back(b);
      }
    }
    for (auto& b : buses) {
      b.rates = BitRates{static_cast<uint32_t>(o->nominal_bps), static_cast<uint32_t>(o->data_bps)};
      b.fd = !o->classic;
      b.brs = !o->classic && !o->no_brs;
    }
    CycleTraffic t;
    t.rpdo_len = o->rpdo == "full" ? kRpdoFullLen : kRpdoCompactLen;
    t.tpdo_len = kTpdoCompactLen;
    t.sync_fd = o->sync_fd;
    t.sync_len = static_cast<uint8_t>(o->sync_len);
    std::printf("# worst-case bit stuffing (Linux can/length.h), %s, nominal %.0f bit/s, data %.0f bit/s\n",
                o->classic ? "classic CAN" : (o->no_brs ? "CAN FD without BRS" : "CAN FD with BRS"), o->nominal_bps,
                o->data_bps);
    std::printf("# per cycle and bus: 1 SYNC (%u B, %s) + per drive 1 RPDO (%s, %u B) + 1 TPDO "
                "(6041h,6064h,606Ch,6077h, %u B)\n",
                t.sync_len, t.sync_fd && !o->classic ? "FD" : "classic", o->rpdo.c_str(), t.rpdo_len, t.tpdo_len);
    bool fit = true;
    try {
      PrintTiming(buses, t, o->period_us, &fit);
    } catch (const BusError& e) {
      throw Exit{kExitBadInput, std::string("bus timing: ") + e.what()};
    }
    std::printf("%s\n", fit ? "all buses fit the cycle" : "a bus does NOT fit the cycle");
    *exit_code = fit ? kExitOk : kExitFailed;
  });
});

}  // namespace
}  // namespace rapr::cli
