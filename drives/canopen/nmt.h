// NMT slave (CiA 301 §7.2.8): module control commands on COB-ID 0x000 and the boot-up message.
#pragma once

#include <cstdint>

#include "drives/canopen/cob_id.h"

namespace rapr::canopen {

/// NMT states; the values are those a heartbeat carries.
enum class NmtState : uint8_t {
  kInitialising = 0x00,
  kStopped = 0x04,
  kOperational = 0x05,
  kPreOperational = 0x7F,
};

/// NMT module control command specifiers (byte 0 of a COB-ID 0x000 frame).
enum class NmtCommand : uint8_t {
  kStart = 0x01,
  kStop = 0x02,
  kEnterPreOperational = 0x80,
  kResetNode = 0x81,
  kResetCommunication = 0x82,
};

const char* NmtStateName(NmtState s) noexcept;

/// Builds an NMT command frame for `node_id` (0 = all nodes).
Frame MakeNmtFrame(NmtCommand cmd, uint8_t node_id) noexcept;

/// The NMT state of one node. A reset request is reported to the owner, which re-initialises its OD
/// and then calls Boot().
class NmtSlave {
 public:
  enum class ResetRequest : uint8_t { kNone, kNode, kCommunication };

  explicit NmtSlave(uint8_t node_id) noexcept : node_id_(node_id) {}

  /// Handles a COB-ID 0x000 frame. Wrong length, unknown command or another node's ID: ignored and
  /// counted in ignored_frames().
  ResetRequest OnFrame(const Frame& f) noexcept;
  /// Initialising -> sends the boot-up frame (0x700+n, one byte 0x00) -> pre-operational.
  void Boot(FrameSink& tx) noexcept;
  /// Power-on: back to Initialising.
  void PowerOn() noexcept { state_ = NmtState::kInitialising; }

  NmtState state() const noexcept { return state_; }
  uint8_t node_id() const noexcept { return node_id_; }
  uint32_t ignored_frames() const noexcept { return ignored_; }

 private:
  uint8_t node_id_;
  NmtState state_ = NmtState::kInitialising;
  uint32_t ignored_ = 0;
};

}  // namespace rapr::canopen
