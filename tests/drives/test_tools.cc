// `rapr eds` output (== the committed drives/sgd7s-emulated.eds) and the conformance suite.
#include <catch2/catch.hpp>

#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "drives/tools/conformance.h"
#include "drives/tools/eds.h"

using namespace rapr::drives;

namespace {
std::map<std::string, std::map<std::string, std::string>> ParseIni(const std::string& text) {
  std::map<std::string, std::map<std::string, std::string>> ini;
  std::istringstream in(text);
  std::string line, section;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == ';') continue;
    if (line[0] == '[') {
      section = line.substr(1, line.find(']') - 1);
      ini[section];
      continue;
    }
    auto eq = line.find('=');
    REQUIRE(eq != std::string::npos);
    ini[section][line.substr(0, eq)] = line.substr(eq + 1);
  }
  return ini;
}
}  // namespace

TEST_CASE("EDS: committed file equals the generator's output", "[eds]") {
  std::ifstream f(std::string(RAPR_DRIVES_DIR) + "/sgd7s-emulated.eds", std::ios::binary);
  REQUIRE(f.good());
  std::stringstream ss;
  ss << f.rdbuf();
  CHECK(ss.str() == Sgd7sEds());
}

TEST_CASE("EDS: the classic profile's committed file, its PDO maps and frame format", "[eds]") {
  std::ifstream f(std::string(RAPR_DRIVES_DIR) + "/sgd7s-emulated-classic.eds", std::ios::binary);
  REQUIRE(f.good());
  std::stringstream ss;
  ss << f.rdbuf();
  CHECK(ss.str() == Sgd7sEds(PdoProfile::kClassic));
  auto ini = ParseIni(Sgd7sEds(PdoProfile::kClassic));
  CHECK(ini["FileInfo"]["FileName"] == "sgd7s-emulated-classic.eds");
  CHECK(ini["1600sub0"]["DefaultValue"] == "0x02");
  CHECK(ini["1600sub2"]["DefaultValue"] == "0x60710010");
  CHECK(ini["1401sub1"]["DefaultValue"] == "$NODEID+0x300");  // CSP RPDO valid
  CHECK(ini["1A00sub0"]["DefaultValue"] == "0x03");
  CHECK(ini["Comments"]["Line2"].find("classic CAN") != std::string::npos);
  auto fd = ParseIni(Sgd7sEds());
  CHECK(fd["Comments"]["Line2"].find("CAN FD") != std::string::npos);
  CHECK(fd["DeviceInfo"]["BaudRate_1000"] == "1");
}

TEST_CASE("EDS: well-formed CiA 306 content", "[eds]") {
  auto ini = ParseIni(Sgd7sEds());
  CHECK(ini["DeviceInfo"]["VendorNumber"] == "0x00000539");
  CHECK(ini["DeviceInfo"]["ProductNumber"] == "0x02200301");
  CHECK(ini["1000"]["DefaultValue"] == "0x00020192");
  CHECK(ini["1018"]["SubNumber"] == "5");
  CHECK(ini["1400sub1"]["DefaultValue"] == "$NODEID+0x200");
  CHECK(ini["1801sub1"]["DefaultValue"] == "$NODEID+0x80000280");
  CHECK(ini["1600sub0"]["DefaultValue"] == "0x06");
  CHECK(ini["1600sub1"]["DefaultValue"] == "0x60400010");
  CHECK(ini["6071"]["PDOMapping"] == "1");
  CHECK(ini["6071"]["DataType"] == "0x0003");
  CHECK(ini["6041"]["AccessType"] == "ro");
  CHECK(ini["2F00"]["AccessType"] == "wo");
  CHECK(ini["1008"]["DefaultValue"] == "SGD7S emulated (rapr-bench)");
  // Every object listed is described, and every sub count matches.
  int listed = 0;
  for (const char* list : {"MandatoryObjects", "OptionalObjects", "ManufacturerObjects"}) {
    int n = std::stoi(ini[list]["SupportedObjects"]);
    for (int i = 1; i <= n; ++i) {
      std::string idx = ini[list][std::to_string(i)].substr(2);
      REQUIRE(ini.count(idx) == 1);
      if (ini[idx].count("SubNumber")) {
        int subs = std::stoi(ini[idx]["SubNumber"]);
        int found = 0;
        for (auto& [name, kv] : ini) found += name.rfind(idx + "sub", 0) == 0;
        CHECK(found == subs);
      }
      ++listed;
    }
  }
  CHECK(listed > 40);
}

TEST_CASE("conformance: a wrong expected identity fails exactly that check", "[conformance-unit]") {
  ConformanceOptions o;
  o.expected.product_code = 0x01234567;
  std::vector<ConformanceCheck> checks;
  CHECK_FALSE(RunConformance(o, &checks));
  int failed = 0;
  for (auto& c : checks) {
    if (!c.pass) {
      ++failed;
      CHECK(c.name == "0x1018:2 product code");
    }
  }
  CHECK(failed == 1);
  CHECK(FormatConformanceTable(checks).find("FAIL") != std::string::npos);
}

TEST_CASE("conformance suite passes against the emulated SGD7S", "[.][conformance]") {
  for (uint8_t node : {1, 9, 127}) {
    ConformanceOptions o;
    o.node_id = node;
    std::vector<ConformanceCheck> checks;
    bool ok = RunConformance(o, &checks);
    INFO(FormatConformanceTable(checks));
    CHECK(ok);
    CHECK(checks.size() > 60);
  }
}
