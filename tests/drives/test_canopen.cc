// CiA 301 layer of the emulated drive: frames, OD, NMT, SDO (expedited, segmented, aborts), PDO,
// SYNC, EMCY, heartbeat.
#include <catch2/catch.hpp>

#include <cstring>
#include <string>
#include <vector>

#include "drives/canopen/emcy.h"
#include "drives/canopen/heartbeat.h"
#include "drives/canopen/od.h"
#include "drives/canopen/pdo.h"
#include "drives/tools/node_harness.h"

using namespace rapr::canopen;
using rapr::drives::NodeHarness;

TEST_CASE("frames: FD padding and default COB-IDs", "[canopen]") {
  uint8_t d[15] = {};
  Frame f = MakeFrame(0x201, d, 15);
  CHECK(f.is_fd());
  CHECK(f.len == 16);
  CHECK((f.flags & kFlagBrs) != 0);
  Frame c = MakeFrame(0x201, d, 4);
  CHECK_FALSE(c.is_fd());
  CHECK(c.len == 4);
  CHECK(DefaultTpdoCobId(0, 5) == 0x185);
  CHECK(DefaultTpdoCobId(3, 5) == 0x485);
  CHECK(DefaultRpdoCobId(1, 5) == 0x305);
  CHECK(CobId(FunctionCode::kSdoRx, 9) == 0x609);
  CHECK(CobId(FunctionCode::kHeartbeat, 9) == 0x709);
}

TEST_CASE("frames: IsValidLength's table equals FdPaddedLength", "[canopen]") {
  for (unsigned n = 0; n < 256; ++n) {
    const uint8_t len = static_cast<uint8_t>(n);
    INFO("len = " << n);
    CHECK(IsValidLength(len, false) == (len <= kClassicMaxLen));
    CHECK(IsValidLength(len, true) == (FdPaddedLength(len) == len));
  }
}

namespace {
// Captures the frames a PDO sends.
struct CaptureSink final : FrameSink {
  Frame last{};
  int count = 0;
  bool Send(const Frame& f) noexcept override {
    last = f;
    ++count;
    return true;
  }
};
// Mappable objects of every integer size, in one place so that a test can compare them all.
struct PdoObjects {
  uint8_t u8 = 0;
  uint16_t u16 = 0;
  uint32_t u32 = 0;
  uint64_t u64 = 0;
  uint16_t u16b = 0;
  uint32_t u32b = 0;
  int8_t i8 = 0;
};
void AddPdoObjects(ObjectDictionary& od, PdoObjects& o) {
  od.AddVar(0x2001, "u8", DataType::kUint8, Access::kRW, &o.u8, true);
  od.AddVar(0x2002, "u16", DataType::kUint16, Access::kRW, &o.u16, true);
  od.AddVar(0x2003, "u32", DataType::kUint32, Access::kRW, &o.u32, true);
  od.AddVar(0x2004, "u64", DataType::kUint64, Access::kRW, &o.u64, true);
  od.AddVar(0x2005, "u16b", DataType::kUint16, Access::kRW, &o.u16b, true);
  od.AddVar(0x2006, "u32b", DataType::kUint32, Access::kRW, &o.u32b, true);
  od.AddVar(0x2007, "i8", DataType::kInt8, Access::kRW, &o.i8, true);
  od.Finish();
}
}  // namespace

