#include "drives/cia402/state_machine.h"

namespace rapr::cia402 {

const char* StateName(State s) noexcept {
  switch (s) {
    case State::kNotReadyToSwitchOn:
      return "Not ready to switch on";
    case State::kSwitchOnDisabled:
      return "Switch on disabled";
    case State::kReadyToSwitchOn:
      return "Ready to switch on";
    case State::kSwitchedOn:
      return "Switched on";
    case State::kOperationEnabled:
      return "Operation enabled";
    case State::kQuickStopActive:
      return "Quick stop active";
    case State::kFaultReactionActive:
      return "Fault reaction active";
    case State::kFault:
      return "Fault";
  }
  return "?";
}

Command DecodeCommand(uint16_t cw) noexcept {
  if ((cw & 0x0002) == 0) return Command::kDisableVoltage;       // xxxx xx0x
  if ((cw & 0x0006) == 0x0002) return Command::kQuickStop;       // xxxx x01x
  if ((cw & 0x0007) == 0x0006) return Command::kShutdown;        // xxxx x110
  if ((cw & 0x000F) == 0x0007) return Command::kSwitchOn;        // xxxx 0111 (= disable op.)
  if ((cw & 0x000F) == 0x000F) return Command::kSwitchOnEnable;  // xxxx 1111
  return Command::kNone;
}

State StateFromStatusword(uint16_t sw) noexcept {
  if ((sw & 0x004F) == 0x0000) return State::kNotReadyToSwitchOn;
  if ((sw & 0x004F) == 0x0040) return State::kSwitchOnDisabled;
  if ((sw & 0x006F) == 0x0021) return State::kReadyToSwitchOn;
  if ((sw & 0x006F) == 0x0023) return State::kSwitchedOn;
  if ((sw & 0x006F) == 0x0027) return State::kOperationEnabled;
  if ((sw & 0x006F) == 0x0007) return State::kQuickStopActive;
  if ((sw & 0x004F) == 0x000F) return State::kFaultReactionActive;
  if ((sw & 0x004F) == 0x0008) return State::kFault;
  return State::kNotReadyToSwitchOn;
}

bool IsValidQuickStopOption(int16_t v) noexcept {
  return v == kQsDisable || v == kQsSlowDown || v == kQsQuickStopRamp || v == kQsSlowDownStay ||
         v == kQsQuickStopStay;
}

void StateMachine::PowerOn() noexcept {
  state_ = State::kNotReadyToSwitchOn;  // transition 0
  idle_key_ = 0;
  prev_cw_ = 0;
  self_test_done_ = false;
}

StepResult StateMachine::StepUncached(uint16_t cw, int16_t qs_option, bool fault, bool fault_cleared,
                              bool quick_stop_done, bool fault_reaction_done) noexcept {
  idle_key_ = 0;
  StepResult r;
  bool reset_edge = (cw & kCwFaultReset) && !(prev_cw_ & kCwFaultReset);
  prev_cw_ = cw;
  Command c = DecodeCommand(cw);
  auto go = [&](State s, int t) {
    state_ = s;
    r.transition = t;
  };
  if (fault && state_ != State::kFault && state_ != State::kFaultReactionActive &&
      state_ != State::kNotReadyToSwitchOn) {
    go(State::kFaultReactionActive, 13);
    r.state = state_;
    return r;
  }
  // While bit 7 is set the device-control commands are ignored (CiA 402: fault reset has priority).
  bool reset_held = (cw & kCwFaultReset) != 0;
  switch (state_) {
    case State::kNotReadyToSwitchOn:
      go(State::kSwitchOnDisabled, 1);  // self-test done, automatic
      break;
    case State::kSwitchOnDisabled:
      if (!reset_held && c == Command::kShutdown) go(State::kReadyToSwitchOn, 2);
      break;
    case State::kReadyToSwitchOn:
      if (reset_held) break;
      if (c == Command::kSwitchOn)
        go(State::kSwitchedOn, 3);
      else if (c == Command::kSwitchOnEnable)
        go(State::kOperationEnabled, 4);  // 3 + 4
      else if (c == Command::kDisableVoltage || c == Command::kQuickStop)
        go(State::kSwitchOnDisabled, 7);
      break;
    case State::kSwitchedOn:
      if (reset_held) break;
      if (c == Command::kSwitchOnEnable)
        go(State::kOperationEnabled, 4);
      else if (c == Command::kShutdown)
        go(State::kReadyToSwitchOn, 6);
      else if (c == Command::kDisableVoltage || c == Command::kQuickStop)
        go(State::kSwitchOnDisabled, 10);
      break;
    case State::kOperationEnabled:
      if (reset_held) break;
      if (c == Command::kSwitchOn)
        go(State::kSwitchedOn, 5);  // disable operation
      else if (c == Command::kShutdown)
        go(State::kReadyToSwitchOn, 8);
      else if (c == Command::kDisableVoltage)
        go(State::kSwitchOnDisabled, 9);
      else if (c == Command::kQuickStop)
        go(State::kQuickStopActive, 11);
      break;
    case State::kQuickStopActive:
      if (c == Command::kDisableVoltage) {
        go(State::kSwitchOnDisabled, 12);
      } else if (qs_option <= 4) {
        if (quick_stop_done) go(State::kSwitchOnDisabled, 12);
      } else if (c == Command::kSwitchOnEnable && !reset_held) {
        go(State::kOperationEnabled, 16);
      }
      break;
    case State::kFaultReactionActive:
      if (fault_reaction_done) go(State::kFault, 14);
      break;
    case State::kFault:
      if (reset_edge && fault_cleared) go(State::kSwitchOnDisabled, 15);
      break;
  }
  r.state = state_;
  return r;
}

}  // namespace rapr::cia402
