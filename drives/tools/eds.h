// CiA 306 electronic data sheet (EDS, INI format) generated from a node's object dictionary.
#pragma once

#include <string>

#include "drives/canopen/od.h"
#include "drives/sgd7s/sgd7s_node.h"

namespace rapr::drives {

/// The EDS text of `od` (deterministic: fixed file dates, so the committed file can be compared).
/// Entries flagged node_id_relative get "$NODEID+0x..." defaults relative to `node_id`.
std::string WriteEds(const canopen::ObjectDictionary& od, uint8_t node_id,
                     const DriveIdentity& identity);
/// The EDS of the emulated SGD7S with the default configuration.
std::string Sgd7sEds();

}  // namespace rapr::drives