// The PDOs copy with one routine per mapping shape (issue 13, Pdo::CopyShape) or, for other
// shapes, the grouped or the plain loop: every way must give the bytes of the plain loop
// (Tpdo::Encode) and decode as it does, an object mapped twice included.
TEST_CASE("PDO: the copy of every mapping shape equals the plain loop", "[canopen][pdo]") {
  ObjectDictionary od;
  PdoObjects o;
  AddPdoObjects(od, o);
  const uint32_t k8 = PdoMapEntry(0x2001, 0, 8), k16 = PdoMapEntry(0x2002, 0, 16),
                 k32 = PdoMapEntry(0x2003, 0, 32), k64 = PdoMapEntry(0x2004, 0, 64),
                 k16b = PdoMapEntry(0x2005, 0, 16), k32b = PdoMapEntry(0x2006, 0, 32),
                 ki8 = PdoMapEntry(0x2007, 0, 8);
  // The shapes with a routine (2,2 / 2,4 / 2,4,2 / 2,4,4 / 2,4,2,1 / 2,4,4,2 / 2,4,4,2,2,1 / 1 /
  // 2 / 4), the same object twice, and shapes without one (grouped and plain loops).
  const std::vector<std::vector<uint32_t>> maps = {
      {k8},
      {k16},
      {k32},
      {k16, k16b},
      {k16, k16},
      {k16, k32},
      {k16, k32, k16b},
      {k16, k32, k32b},
      {k16, k32, k16b, ki8},
      {k16, k32, k32b, k16b},
      {k16, k32, k32b, k16b, k16, k8},
      {k64, k8},
      {k8, k8, ki8},
      {k32, k16, k32b},
      {k64, k32, k32b, k16, k16b, k8, ki8},
      {k32, k32, k32, k32, k32, k32, k32, k32, k32, k32, k32, k32, k32, k32, k32, k32},
  };
  uint8_t seed = 1;
  for (const auto& map : maps) {
    INFO("mapping of " << map.size() << " objects, first 0x" << std::hex << map[0]);
    Tpdo t;
    t.od = &od;
    t.cob_id = 0x181;
    t.transmission_type = 1;
    t.map_count = static_cast<uint8_t>(map.size());
    for (size_t i = 0; i < map.size(); ++i) t.map[i] = map[i];
    REQUIRE(t.Rebuild());
    o.u8 = static_cast<uint8_t>(seed + 1);
    o.u16 = static_cast<uint16_t>(0x1234 + seed);
    o.u32 = 0x89ABCDEFu + seed;
    o.u64 = 0x0123456789ABCDEFull + seed;
    o.u16b = static_cast<uint16_t>(0xBEEF ^ seed);
    o.u32b = 0x7F00FF00u ^ seed;
    o.i8 = static_cast<int8_t>(-seed);
    ++seed;
    CaptureSink sink;
    REQUIRE(t.OnSync(sink));
    const Frame want = t.Encode();
    CHECK(sink.last.can_id == want.can_id);
    CHECK(sink.last.len == want.len);
    CHECK(sink.last.flags == want.flags);
    CHECK(std::memcmp(sink.last.data, want.data, want.len) == 0);

    // The same mapping as an event-driven RPDO (applied at once) from a payload of its own.
    Rpdo r;
    r.od = &od;
    r.cob_id = 0x201;
    r.transmission_type = 255;
    r.map_count = t.map_count;
    r.map = t.map;
    REQUIRE(r.Rebuild());
    Frame in = want;
    in.can_id = 0x201;
    for (int i = 0; i < kFdMaxLen; ++i) in.data[i] = static_cast<uint8_t>(0x5A + 7 * i + seed);
    PdoObjects expect = o;
    {
      // The plain loop on a copy of the objects: entry after entry, in mapping order.
      size_t off = 0;
      for (uint32_t e : map) {
        const uint16_t index = static_cast<uint16_t>(e >> 16);
        const size_t size = (e & 0xFF) / 8;
        void* dst = index == 0x2001   ? static_cast<void*>(&expect.u8)
                    : index == 0x2002 ? static_cast<void*>(&expect.u16)
                    : index == 0x2003 ? static_cast<void*>(&expect.u32)
                    : index == 0x2004 ? static_cast<void*>(&expect.u64)
                    : index == 0x2005 ? static_cast<void*>(&expect.u16b)
                    : index == 0x2006 ? static_cast<void*>(&expect.u32b)
                                      : static_cast<void*>(&expect.i8);
        std::memcpy(dst, in.data + off, size);
        off += size;
      }
    }
    CHECK(r.OnFrame(in) == Rpdo::Result::kApplied);
    CHECK(o.u8 == expect.u8);
    CHECK(o.u16 == expect.u16);
    CHECK(o.u32 == expect.u32);
    CHECK(o.u64 == expect.u64);
    CHECK(o.u16b == expect.u16b);
    CHECK(o.u32b == expect.u32b);
    CHECK(o.i8 == expect.i8);
  }
}

