// CiA 402 state machine: every transition 0..16 with its statusword.
#include <catch2/catch.hpp>

#include <random>

#include "drives/cia402/state_machine.h"

using namespace rapr::cia402;

namespace {
StepResult Go(StateMachine& m, uint16_t cw, int16_t qs = kQsQuickStopRamp, bool fault = false,
              bool cleared = true, bool qs_done = false) {
  return m.Step(cw, qs, fault, cleared, qs_done, true);
}
}  // namespace

TEST_CASE("statusword values of the states", "[cia402]") {
  CHECK(StateBits(State::kNotReadyToSwitchOn) == 0x0000);
  CHECK(StateBits(State::kSwitchOnDisabled) == 0x0040);
  CHECK(StateBits(State::kReadyToSwitchOn) == 0x0021);
  CHECK(StateBits(State::kSwitchedOn) == 0x0023);
  CHECK(StateBits(State::kOperationEnabled) == 0x0027);
  CHECK(StateBits(State::kQuickStopActive) == 0x0007);
  CHECK(StateBits(State::kFaultReactionActive) == 0x000F);
  CHECK(StateBits(State::kFault) == 0x0008);
  for (State s : {State::kNotReadyToSwitchOn, State::kSwitchOnDisabled, State::kReadyToSwitchOn,
                  State::kSwitchedOn, State::kOperationEnabled, State::kQuickStopActive,
                  State::kFaultReactionActive, State::kFault})
    CHECK(StateFromStatusword(StateBits(s) | 0x0610) == s);
}

TEST_CASE("controlword decoding", "[cia402]") {
  CHECK(DecodeCommand(0x06) == Command::kShutdown);
  CHECK(DecodeCommand(0x07) == Command::kSwitchOn);
  CHECK(DecodeCommand(0x0F) == Command::kSwitchOnEnable);
  CHECK(DecodeCommand(0x00) == Command::kDisableVoltage);
  CHECK(DecodeCommand(0x0D) == Command::kDisableVoltage);
  CHECK(DecodeCommand(0x02) == Command::kQuickStop);
  CHECK(DecodeCommand(0x0B) == Command::kQuickStop);
}

TEST_CASE("transitions 0..16", "[cia402]") {
  StateMachine m;
  m.PowerOn();  // 0
  CHECK(m.state() == State::kNotReadyToSwitchOn);
  CHECK(Go(m, 0).transition == 1);
  CHECK(m.state() == State::kSwitchOnDisabled);
  CHECK(Go(m, 0x06).transition == 2);
  CHECK(Go(m, 0x07).transition == 3);
  CHECK(m.state() == State::kSwitchedOn);
  CHECK(Go(m, 0x0F).transition == 4);
  CHECK(m.state() == State::kOperationEnabled);
  CHECK(Go(m, 0x07).transition == 5);
  CHECK(Go(m, 0x06).transition == 6);
  CHECK(m.state() == State::kReadyToSwitchOn);
  CHECK(Go(m, 0x00).transition == 7);
  CHECK(m.state() == State::kSwitchOnDisabled);
  Go(m, 0x06);
  CHECK(Go(m, 0x0F).transition == 4);  // 3 + 4 at once
  CHECK(Go(m, 0x06).transition == 8);
  CHECK(m.state() == State::kReadyToSwitchOn);
  Go(m, 0x0F);
  CHECK(Go(m, 0x00).transition == 9);
  CHECK(m.state() == State::kSwitchOnDisabled);
  Go(m, 0x06);
  Go(m, 0x07);
  CHECK(Go(m, 0x02).transition == 10);
  CHECK(m.state() == State::kSwitchOnDisabled);
  Go(m, 0x06);
  Go(m, 0x0F);
  CHECK(Go(m, 0x02).transition == 11);
  CHECK(m.state() == State::kQuickStopActive);
  CHECK(Go(m, 0x02).transition == -1);  // still ramping
  CHECK(Go(m, 0x02, kQsQuickStopRamp, false, true, true).transition == 12);
  CHECK(m.state() == State::kSwitchOnDisabled);
  Go(m, 0x06);
  Go(m, 0x0F);
  CHECK(Go(m, 0x0F, kQsQuickStopRamp, true).transition == 13);
  CHECK(m.state() == State::kFaultReactionActive);
  CHECK(Go(m, 0x0F).transition == 14);
  CHECK(m.state() == State::kFault);
  CHECK(Go(m, 0x0F).transition == -1);
  CHECK(Go(m, 0x80, kQsQuickStopRamp, false, false).transition == -1);  // cause still present
  CHECK(Go(m, 0x80).transition == -1);                                  // no rising edge
  Go(m, 0x00);
  CHECK(Go(m, 0x80).transition == 15);
  CHECK(m.state() == State::kSwitchOnDisabled);
  // 16: quick stop option 6 stays in Quick stop active, then enable operation.
  Go(m, 0x06);
  Go(m, 0x0F);
  CHECK(Go(m, 0x02, kQsQuickStopStay).transition == 11);
  CHECK(Go(m, 0x02, kQsQuickStopStay, false, true, true).transition == -1);
  CHECK(Go(m, 0x0F, kQsQuickStopStay).transition == 16);
  CHECK(m.state() == State::kOperationEnabled);
  // Disable voltage in Quick stop active -> 12.
  Go(m, 0x02, kQsQuickStopStay);
  CHECK(Go(m, 0x00, kQsQuickStopStay).transition == 12);
}

