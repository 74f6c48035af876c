// A session observer that counts the heap allocations between two consecutive ticks of a phase
// (the whole tick: the loop, the plugin's tick inside mj_step, the drives, ControllerHalf, the log
// writer, the metrics, any fault injection). `worst` is the largest count over `intervals`.
#pragma once

#include <algorithm>
#include <cstdint>

#include "hil/sim/session.h"
#include "tests/common/alloc_counter.h"

namespace rapr::sim::test {

struct AllocationProbe final : SessionObserver {
  rapr::test::AllocationCounter counter;
  bool armed = false;
  uint64_t worst = 0, intervals = 0;
  void OnPhaseBegin(Session&, size_t) override { armed = false; }
  void OnTick(Session&, const TickRow&) noexcept override {
    if (armed) {
      worst = std::max(worst, counter.count());
      ++intervals;
    }
    counter.reset();
    armed = true;
  }
};

}  // namespace rapr::sim::test
