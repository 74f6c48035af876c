// The conformance suite `rapr conform` runs against one node over the bus interface (the tester
// only sends and receives frames; it reads the node's state only through SDO, PDO, EMCY and
// heartbeat). The node is an emulated SGD7S in this process by default, or whatever answers behind a
// NodeLink (e.g. `rapr node` in another process over SocketCAN, drives/tools/marker_link.h).
#pragma once

#include <string>
#include <vector>

#include "drives/sgd7s/sgd7s_node.h"
#include "drives/tools/node_link.h"

namespace rapr::drives {

struct ConformanceCheck {
  std::string group;
  std::string name;
  bool pass = false;
  std::string detail;
  /// Not run: the node under test lacks what the check needs (the bench's simulated plant or the
  /// emulator-only fault injection, e.g. a real drive); neither passed nor failed.
  bool not_run = false;
};

struct ConformanceOptions {
  uint8_t node_id = 1;
  Sgd7sConfig node_config;  ///< the emulated node under test
  DriveIdentity expected;   ///< the identity the suite expects
  /// The node under test; nullptr = a fresh emulated node (node_config) in this process per group.
  /// With a link, each group power-cycles the node through it, the plant state (motor velocity for
  /// the overspeed check) travels with the link's steps, and a final "link" check fails when the
  /// link broke.
  NodeLink* link = nullptr;
};

/// Runs every check; returns true when every check that ran passed. Simulated time, a few seconds of CPU at most.
bool RunConformance(const ConformanceOptions& options, std::vector<ConformanceCheck>* checks);
/// The checks as a text table (only the failed ones when `failures_only`), then "N/M checks
/// passed".
std::string FormatConformanceTable(const std::vector<ConformanceCheck>& checks,
                                   bool failures_only = false);

}  // namespace rapr::drives