TEST_CASE("fault from every state but Fault and Not ready", "[cia402]") {
  for (uint16_t cw : {0x00, 0x06, 0x07, 0x0F}) {
    StateMachine m;
    m.PowerOn();
    Go(m, 0);
    if (cw >= 0x06) Go(m, 0x06);
    if (cw >= 0x07) Go(m, 0x07);
    if (cw >= 0x0F) Go(m, 0x0F);
    CHECK(Go(m, cw, kQsQuickStopRamp, true).transition == 13);
  }
}

TEST_CASE("Step's shortcut for repeated inputs changes nothing (against StepUncached)",
          "[cia402]") {
  // Random input sequences in which every input is often repeated (as on the bus at 2 kHz): the
  // shortcut machine and the one always evaluating must agree in every step.
  std::mt19937 rng(402);
  const uint16_t kCw[] = {0x0000, 0x0002, 0x0006, 0x0007, 0x000F, 0x0080, 0x0086, 0x008F, 0x000B};
  const int16_t kQs[] = {0, 1, 2, 5, 6};
  int transitions = 0;
  for (int run = 0; run < 200; ++run) {
    StateMachine a, b;
    a.PowerOn();
    b.PowerOn();
    uint16_t cw = 0;
    int16_t qs = 2;
    bool fault = false, cleared = true, qs_done = false, fra_done = false;
    for (int i = 0; i < 400; ++i) {
      const unsigned change = rng() % 16;  // most steps repeat the last inputs
      if (change == 0) cw = kCw[rng() % (sizeof kCw / sizeof kCw[0])];
      if (change == 1) qs = kQs[rng() % 5];
      if (change == 2) fault = !fault;
      if (change == 3) cleared = !cleared;
      if (change == 4) qs_done = !qs_done;
      if (change == 5) fra_done = !fra_done;
      if (change == 6 && (rng() % 8) == 0) {  // an occasional power-on of both
        a.PowerOn();
        b.PowerOn();
      }
      const StepResult ra = a.Step(cw, qs, fault, cleared, qs_done, fra_done);
      const StepResult rb = b.StepUncached(cw, qs, fault, cleared, qs_done, fra_done);
      INFO("run " << run << " step " << i);
      REQUIRE(ra.transition == rb.transition);
      REQUIRE(ra.state == rb.state);
      REQUIRE(a.state() == b.state());
      transitions += ra.transition >= 0;
    }
  }
  CHECK(transitions > 1000);  // the sequences went through the machine, not around it
}