TEST_CASE("boot-up frame, then pre-operational, NMT commands", "[canopen][nmt]") {
  NodeHarness h(3);
  h.Boot();
  const Frame* b = h.Last(0x703);
  REQUIRE(b != nullptr);
  CHECK(b->len == 1);
  CHECK(b->data[0] == 0x00);
  CHECK(h.node().nmt_state() == NmtState::kPreOperational);
  h.Nmt(0x01, 3);
  h.Step();
  CHECK(h.node().nmt_state() == NmtState::kOperational);
  h.Nmt(0x02, 4);  // other node: ignored
  h.Step();
  CHECK(h.node().nmt_state() == NmtState::kOperational);
  uint32_t ign = h.node().ignored_frames();
  uint8_t bad[3] = {0x02, 3, 0};
  h.Send(MakeFrame(0, bad, 3));  // wrong length: ignored and counted
  h.Step();
  CHECK(h.node().ignored_frames() == ign + 1);
  h.Nmt(0x02, 0);
  h.Step();
  CHECK(h.node().nmt_state() == NmtState::kStopped);
  std::vector<uint8_t> v;
  h.ClearRx();
  CHECK(h.Upload(0x1000, 0, &v) != 0);  // no SDO while stopped
  h.Nmt(0x80, 3);
  h.Step();
  CHECK(h.node().nmt_state() == NmtState::kPreOperational);
  h.ClearRx();
  h.Nmt(0x82, 3);  // reset communication -> boot-up again
  h.Step();
  h.Step();
  CHECK(h.Count(0x703) == 1);
  CHECK(h.node().nmt_state() == NmtState::kPreOperational);
  h.ClearRx();
  h.Nmt(0x81, 0);  // reset node
  h.Step();
  h.Step();
  CHECK(h.Count(0x703) == 1);
}

TEST_CASE("SDO expedited upload of identity and device type", "[canopen][sdo]") {
  NodeHarness h(7);
  h.Boot();
  uint32_t v = 0;
  CHECK(h.UploadU32(0x1000, 0, &v) == 0);
  CHECK(v == 0x00020192);
  CHECK(h.UploadU32(0x1018, 1, &v) == 0);
  CHECK(v == 0x00000539);
  CHECK(h.UploadU32(0x1018, 2, &v) == 0);
  CHECK(v == 0x02200301);
  CHECK(h.UploadU32(0x1018, 4, &v) == 0);
  CHECK(v == 0x52000007);
  CHECK(h.UploadU32(0x6076, 0, &v) == 0);
  CHECK(v == 5000);
  CHECK(h.UploadU32(0x1014, 0, &v) == 0);
  CHECK(v == 0x87);
  CHECK(h.UploadU32(0x6502, 0, &v) == 0);
  CHECK(v == 0x380);
}

TEST_CASE("SDO segmented upload and download", "[canopen][sdo]") {
  NodeHarness h(1);
  h.Boot();
  std::vector<uint8_t> v;
  REQUIRE(h.Upload(0x1008, 0, &v) == 0);
  CHECK(std::string(v.begin(), v.end()) == "SGD7S emulated (rapr-bench)");
  const std::string label = "joint q11, leg 1, RU crank (test label)";
  REQUIRE(h.Download(0x2000, 0, label.data(), label.size()) == 0);
  REQUIRE(h.Upload(0x2000, 0, &v) == 0);
  CHECK(std::string(v.begin(), v.end()) == label);
  // A 4-byte object by segmented download.
  uint8_t b[4] = {0x10, 0x27, 0, 0};
  CHECK(h.Download(0x1006, 0, b, 4, true) == 0);
  uint32_t p = 0;
  CHECK(h.UploadU32(0x1006, 0, &p) == 0);
  CHECK(p == 10000);
  // Too long for the string.
  std::string big(100, 'x');
  CHECK(h.Download(0x2000, 0, big.data(), big.size()) == kAbortLengthHigh);
}

