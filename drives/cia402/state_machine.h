// CiA 402 drive state machine (IEC 61800-7-201 / CiA 402 part 2, §6.3): states, transitions 0..16,
// controlword 0x6040 commands and statusword 0x6041 bits. Pure logic: no I/O, no allocation.
#pragma once

#include <cstdint>

namespace rapr::cia402 {

enum class State : uint8_t {
  kNotReadyToSwitchOn,
  kSwitchOnDisabled,
  kReadyToSwitchOn,
  kSwitchedOn,
  kOperationEnabled,
  kQuickStopActive,
  kFaultReactionActive,
  kFault,
};
const char* StateName(State s) noexcept;

/// Statusword bits (0x6041).
enum Statusword : uint16_t {
  kSwReadyToSwitchOn = 1u << 0,
  kSwSwitchedOn = 1u << 1,
  kSwOperationEnabled = 1u << 2,
  kSwFault = 1u << 3,
  kSwVoltageEnabled = 1u << 4,
  kSwQuickStop = 1u << 5,  ///< 0 = quick stop active
  kSwSwitchOnDisabled = 1u << 6,
  kSwWarning = 1u << 7,
  kSwRemote = 1u << 9,
  kSwTargetReached = 1u << 10,
  kSwInternalLimit = 1u << 11,
  kSwOpMode12 = 1u << 12,  ///< CSx: drive follows the command value
  kSwOpMode13 = 1u << 13,  ///< CSP: following error
};

/// Controlword bits (0x6040) and the device-control commands.
enum Controlword : uint16_t {
  kCwSwitchOn = 1u << 0,
  kCwEnableVoltage = 1u << 1,
  kCwQuickStop = 1u << 2,  ///< 0 = quick stop
  kCwEnableOperation = 1u << 3,
  kCwFaultReset = 1u << 7,
  kCwHalt = 1u << 8,
  kCmdShutdown = 0x0006,
  kCmdSwitchOn = 0x0007,
  kCmdEnableOperation = 0x000F,
  kCmdDisableVoltage = 0x0000,
  kCmdQuickStop = 0x0002,
  kCmdDisableOperation = 0x0007,
  kCmdFaultReset = 0x0080,
};

/// Device-control command decoded from a controlword (fault reset is handled as an edge
/// separately).
enum class Command : uint8_t {
  kNone,
  kShutdown,
  kSwitchOn,
  kSwitchOnEnable,  ///< switch on + enable operation (0x0F): transitions 3+4 in Ready to switch on
  kDisableVoltage,
  kQuickStop,
  kDisableOperation,
  kEnableOperation,
};
Command DecodeCommand(uint16_t controlword) noexcept;

/// The state bits of the statusword (bits 0,1,2,3,5,6), as the table of CiA 402 gives them.
inline uint16_t StateBits(State s) noexcept {
  constexpr uint16_t kBits[8] = {0x0000, 0x0040, 0x0021, 0x0023, 0x0027, 0x0007, 0x000F, 0x0008};
  const unsigned i = static_cast<unsigned>(s);
  return i < 8 ? kBits[i] : 0;
}
/// The state a statusword encodes (mask per CiA 402); kNotReadyToSwitchOn when unrecognised.
State StateFromStatusword(uint16_t sw) noexcept;

/// Quick stop option codes (0x605A) this drive supports.
enum QuickStopOption : int16_t {
  kQsDisable = 0,        ///< disable drive function (torque off) -> Switch on disabled
  kQsSlowDown = 1,       ///< slow-down ramp, then Switch on disabled
  kQsQuickStopRamp = 2,  ///< quick-stop ramp, then Switch on disabled (default)
  kQsSlowDownStay = 5,   ///< slow-down ramp, stay in Quick stop active
  kQsQuickStopStay = 6,  ///< quick-stop ramp, stay in Quick stop active
};
bool IsValidQuickStopOption(int16_t v) noexcept;

/// What happened in one step.
struct StepResult {
  int transition = -1;  ///< 0..16, -1 none
  State state = State::kNotReadyToSwitchOn;
};

class StateMachine {
 public:
  /// Power-on: transition 0 to Not ready to switch on.
  void PowerOn() noexcept;
  /// One evaluation. `fault` true raises a fault (transition 13, from any state but Fault/FRA);
  /// `fault_reaction_done` ends Fault reaction active (14); `quick_stop_done` ends Quick stop
  /// active for options 0..2 (12); `fault_cleared` allows a fault reset (15) on a rising edge of
  /// bit 7.
  ///
  /// A step with the same inputs as the last one, which made no transition, makes none either (the
  /// fault reset edge of bit 7 was consumed then): it returns at once (issue 13: the 2 kHz cycle
  /// runs in Operation enabled with an unchanged controlword nearly always).
  StepResult Step(uint16_t controlword, int16_t quick_stop_option, bool fault, bool fault_cleared,
                  bool quick_stop_done, bool fault_reaction_done) noexcept {
    const uint64_t key =
        uint64_t{controlword} | uint64_t{static_cast<uint16_t>(quick_stop_option)} << 16 |
        uint64_t{fault} << 32 | uint64_t{fault_cleared} << 33 | uint64_t{quick_stop_done} << 34 |
        uint64_t{fault_reaction_done} << 35 | uint64_t{1} << 36;  // bit 36: a key was recorded
    if (key == idle_key_) {
      StepResult r;
      r.state = state_;
      return r;
    }
    StepResult r = StepUncached(controlword, quick_stop_option, fault, fault_cleared,
                                quick_stop_done, fault_reaction_done);
    idle_key_ = r.transition < 0 ? key : 0;
    return r;
  }
  /// The same step without that shortcut (tests compare the two; forgets the recorded inputs).
  StepResult StepUncached(uint16_t controlword, int16_t quick_stop_option, bool fault,
                          bool fault_cleared, bool quick_stop_done,
                          bool fault_reaction_done) noexcept;
  State state() const noexcept { return state_; }
  /// True when the power stage is on (torque can be produced).
  bool power_enabled() const noexcept {
    return state_ == State::kOperationEnabled || state_ == State::kQuickStopActive ||
           state_ == State::kFaultReactionActive;
  }

 private:
  State state_ = State::kNotReadyToSwitchOn;
  uint64_t idle_key_ = 0;  ///< inputs of the last step when it made no transition (else 0)
  uint16_t prev_cw_ = 0;
  bool self_test_done_ = false;
};

}  // namespace rapr::cia402
