#include "drives/canopen/nmt.h"

namespace rapr::canopen {

const char* NmtStateName(NmtState s) noexcept {
  switch (s) {
    case NmtState::kInitialising:
      return "initialising";
    case NmtState::kStopped:
      return "stopped";
    case NmtState::kOperational:
      return "operational";
    case NmtState::kPreOperational:
      return "pre-operational";
  }
  return "unknown";
}

Frame MakeNmtFrame(NmtCommand cmd, uint8_t node_id) noexcept {
  uint8_t d[2] = {static_cast<uint8_t>(cmd), node_id};
  return MakeFrame(0x000, d, 2);
}

NmtSlave::ResetRequest NmtSlave::OnFrame(const Frame& f) noexcept {
  if (f.len != 2 || f.is_rtr() || (f.data[1] != 0 && f.data[1] != node_id_)) {
    ++ignored_;
    return ResetRequest::kNone;
  }
  if (state_ == NmtState::kInitialising) {
    ++ignored_;
    return ResetRequest::kNone;
  }
  switch (static_cast<NmtCommand>(f.data[0])) {
    case NmtCommand::kStart:
      state_ = NmtState::kOperational;
      return ResetRequest::kNone;
    case NmtCommand::kStop:
      state_ = NmtState::kStopped;
      return ResetRequest::kNone;
    case NmtCommand::kEnterPreOperational:
      state_ = NmtState::kPreOperational;
      return ResetRequest::kNone;
    case NmtCommand::kResetNode:
      state_ = NmtState::kInitialising;
      return ResetRequest::kNode;
    case NmtCommand::kResetCommunication:
      state_ = NmtState::kInitialising;
      return ResetRequest::kCommunication;
  }
  ++ignored_;
  return ResetRequest::kNone;
}

void NmtSlave::Boot(FrameSink& tx) noexcept {
  if (state_ != NmtState::kInitialising) return;
  uint8_t d = 0x00;
  tx.Send(MakeFrame(CobId(FunctionCode::kHeartbeat, node_id_), &d, 1));
  state_ = NmtState::kPreOperational;
}

}  // namespace rapr::canopen