TEST_CASE("SDO abort codes", "[canopen][sdo]") {
  NodeHarness h(1);
  h.Boot();
  uint32_t v;
  CHECK(h.UploadU32(0x2F00, 0, &v) == kAbortWriteOnly);
  CHECK(h.DownloadU32(0x1018, 1, 1, 4) == kAbortReadOnly);
  CHECK(h.DownloadU32(0x6041, 0, 1, 2) == kAbortReadOnly);
  CHECK(h.UploadU32(0x1234, 0, &v) == kAbortNoObject);
  CHECK(h.UploadU32(0x1018, 9, &v) == kAbortNoSub);
  CHECK(h.DownloadU32(0x6040, 0, 6, 4) == kAbortLength);      // 4 bytes into UNSIGNED16
  CHECK(h.DownloadU32(0x6060, 0, 3, 1) == kAbortValueRange);  // mode 3 not supported
  CHECK(h.DownloadU32(0x605A, 0, 7, 2) == kAbortValueRange);
  // Not mappable: map the device type into a TPDO.
  CHECK(h.DownloadU32(0x1801, 1, 0x80000281, 4) == 0);
  CHECK(h.DownloadU32(0x1A01, 0, 0, 1) == 0);
  CHECK(h.DownloadU32(0x1A01, 1, PdoMapEntry(0x1000, 0, 32), 4) == kAbortNotMappable);
  // 0x1019 only while 0x1006 is 0.
  CHECK(h.DownloadU32(0x1006, 0, 500, 4) == 0);
  CHECK(h.DownloadU32(0x1019, 0, 10, 1) == kAbortDeviceState);
  // Bad command specifier.
  uint8_t bad[8] = {0xE0, 0x00, 0x10, 0};
  CHECK(h.RawSdo(bad) == kAbortCommand);
  // Segment without a transfer.
  uint8_t seg[8] = {0x60, 0, 0, 0};
  CHECK(h.RawSdo(seg) == kAbortCommand);
  // Toggle error in a segmented upload.
  uint8_t init[8] = {0x40, 0x08, 0x10, 0x00};
  CHECK(h.RawSdo(init) == 0);
  uint8_t seg_t1[8] = {0x70};  // toggle 1, expected 0
  CHECK(h.RawSdo(seg_t1) == kAbortToggle);
  // Timeout: initiate a segmented download, then stay silent.
  uint8_t dl[8] = {0x21, 0x00, 0x20, 0x00, 10, 0, 0, 0};
  CHECK(h.RawSdo(dl) == 0);
  CHECK(h.WaitAbort(2100) == kAbortTimeout);
  // A frame that is not 8 bytes long is ignored (no answer), counted.
  uint32_t ign = h.node().ignored_frames();
  uint8_t shortf[4] = {0x40, 0x00, 0x10, 0x00};
  h.Send(MakeFrame(0x601, shortf, 4));
  h.Step();
  CHECK(h.node().ignored_frames() == ign + 1);
  // Operational: PDO parameters cannot change.
  h.Nmt(1, 1);
  h.Step();
  CHECK(h.DownloadU32(0x1400, 2, 1, 1) == kAbortDeviceState);
}

TEST_CASE("OD: ranges, types and defaults", "[canopen][od]") {
  ObjectDictionary od;
  uint16_t a = 0;
  int8_t b = 0;
  od.BeginObject(0x2000, ObjectType::kVar, "a");
  OdEntry& e = od.AddEntry(0, "a", DataType::kUint16, Access::kRW, &a, true, 7);
  e.has_range = true;
  e.low = 5;
  e.high = 10;
  od.AddVar(0x1FFF, "b", DataType::kInt8, Access::kRW, &b, false, -3);
  od.Finish();
  CHECK(a == 7);
  CHECK(b == -3);
  CHECK(od.objects().front().index == 0x1FFF);
  OdEntry* pa = od.Find(0x2000, 0);
  REQUIRE(pa);
  uint8_t v[2] = {11, 0};
  CHECK(od.Write(*pa, v, 2) == kAbortValueHigh);
  v[0] = 4;
  CHECK(od.Write(*pa, v, 2) == kAbortValueLow);
  v[0] = 9;
  CHECK(od.Write(*pa, v, 2) == 0);
  CHECK(a == 9);
  CHECK(od.Write(*pa, v, 1) == kAbortLengthLow);
  OdEntry* pb = od.Find(0x1FFF, 0);
  uint8_t m = 0xFE;
  CHECK(od.Write(*pb, &m, 1) == 0);
  CHECK(ObjectDictionary::GetInt(*pb) == -2);
  od.RestoreDefaults(0, 0xFFFF);
  CHECK(a == 7);
  CHECK(b == -3);
  uint32_t abort = 0;
  CHECK(od.Find(0x3000, 0, &abort) == nullptr);
  CHECK(abort == kAbortNoObject);
  CHECK(od.Find(0x2000, 1, &abort) == nullptr);
  CHECK(abort == kAbortNoSub);
}

