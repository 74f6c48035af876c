#include "hil/bus/transport.h"

#include <cstdio>
#include <cstring>

namespace rapr::bus {

bool Accepts(const ReceiveConfig& rc, const Frame& f) noexcept {
  if (f.can_id & kCanErrFlag) return (f.can_id & rc.error_mask & kCanErrMask) != 0;
  if (rc.filters.empty()) return true;
  for (const Filter& flt : rc.filters) {
    if (Matches(flt, f.can_id)) return true;
  }
  return false;
}

namespace {
// Matches an 11-bit data frame (not EFF, not RTR) with the given COB-ID exactly.
constexpr uint32_t kExact = kCanEffFlag | kCanRtrFlag | 0x7FFu;
// Matches an 11-bit data frame whose function code (bits 7..10) is `code`, any node.
constexpr uint32_t kFunction = kCanEffFlag | kCanRtrFlag | 0x780u;
}  // namespace

std::vector<Filter> DriveNodeFilters(uint8_t node_id) {
  if (node_id < 1 || node_id > 127)
    throw BusError("DriveNodeFilters: node id " + std::to_string(node_id) + " is outside 1..127");
  return {
      {0x000u, kExact},            // NMT
      {0x080u, kExact},            // SYNC
      {0x200u + node_id, kExact},  // RPDO1
      {0x300u + node_id, kExact},  // RPDO2
      {0x400u + node_id, kExact},  // RPDO3
      {0x500u + node_id, kExact},  // RPDO4
      {0x600u + node_id, kExact},  // SDO request (client -> server)
  };
}

std::vector<Filter> MasterFilters() {
  return {
      {0x080u, kFunction},  // EMCY 0x081..0x0FF (0x080 SYNC also passes; the master sent it)
      {0x180u, kFunction},  // TPDO1
      {0x280u, kFunction},  // TPDO2
      {0x380u, kFunction},  // TPDO3
      {0x480u, kFunction},  // TPDO4
      {0x580u, kFunction},  // SDO response (server -> client)
      {0x700u, kFunction},  // heartbeat / boot-up
  };
}

void Transport::SetLastError(const char* what, int err) noexcept {
  char buf[96];
  const char* msg = strerror_r(err, buf, sizeof buf);  // GNU variant: returns the message
  std::snprintf(last_error_, sizeof last_error_, "%s: %s: %s", name_.c_str(), what, msg);
}

}  // namespace rapr::bus
