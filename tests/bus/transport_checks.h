// Checks every transport must pass, run against a pair (or trio) of endpoints on one bus.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "hil/bus/transport.h"

namespace rapr::test {

using bus::Span;
using bus::TimedFrame;
using bus::Transport;

/// A frame with COB-ID `cob`, `len` bytes, FD (with BRS) or classic, payload derived from `seq`.
TimedFrame MakeFrame(uint32_t cob, uint8_t len, bool fd, uint32_t seq);
/// True when `f` is exactly MakeFrame(cob, len, fd, seq) (time not compared); else fills `why`.
bool FrameIs(const TimedFrame& f, uint32_t cob, uint8_t len, bool fd, uint32_t seq,
             std::string* why);

/// Polls rx.Receive() into `sink` until `want` frames arrived or `timeout_ms` passed; returns the
/// count. `pump` (optional) is called between polls (e.g. to advance a modelled bus clock).
size_t ReceiveFor(Transport& rx, size_t want, int timeout_ms,
                  const std::function<void(const TimedFrame&)>& sink);

/// Sends `count` frames of mixed lengths (FD 0..64 and classic 0..8) from tx, in bursts of `burst`,
/// and checks rx gets all of them in order with the exact content. Returns a failure text or "".
std::string BulkExchange(Transport& tx, Transport& rx, uint32_t count, size_t burst,
                         int timeout_ms);

/// One 2 kHz-style cycle for nine drives: the master sends SYNC + 9 RPDO (16-byte FD), the drive
/// side receives them and answers with 9 TPDO (12-byte FD), the master receives those. Spins until
/// done or `timeout_ms`; returns frames moved (19 per cycle when complete). Allocation-free after
/// the first call.
size_t NineDriveCycle(Transport& master, Transport& drives, uint32_t cycle, int timeout_ms);

}  // namespace rapr::test