TEST_CASE("PDO: default maps, CAN FD TPDO, remap over SDO", "[canopen][pdo]") {
  NodeHarness h(2);
  h.Boot();
  uint32_t v = 0;
  CHECK(h.UploadU32(0x1600, 0, &v) == 0);
  CHECK(v == 6);
  CHECK(h.UploadU32(0x1600, 2, &v) == 0);
  CHECK(v == 0x607A0020);
  CHECK(h.UploadU32(0x1A01, 3, &v) == 0);
  CHECK(v == 0x606C0020);
  h.Nmt(1, 2);
  h.Step();
  h.ClearRx();
  h.SendSync();
  h.Step();
  const Frame* t = h.Last(0x182);
  REQUIRE(t != nullptr);
  CHECK(t->is_fd());
  CHECK(t->len == 12);         // 9 bytes mapped, FD-padded
  CHECK(h.Count(0x282) == 0);  // TPDO2 invalid by default
  // Remap TPDO1 to a 64-byte FD PDO (16 x 32 bit) in pre-operational.
  h.Nmt(0x80, 2);
  h.Step();
  CHECK(h.DownloadU32(0x1800, 1, 0x80000182, 4) == 0);
  CHECK(h.DownloadU32(0x1A00, 0, 0, 1) == 0);
  for (uint8_t i = 1; i <= 16; ++i)
    CHECK(h.DownloadU32(0x1A00, i, PdoMapEntry(0x6064, 0, 32), 4) == 0);
  CHECK(h.DownloadU32(0x1A00, 0, 16, 1) == 0);
  CHECK(h.DownloadU32(0x1A00, 0, 17, 1) == kAbortValueHigh);
  CHECK(h.DownloadU32(0x1800, 1, 0x182, 4) == 0);
  // While valid, the mapping cannot change.
  CHECK(h.DownloadU32(0x1A00, 0, 0, 1) == kAbortUnsupported);
  h.node().SamplePlant(0.5, 0);
  h.Nmt(1, 2);
  h.Step();
  h.ClearRx();
  h.motor_angle_rad = 0.5;
  h.SendSync();
  h.Step();
  t = h.Last(0x182);
  REQUIRE(t != nullptr);
  CHECK(t->len == 64);
  int32_t c = static_cast<int32_t>(GetU32(t->data + 60));
  CHECK(c == static_cast<int32_t>(std::floor(0.5 / (2 * M_PI) * (1 << 20))));
}

TEST_CASE("PDO: RPDO of the wrong length -> EMCY 0x8210, not applied", "[canopen][pdo][emcy]") {
  NodeHarness h(1);
  h.Boot();
  h.Nmt(1, 1);
  h.Step();
  h.Cycle(0x06, 0);
  uint32_t cw = 0;
  REQUIRE(h.UploadU32(0x6040, 0, &cw) == 0);
  CHECK(cw == 0x06);
  h.ClearRx();
  uint8_t d[8] = {0x0F, 0};  // 8 bytes, mapping needs 15
  h.Send(MakeFrame(0x201, d, 8));
  h.SendSync();
  h.Step();
  CHECK(h.SawEmcy(kEmcyPdoLength));
  REQUIRE(h.UploadU32(0x6040, 0, &cw) == 0);
  CHECK(cw == 0x06);
  uint32_t reg = 0;
  REQUIRE(h.UploadU32(0x1001, 0, &reg) == 0);
  CHECK((reg & kErrRegCommunication) != 0);
  // The history 0x1003 has it.
  uint32_t n = 0, e1 = 0;
  REQUIRE(h.UploadU32(0x1003, 0, &n) == 0);
  CHECK(n >= 1);
  REQUIRE(h.UploadU32(0x1003, 1, &e1) == 0);
  CHECK((e1 & 0xFFFF) == kEmcyPdoLength);
  CHECK(h.DownloadU32(0x1003, 0, 0, 1) == 0);
  REQUIRE(h.UploadU32(0x1003, 0, &n) == 0);
  CHECK(n == 0);
}

TEST_CASE("SYNC counter and bad SYNC length", "[canopen][sync]") {
  NodeHarness h(1);
  h.Boot();
  h.ClearRx();
  uint8_t x = 1;
  h.Send(MakeFrame(0x80, &x, 1));  // counter byte although 0x1019 = 0
  h.Step();
  CHECK(h.SawEmcy(kEmcySyncLength));
  SyncConsumer s;
  s.counter_overflow = 10;
  Frame f = MakeFrame(0x80, &x, 1);
  CHECK(s.OnFrame(f) == SyncEvent::kSync);
  CHECK(s.counter() == 1);
  SyncProducer p;
  p.counter_overflow = 3;
  CaptureSink sink;
  for (int i = 0; i < 4; ++i) p.Send(sink);
  CHECK(sink.last.data[0] == 1);  // 1,2,3,1
}

