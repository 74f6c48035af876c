// The bench's bus configuration file (scenes/buses/*.yaml): which buses exist, their transport and
// interface, nominal and data bit rates, CAN FD or classic, and which drives (CANopen node ids) sit
// on each. Validated like the robot file: errors name the file, the key path and the line.
//
//   buses:
//     - name: leg0
//       transport: socketcan        # socketcan | dds | inproc
//       interface: vcan0            # socketcan: the netdev; dds/inproc: the bus name (default:
//       name) nominal_bitrate_bps: 1000000 data_bitrate_bps: 8000000   # CAN FD data phase (ignored
//       for classic) fd: true                    # CAN FD (false: classic CAN, PDOs of at most 8
//       bytes) brs: true                   # bit-rate switch in the data phase nodes: [1, 2, 3]
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "hil/bus/can_timing.h"

namespace rapr::bus {

struct BusConfigEntry {
  BusTopology topology;        ///< name, rates, fd/brs, nodes (what the timing model needs)
  std::string transport;       ///< socketcan | dds | inproc
  std::string interface_name;  ///< socketcan netdev, or the dds/inproc bus name
  /// The --bus spec the transports take (ParseBusSpec): "socketcan:vcan0", "dds:leg0", ...
  std::string Spec() const { return transport + ":" + interface_name; }
};

struct BusConfig {
  std::string file;
  std::vector<BusConfigEntry> buses;
  /// True when the nodes are 1..N in order, split evenly over the buses (what the split processes'
  /// router supports today).
  bool EvenlySplitInOrder() const;
};

class BusConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// @throws BusConfigError on a missing file, malformed YAML, an unknown or missing key, a wrong
/// type,
///         a non-positive bit rate, an unknown transport, a node id outside 1..127 or on two buses.
BusConfig LoadBusConfig(const std::string& path);

}  // namespace rapr::bus
