#include "hil/bus/bus_config.h"

#include <yaml-cpp/yaml.h>

#include <set>

namespace rapr::bus {

namespace {

[[noreturn]] void Fail(const std::string& file, const YAML::Node& at, const std::string& key,
                       const std::string& what) {
  std::string line = at.IsDefined() ? ":" + std::to_string(at.Mark().line + 1) : "";
  throw BusConfigError(file + line + ": key '" + key + "': " + what);
}

template <typename T>
T As(const std::string& file, const YAML::Node& n, const std::string& key, const char* type) {
  if (!n.IsDefined() || n.IsNull()) Fail(file, n, key, "missing");
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    Fail(file, n, key, std::string("expected ") + type);
  }
}

}  // namespace

bool BusConfig::EvenlySplitInOrder() const {
  if (buses.empty()) return false;
  const size_t per = buses[0].topology.nodes.size();
  int next = 1;
  for (const auto& b : buses) {
    if (b.topology.nodes.size() != per) return false;
    for (uint8_t n : b.topology.nodes)
      if (n != next++) return false;
  }
  return true;
}

BusConfig LoadBusConfig(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw BusConfigError(path + ": cannot open the bus configuration");
  } catch (const YAML::Exception& e) {
    throw BusConfigError(path + ":" + std::to_string(e.mark.line + 1) +
                         ": malformed YAML: " + e.msg);
  }
  BusConfig c;
  c.file = path;
  if (!root.IsMap()) throw BusConfigError(path + ": expected a mapping with the key 'buses'");
  for (const auto& kv : root)
    if (!kv.first.IsScalar() || kv.first.as<std::string>() != "buses")
      Fail(path, kv.first, kv.first.IsScalar() ? kv.first.as<std::string>() : "?",
           "unknown key");
  YAML::Node list = root["buses"];
  if (!list.IsSequence() || list.size() == 0)
    Fail(path, list, "buses", "expected a non-empty list");
  std::set<int> seen_nodes;
  std::set<std::string> seen_names;
  for (size_t i = 0; i < list.size(); ++i) {
    const YAML::Node b = list[i];
    const std::string k = "buses[" + std::to_string(i) + "]";
    if (!b.IsMap()) Fail(path, b, k, "expected a mapping");
    static const std::set<std::string> keys = {
        "name", "transport", "interface", "nominal_bitrate_bps", "data_bitrate_bps",
        "fd",   "brs",       "nodes"};
    for (const auto& kv : b)
      if (!kv.first.IsScalar() || !keys.count(kv.first.as<std::string>()))
        Fail(path, kv.first, k + "." + (kv.first.IsScalar() ? kv.first.as<std::string>() : "?"),
             "unknown key");
    BusConfigEntry e;
    e.topology.name = As<std::string>(path, b["name"], k + ".name", "a string");
    if (!seen_names.insert(e.topology.name).second)
      Fail(path, b["name"], k + ".name", "used twice");
    e.transport = As<std::string>(path, b["transport"], k + ".transport", "a string");
    if (e.transport != "socketcan" && e.transport != "dds" && e.transport != "inproc")
      Fail(path, b["transport"], k + ".transport", "expected socketcan, dds or inproc");
    e.interface_name = b["interface"].IsDefined()
                           ? As<std::string>(path, b["interface"], k + ".interface", "a string")
                           : e.topology.name;
    if (e.transport == "socketcan" && !b["interface"].IsDefined())
      Fail(path, b, k + ".interface", "missing (the CAN netdev, e.g. can0 or vcan0)");
    const double nom =
        As<double>(path, b["nominal_bitrate_bps"], k + ".nominal_bitrate_bps", "a number");
    if (!(nom > 0 && nom <= 1e7))
      Fail(path, b["nominal_bitrate_bps"], k + ".nominal_bitrate_bps", "must be in (0, 10 Mbit/s]");
    e.topology.rates.nominal_bps = static_cast<uint32_t>(nom);
    e.topology.fd =
        b["fd"].IsDefined() ? As<bool>(path, b["fd"], k + ".fd", "true or false") : true;
    e.topology.brs =
        e.topology.fd &&
        (b["brs"].IsDefined() ? As<bool>(path, b["brs"], k + ".brs", "true or false") : true);
    if (e.topology.fd) {
      const double data =
          As<double>(path, b["data_bitrate_bps"], k + ".data_bitrate_bps", "a number");
      if (!(data >= nom && data <= 2e7))
        Fail(path, b["data_bitrate_bps"], k + ".data_bitrate_bps",
             "must be >= the nominal rate and <= 20 Mbit/s");
      e.topology.rates.data_bps = static_cast<uint32_t>(data);
    } else {
      e.topology.rates.data_bps = e.topology.rates.nominal_bps;
    }
    // A missing key of a const node is an invalid node (its IsSequence() / Mark() throw
    // YAML::InvalidNode): ask IsDefined() first and name the entry's line then.
    const YAML::Node nodes = b["nodes"];
    if (!nodes.IsDefined()) Fail(path, b, k + ".nodes", "missing (a non-empty list of node ids)");
    if (!nodes.IsSequence() || nodes.size() == 0)
      Fail(path, nodes, k + ".nodes", "expected a non-empty list of node ids");
    for (size_t j = 0; j < nodes.size(); ++j) {
      const std::string nk = k + ".nodes[" + std::to_string(j) + "]";
      const int id = As<int>(path, nodes[j], nk, "a node id");
      if (id < 1 || id > 127) Fail(path, nodes[j], nk, "a CANopen node id is 1..127");
      if (!seen_nodes.insert(id).second)
        Fail(path, nodes[j], nk, "node " + std::to_string(id) + " is on two buses");
      e.topology.nodes.push_back(static_cast<uint8_t>(id));
    }
    c.buses.push_back(e);
  }
  return c;
}

}  // namespace rapr::bus