TEST_CASE("heartbeat producer and consumer", "[canopen][heartbeat]") {
  NodeHarness h(4);
  h.Boot();
  REQUIRE(h.DownloadU32(0x1017, 0, 10, 2) == 0);
  h.ClearRx();
  h.Steps(100);  // 50 ms
  CHECK(h.Count(0x704) >= 4);
  CHECK(h.Count(0x704) <= 6);
  CHECK(h.Last(0x704)->data[0] == 0x7F);
  HeartbeatConsumer c;
  c.entries[0] = (5u << 16) | 20;
  CHECK(c.Process(30000) == 0);  // not armed before the first heartbeat
  c.OnHeartbeat(5, NmtState::kOperational);
  CHECK(c.Process(15000) == 0);
  CHECK(c.Process(10000) == 5);
  CHECK(c.any_lost());
  CHECK(c.Process(10000) == 0);  // reported once
  c.OnHeartbeat(5, NmtState::kOperational);
  CHECK_FALSE(c.any_lost());
}

TEST_CASE("EMCY decode rejects non-EMCY frames", "[canopen][emcy]") {
  EmcyMessage m;
  uint8_t d[8] = {0x10, 0x23, 0x03};
  CHECK(DecodeEmcy(MakeFrame(0x081, d, 8), &m));
  CHECK(m.code == 0x2310);
  CHECK(m.node_id == 1);
  CHECK_FALSE(DecodeEmcy(MakeFrame(0x080, d, 8), &m));  // SYNC
  CHECK_FALSE(DecodeEmcy(MakeFrame(0x081, d, 7), &m));
}

TEST_CASE("malformed frames: never a crash, ignored and counted, node still answers",
          "[canopen][bad]") {
  NodeHarness h(1);
  h.Boot();
  h.Nmt(1, 1);
  h.Step();
  uint32_t seed = 12345;
  auto rnd = [&]() {
    seed = seed * 1664525u + 1013904223u;
    return seed >> 8;
  };
  uint32_t ign0 = h.node().ignored_frames();
  int malformed_sent = 0;
  for (int i = 0; i < 20000; ++i) {
    Frame f;
    uint32_t r = rnd();
    // Aim at this node's COB-IDs most of the time.
    static const uint16_t kIds[] = {0x000, 0x080, 0x201, 0x301, 0x601, 0x77F, 0x181, 0x7FF};
    f.can_id = (r & 1) ? kIds[(r >> 1) % 8] : ((r >> 4) & 0x7FF);
    f.flags = static_cast<uint8_t>((r >> 16) & 0x07);
    f.len = static_cast<uint8_t>(rnd() % 65);
    if (!IsValidLength(f.len, f.is_fd())) ++malformed_sent;
    for (int k = 0; k < f.len; ++k) f.data[k] = static_cast<uint8_t>(rnd());
    if (f.cob_id() == 0x000 && f.len == 2 &&
        (f.data[0] == 0x81 || f.data[0] == 0x82 || f.data[0] == 0x02))
      f.data[0] = 0x01;  // keep it operational and answering
    h.Send(f);
    if (i % 16 == 0) h.Step();
  }
  h.Steps(3);
  CHECK(h.node().ignored_frames() >= ign0 + static_cast<uint32_t>(malformed_sent));
  h.Nmt(0x80, 1);
  h.Step();
  uint32_t v = 0;
  CHECK(h.UploadU32(0x1000, 0, &v) == 0);
  CHECK(v == 0x00020192);
}

TEST_CASE("PDO: TPDO event timer (type 255) and RPDO deadline monitoring (EMCY 0x8250)",
          "[canopen][pdo]") {
  NodeHarness h(1);
  h.Boot();
  REQUIRE(h.DownloadU32(0x1801, 1, 0x80000281, 4) == 0);
  REQUIRE(h.DownloadU32(0x1801, 2, 255, 1) == 0);
  REQUIRE(h.DownloadU32(0x1801, 5, 5, 2) == 0);  // every 5 ms
  REQUIRE(h.DownloadU32(0x1801, 1, 0x281, 4) == 0);
  REQUIRE(h.DownloadU32(0x1400, 5, 3, 2) == 0);  // RPDO1 deadline 3 ms
  h.Nmt(1, 1);
  h.Step();
  h.ClearRx();
  h.Steps(40);  // 20 ms, no SYNC
  CHECK(h.Count(0x281) == 4);
  CHECK(h.Count(0x181) == 0);  // TPDO1 is synchronous
  CHECK_FALSE(h.SawEmcy(kEmcyRpdoTimeout));  // not armed before the first RPDO
  h.Cycle(0x06, 0);
  h.Steps(4);
  CHECK_FALSE(h.SawEmcy(kEmcyRpdoTimeout));
  h.Steps(4);
  CHECK(h.SawEmcy(kEmcyRpdoTimeout));
}
