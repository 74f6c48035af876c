// libFuzzer target: random frames and calls into the CANopen decoders, the SDO server (through the
// emulated node), the 402 state machine, the node's cyclic path and the master. Invariants checked:
// no crash/UB (UBSan in trap mode), the statusword always encodes the machine's state, the applied
// torque is finite and within the peak, and the node keeps answering SDO after any input.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "drives/canopen/emcy.h"
#include "drives/canopen/heartbeat.h"
#include "drives/canopen/memory_bus.h"
#include "drives/canopen/sdo_client.h"
#include "drives/cia402/state_machine.h"
#include "drives/master/master.h"
#include "drives/sgd7s/sgd7s_node.h"

using namespace rapr::canopen;
using namespace rapr::drives;
namespace cia402 = rapr::cia402;

namespace {

struct Reader {
  const uint8_t* p;
  size_t n;
  uint8_t u8() { return n ? (--n, *p++) : 0; }
  uint16_t u16() { return static_cast<uint16_t>(u8() | (u8() << 8)); }
  uint32_t u32() { return u16() | (static_cast<uint32_t>(u16()) << 16); }
  double f64() {
    uint64_t v = u32() | (static_cast<uint64_t>(u32()) << 32);
    double d;
    std::memcpy(&d, &v, 8);
    return d;
  }
};

struct Sink final : FrameSink {
  uint32_t count = 0;
  Frame last;
  bool Send(const Frame& f) noexcept override {
    if (!IsValidLength(f.len, f.is_fd())) __builtin_trap();  // we never send a malformed frame
    ++count;
    last = f;
    return true;
  }
};

#define FUZZ_CHECK(c)           \
  do {                          \
    if (!(c)) __builtin_trap(); \
  } while (0)

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static Sgd7sNode node(5, Sgd7sConfig{});
  static Master master(DefaultRobotMasterConfig());
  static Sink sink;
  node.PowerOn();
  Sink boot;
  master.Start(boot);
  Reader r{data, size};
  cia402::StateMachine sm;
  sm.PowerOn();
  int ops = 0;
  while (r.n > 0 && ops++ < 512) {
    switch (r.u8() % 8) {
      case 0:
      case 1: {  // a frame to the node (and the decoders)
        Frame f;
        f.can_id = r.u16();
        if (r.u8() & 1) f.can_id |= 0x80000000u;
        f.flags = r.u8() & 0x07;
        f.len = r.u8() % 65;
        for (uint8_t i = 0; i < f.len; ++i) f.data[i] = r.u8();
        if ((ops & 3) == 0) f.can_id = (f.can_id & ~0x7Fu) | 5;  // aim at node 5 more often
        node.OnFrame(f, sink);
        master.OnFrame(f, sink);
        EmcyMessage m;
        DecodeEmcy(f, &m);
        uint8_t id;
        NmtState st;
        DecodeHeartbeat(f, &id, &st);
        break;
      }
      case 2: {  // an SDO request to node 5
        uint8_t d[8];
        for (auto& b : d) b = r.u8();
        node.OnFrame(MakeFrame(0x605, d, 8), sink);
        break;
      }
      case 3: {  // a cycle
        uint32_t us = r.u16();
        node.Process(us, sink);
        node.SendSyncTpdos(sink);
        master.BeginCycle(us % 2000, sink);
        master.EndCycle();
        double t = node.applied_torque_Nm();
        FUZZ_CHECK(std::isfinite(t) && std::fabs(t) <= 15.0 + 1e-9);
        FUZZ_CHECK(cia402::StateFromStatusword(node.statusword()) == node.state());
        break;
      }
      case 4:
        node.SamplePlant(r.f64(), r.f64());
        break;
      case 5: {  // the bare state machine
        uint16_t cw = r.u16();
        uint8_t flags = r.u8();
        cia402::StepResult s = sm.Step(cw, static_cast<int16_t>(r.u16() % 8), flags & 1, flags & 2,
                                       flags & 4, flags & 8);
        FUZZ_CHECK(s.transition >= -1 && s.transition <= 16);
        FUZZ_CHECK(cia402::StateFromStatusword(cia402::StateBits(sm.state())) == sm.state());
        break;
      }
      case 6: {  // master commands
        double tq[16];
        for (int i = 0; i < 9; ++i) tq[i] = r.f64();
        master.SetCommand(tq, r.u8() & 1);
        if (r.u8() == 0xA5) master.RequestShutdown();
        break;
      }
      case 7:
        node.InjectFault(r.u16());
        break;
    }
  }
  // After anything: the node either is in NMT stopped/initialising or answers an SDO upload.
  node.Process(500, sink);
  if (node.nmt_state() == NmtState::kPreOperational || node.nmt_state() == NmtState::kOperational) {
    uint8_t up[8] = {0x40, 0x00, 0x10, 0x00};
    uint32_t before = sink.count;
    node.OnFrame(MakeFrame(0x605, up, 8), sink);
    // A segmented transfer in progress is ended by the new initiate; the answer is the device type.
    FUZZ_CHECK(sink.count == before + 1 && sink.last.cob_id() == 0x585 &&
               GetU32(sink.last.data + 4) == 0x00020192);
  }
  return 0;
}
