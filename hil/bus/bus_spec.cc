#include "hil/bus/bus_spec.h"

#include <cstdlib>

#include "hil/bus/socketcan_transport.h"
#ifdef RAPR_BUS_HAVE_DDS
#include "hil/bus/dds_transport.h"
#endif

namespace rapr::bus {

BusSpec ParseBusSpec(const std::string& text) {
  const auto colon = text.find(':');
  if (colon == std::string::npos)
    throw BusError("bus '" + text +
                   "': expected <kind>:<name> with kind inproc, socketcan or dds "
                   "(e.g. socketcan:vcan0)");
  const std::string kind = text.substr(0, colon);
  std::string rest = text.substr(colon + 1);
  BusSpec s;
  if (kind == "inproc") {
    s.kind = BusSpec::Kind::kInProcess;
  } else if (kind == "socketcan" || kind == "can") {
    s.kind = BusSpec::Kind::kSocketCan;
  } else if (kind == "dds") {
    s.kind = BusSpec::Kind::kDds;
    const auto q = rest.find('?');
    if (q != std::string::npos) {
      std::string params = rest.substr(q + 1);
      rest = rest.substr(0, q);
      size_t pos = 0;
      while (pos <= params.size()) {
        const auto amp = params.find('&', pos);
        const std::string kv =
            params.substr(pos, amp == std::string::npos ? std::string::npos : amp - pos);
        const auto eq = kv.find('=');
        const std::string k = kv.substr(0, eq),
                          v = eq == std::string::npos ? "" : kv.substr(eq + 1);
        if (k == "domain") {
          char* end = nullptr;
          const long d = std::strtol(v.c_str(), &end, 10);
          if (v.empty() || *end != '\0' || d < 0 || d > 232)
            throw BusError("bus '" + text + "': domain '" + v + "' is not an integer in 0..232");
          s.dds.domain_id = static_cast<uint32_t>(d);
        } else if (k == "partition") {
          if (v.empty()) throw BusError("bus '" + text + "': empty partition");
          s.dds.partition = v;
        } else if (k == "framespersample") {
          char* end = nullptr;
          const long n = std::strtol(v.c_str(), &end, 10);
          if (v.empty() || *end != '\0' || n < 1 || n > 64)
            throw BusError("bus '" + text + "': framespersample '" + v +
                           "' is not an integer in 1..64");
          s.dds.frames_per_sample = static_cast<uint32_t>(n);
        } else if (k == "recvprio") {
          char* end = nullptr;
          const long n = std::strtol(v.c_str(), &end, 10);
          if (v.empty() || *end != '\0' || n < 0 || n > 99)
            throw BusError("bus '" + text + "': recvprio '" + v + "' is not an integer in 0..99");
          s.dds.recv_priority = static_cast<int>(n);
        } else if (k == "spinus") {
          char* end = nullptr;
          const long n = std::strtol(v.c_str(), &end, 10);
          if (v.empty() || *end != '\0' || n < 0 || n > 2000)
            throw BusError("bus '" + text + "': spinus '" + v + "' is not an integer in 0..2000");
          s.dds.spin_us = static_cast<uint32_t>(n);
        } else if (k == "writebatch") {
          if (v != "0" && v != "1")
            throw BusError("bus '" + text + "': writebatch '" + v + "' is not 0 or 1");
          s.dds.write_batch = v == "1";
        } else {
          throw BusError("bus '" + text + "': unknown parameter '" + k +
                         "' (domain, partition, framespersample, writebatch, recvprio, spinus)");
        }
        if (amp == std::string::npos) break;
        pos = amp + 1;
      }
    }
  } else {
    throw BusError("bus '" + text + "': unknown transport '" + kind + "' (inproc, socketcan, dds)");
  }
  if (rest.empty()) throw BusError("bus '" + text + "': empty bus/interface name");
  s.bus = rest;
  return s;
}

std::string ToString(const BusSpec& s) {
  switch (s.kind) {
    case BusSpec::Kind::kInProcess:
      return "inproc:" + s.bus;
    case BusSpec::Kind::kSocketCan:
      return "socketcan:" + s.bus;
    case BusSpec::Kind::kDds:
      return "dds:" + s.bus + "?domain=" + std::to_string(s.dds.domain_id) +
             "&partition=" + s.dds.partition +
             (s.dds.frames_per_sample == 64
                  ? ""
                  : "&framespersample=" + std::to_string(s.dds.frames_per_sample)) +
             (s.dds.write_batch ? "&writebatch=1" : "") +
             (s.dds.recv_priority ? "&recvprio=" + std::to_string(s.dds.recv_priority) : "") +
             (s.dds.spin_us ? "&spinus=" + std::to_string(s.dds.spin_us) : "");
  }
  return "?";
}

InProcessBus& InProcessHub::Get(const std::string& name) {
  auto& p = buses_[name];
  if (!p) p = std::make_unique<InProcessBus>(name, options_);
  return *p;
}

std::unique_ptr<Transport> MakeTransport(const BusSpec& spec, const std::string& node,
                                         ReceiveConfig rx, InProcessHub* hub) {
  switch (spec.kind) {
    case BusSpec::Kind::kInProcess:
      if (!hub)
        throw BusError("bus '" + ToString(spec) + "': an in-process bus needs an InProcessHub");
      return std::make_unique<InProcessTransport>(hub->Get(spec.bus), node, std::move(rx));
    case BusSpec::Kind::kSocketCan:
      return std::make_unique<SocketCanTransport>(spec.bus, std::move(rx));
    case BusSpec::Kind::kDds:
#ifdef RAPR_BUS_HAVE_DDS
      return std::make_unique<DdsTransport>(spec.bus, node, std::move(rx), spec.dds);
#else
      throw BusError("bus '" + ToString(spec) +
                     "': this build has no DDS transport (RAPR_WITH_DDS=OFF)");
#endif
  }
  throw BusError("bus: bad kind");
}

bool HaveDds() noexcept {
#ifdef RAPR_BUS_HAVE_DDS
  return true;
#else
  return false;
#endif
}

}  // namespace rapr::bus
