// CiA 306 electronic data sheet (EDS, INI format) generated from a node's object dictionary.
#pragma once

#include <string>

#include "drives/canopen/od.h"
#include "drives/sgd7s/sgd7s_node.h"

namespace rapr::drives {

/// The EDS text of `od` (deterministic: fixed file dates, so the committed file can be compared).
/// Entries flagged node_id_relative get "$NODEID+0x..." defaults relative to `node_id`.
/// `profile` names the file (sgd7s-emulated[-classic].eds) and states the frame format: CiA 306
/// (EDS 4.0) has no keyword for CAN FD, so [DeviceInfo] gives the nominal bit rate (BaudRate_1000)
/// and [Comments] the FD or classic frame format the default PDOs need (a documented deviation).
std::string WriteEds(const canopen::ObjectDictionary& od, uint8_t node_id,
                     const DriveIdentity& identity, PdoProfile profile = PdoProfile::kFd);
/// The EDS of the emulated SGD7S with the default configuration and the PDO profile's maps.
std::string Sgd7sEds(PdoProfile profile = PdoProfile::kFd);

}  // namespace rapr::drives
