// "--bus" strings and the factory that turns one into a transport endpoint, so `rapr plant --bus
// ...`, `rapr controller --bus ...` and `rapr run` can pick a transport per bus without knowing the
// classes.
#pragma once

#include <map>
#include <memory>
#include <string>

#include "hil/bus/dds_qos.h"
#include "hil/bus/inproc_transport.h"
#include "hil/bus/transport.h"

namespace rapr::bus {

/// A bus as named on the command line:
///   inproc:<bus>                          in-process bus <bus> (default)
///   socketcan:<ifname>  (or can:<ifname>)  SocketCAN interface, e.g. socketcan:vcan0
///   dds:<bus>[?domain=<n>][&partition=<p>] Cyclone DDS topic rt/rapr/<bus>/can_frames
struct BusSpec {
  enum class Kind { kInProcess, kSocketCan, kDds };
  Kind kind = Kind::kInProcess;
  std::string bus;  ///< bus name (inproc, dds) or interface name (socketcan)
  DdsOptions dds;   ///< kDds only
};

/// @throws BusError naming the string and what is wrong (unknown kind, empty name, bad domain).
BusSpec ParseBusSpec(const std::string& text);
std::string ToString(const BusSpec& spec);

/// In-process buses by name, created on first use; must outlive the endpoints made from it.
class InProcessHub {
 public:
  explicit InProcessHub(InProcessBus::Options options = {}) : options_(options) {}
  InProcessBus& Get(const std::string& name);

 private:
  InProcessBus::Options options_;
  std::map<std::string, std::unique_ptr<InProcessBus>> buses_;
};

/// A (not yet opened) endpoint called `node` on the bus `spec`. `hub` is needed for kInProcess.
/// @throws BusError (no hub for inproc; DDS not built in).
std::unique_ptr<Transport> MakeTransport(const BusSpec& spec, const std::string& node,
                                         ReceiveConfig rx, InProcessHub* hub);

/// True when the library was built with the Cyclone DDS transport.
bool HaveDds() noexcept;

}  // namespace rapr::bus
