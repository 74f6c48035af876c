// The bus configuration file: the committed topologies load and match the timing model's defaults;
// bad files name the key and the line.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "hil/bus/bus_config.h"

using namespace rapr::bus;

namespace {
const std::string kBuses = std::string(RAPR_SOURCE_DIR_STR) + "/scenes/buses/";

std::string Write(const std::string& name, const std::string& text) {
  auto p = std::filesystem::temp_directory_path() / ("rapr_bus_config_" + name + ".yaml");
  std::ofstream(p) << text;
  return p.string();
}
}  // namespace

TEST_CASE("bus config: the committed default is the timing model's default topology", "[config]") {
  BusConfig c = LoadBusConfig(kBuses + "default.yaml");
  std::vector<BusTopology> def = DefaultTopology();
  REQUIRE(c.buses.size() == def.size());
  for (size_t i = 0; i < def.size(); ++i) {
    const BusTopology& a = c.buses[i].topology;
    CHECK(a.nodes == def[i].nodes);
    CHECK(a.rates.nominal_bps == def[i].rates.nominal_bps);
    CHECK(a.rates.data_bps == def[i].rates.data_bps);
    CHECK(a.fd == def[i].fd);
    CHECK(a.brs == def[i].brs);
    CHECK(c.buses[i].Spec() == "socketcan:vcan" + std::to_string(i));
  }
  CHECK(c.EvenlySplitInOrder());
  CycleTraffic t;
  t.rpdo_len = kRpdoFullLen;
  CHECK(ComputeCycleLoad(c.buses[0].topology, t, 500).fits());
  BusConfig single = LoadBusConfig(kBuses + "single.yaml");
  CHECK_FALSE(ComputeCycleLoad(single.buses[0].topology, t, 500).fits());
  BusConfig dds = LoadBusConfig(kBuses + "dds.yaml");
  CHECK(dds.buses[1].Spec() == "dds:leg1");
}

TEST_CASE("bus config: bad files name the file, the key and the line", "[config]") {
  auto expect = [](const std::string& body, const std::string& needle) {
    std::string p = Write("bad", body);
    try {
      LoadBusConfig(p);
      FAIL("no error for " << body);
    } catch (const BusConfigError& e) {
      INFO(e.what());
      CHECK(std::string(e.what()).find(needle) != std::string::npos);
      CHECK(std::string(e.what()).find(p) != std::string::npos);
    }
  };
  const std::string ok =
      "  - {name: a, transport: dds, nominal_bitrate_bps: 1000000, data_bitrate_bps: 8000000, "
      "nodes: [1, 2]}\n";
  expect("buses:\n" + ok + ok, "buses[1].name': used twice");
  expect("buses:\n  - {name: a, transport: can, nominal_bitrate_bps: 1000000, nodes: [1]}\n",
         "buses[0].transport': expected socketcan, dds or inproc");
  expect(
      "buses:\n  - {name: a, transport: socketcan, nominal_bitrate_bps: 1000000, data_bitrate_bps: "
      "8000000, nodes: [1]}\n",
      "buses[0].interface': missing");
  expect("buses:\n  - {name: a, transport: dds, nominal_bitrate_bps: fast, nodes: [1]}\n",
         "buses[0].nominal_bitrate_bps': expected a number");
  expect(
      "buses:\n  - {name: a, transport: dds, nominal_bitrate_bps: 1000000, data_bitrate_bps: "
      "500000, nodes: [1]}\n",
      "data_bitrate_bps': must be >= the nominal rate");
  expect(
      "buses:\n  - {name: a, transport: dds, fd: false, nominal_bitrate_bps: 1000000, nodes: [1, "
      "200]}\n",
      "buses[0].nodes[1]': a CANopen node id is 1..127");
  expect("buses:\n" + ok +
             "  - {name: b, transport: dds, nominal_bitrate_bps: 1000000, data_bitrate_bps: "
             "8000000, nodes: [2]}\n",
         "buses[1].nodes[0]': node 2 is on two buses");
  expect(
      "buses:\n  - {name: a, transport: dds, colour: red, nominal_bitrate_bps: 1000000, nodes: "
      "[1]}\n",
      "buses[0].colour': unknown key");
  expect("buses: [\n", "malformed YAML");
  BusConfig classic = LoadBusConfig(Write("classic",
                                          "buses:\n  - {name: a, transport: inproc, fd: false, "
                                          "nominal_bitrate_bps: 500000, nodes: [1]}\n"));
  CHECK_FALSE(classic.buses[0].topology.fd);
  CHECK_FALSE(classic.buses[0].topology.brs);
  CHECK(classic.buses[0].Spec() == "inproc:a");
}
