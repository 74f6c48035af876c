#include "drives/tools/conformance.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <sstream>

#include "drives/canopen/emcy.h"
#include "drives/canopen/pdo.h"
#include "drives/tools/node_harness.h"

namespace rapr::drives {

using namespace rapr::canopen;

namespace {

std::string Hex(uint32_t v, int digits = 8) {
  char b[16];
  std::snprintf(b, sizeof(b), "0x%0*X", digits, v);
  return b;
}

std::string Ms(double v) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.1f", v);
  return b;
}

class Suite {
 public:
  Suite(const ConformanceOptions& o, std::vector<ConformanceCheck>* out) : opt_(o), out_(out) {}

  void Check(const std::string& group, const std::string& name, bool pass, std::string detail) {
    out_->push_back({group, name, pass, std::move(detail)});
  }
  // A check that needs the bench (the simulated plant, the emulator-only 0x2F00), reported as not
  // run on a node without it (NodeLink::has_bench() false, e.g. a real drive).
  bool Bench() const { return !opt_.link || opt_.link->has_bench(); }
  void NotRun(const std::string& group, const std::string& name, const char* why) {
    ConformanceCheck c{group, name, false, std::string("not run: ") + why};
    c.not_run = true;
    out_->push_back(std::move(c));
  }

  // A harness on the node under test: a new emulated node here, or the node behind opt_.link.
  std::unique_ptr<NodeHarness> Make() {
    if (opt_.link) return std::make_unique<NodeHarness>(*opt_.link, opt_.node_id);
    return std::make_unique<NodeHarness>(opt_.node_id, opt_.node_config);
  }
  // Fresh node, booted to pre-operational (over a link: power-cycled).
  std::unique_ptr<NodeHarness> Fresh() {
    auto h = Make();
    h->Boot();
    return h;
  }
  uint16_t Cob(uint16_t base) const { return static_cast<uint16_t>(base + opt_.node_id); }

  // Statusword from the last TPDO1 (default map: 6041 first).
  bool TpdoStatus(NodeHarness& h, uint16_t* sw) {
    const Frame* t = h.Last(Cob(0x180));
    if (!t || t->len < 2) return false;
    *sw = GetU16(t->data);
    return true;
  }
  // Sends a controlword cycle and checks the TPDO statusword against (mask, value).
  bool Expect(NodeHarness& h, uint16_t cw, uint16_t mask, uint16_t value, std::string* detail,
              int16_t torque = 0, int8_t mode = 10) {
    h.ClearRx();
    h.Cycle(cw, torque, mode);
    uint16_t sw = 0;
    bool ok = TpdoStatus(h, &sw) && (sw & mask) == value;
    *detail = "cw " + Hex(cw, 4) + " -> sw " + Hex(sw, 4) + " (want " + Hex(value, 4) + "/" +
              Hex(mask, 4) + ")";
    return ok;
  }
  void Operational(NodeHarness& h) {
    h.Nmt(0x01, opt_.node_id);
    h.Step();
  }

  void Run() {
    BootAndIdentity();
    Sdo();
    Pdo();
    Nmt();
    Transitions();
    Cst();
    Faults();
    if (opt_.link) {
      const NodeLink& l = *opt_.link;
      Check("link",
            std::string(l.has_bench() ? "every step marker acknowledged (" : "no link error (") +
                l.description() + ")",
            l.error().empty(),
            l.error().empty() ? std::to_string(l.steps()) +
                                    (l.has_bench() ? " steps in lockstep" : " steps by wall clock")
                              : l.error());
    }
  }

 private:
  void BootAndIdentity() {
    auto h = Make();
    h->Boot();
    const Frame* b = h->Last(Cob(0x700));
    Check("boot", "boot-up frame 0x700+n, 1 byte 0x00", b && b->len == 1 && b->data[0] == 0,
          b ? "len " + std::to_string(b->len) : "no boot-up");
    h->DownloadU32(0x1017, 0, 10, 2);
    h->ClearRx();
    h->Steps(45);
    const Frame* hb = h->Last(Cob(0x700));
    Check("boot", "pre-operational after boot (heartbeat 0x7F)", hb && hb->data[0] == 0x7F,
          hb ? "state " + Hex(hb->data[0], 2) : "no heartbeat");
    Check("boot", "heartbeat producer 0x1017 = 10 ms",
          h->Count(Cob(0x700)) >= 2 && h->Count(Cob(0x700)) <= 3,
          std::to_string(h->Count(Cob(0x700))) + " in 22.5 ms");
    uint32_t v = 0;
    uint32_t a = h->UploadU32(0x1000, 0, &v);
    Check("identity", "0x1000 device type", a == 0 && v == 0x00020192, Hex(v));
    const DriveIdentity& e = opt_.expected;
    a = h->UploadU32(0x1018, 1, &v);
    Check("identity", "0x1018:1 vendor-ID", a == 0 && v == e.vendor_id,
          Hex(v) + " expected " + Hex(e.vendor_id));
    a = h->UploadU32(0x1018, 2, &v);
    Check("identity", "0x1018:2 product code", a == 0 && v == e.product_code,
          Hex(v) + " expected " + Hex(e.product_code));
    a = h->UploadU32(0x1018, 3, &v);
    Check("identity", "0x1018:3 revision", a == 0 && v == e.revision,
          Hex(v) + " expected " + Hex(e.revision));
    a = h->UploadU32(0x1018, 4, &v);
    Check("identity", "0x1018:4 serial per node", a == 0 && v == e.serial_base + opt_.node_id,
          Hex(v));
  }

  void Sdo() {
    auto h = Fresh();
    uint32_t v = 0;
    uint32_t a = h->DownloadU32(0x6071, 0, 0x0123, 2);
    uint32_t b = h->UploadU32(0x6071, 0, &v);
    Check("sdo", "expedited download + upload (0x6071)", a == 0 && b == 0 && v == 0x0123,
          Hex(v, 4));
    std::vector<uint8_t> d;
    a = h->Upload(0x1008, 0, &d);
    Check("sdo", "segmented upload (0x1008 device name)", a == 0 && d.size() > 4,
          std::string(d.begin(), d.end()));
    const std::string label = "rapr conform: segmented download of 41 b";
    a = h->Download(0x2000, 0, label.data(), label.size());
    b = h->Upload(0x2000, 0, &d);
    Check("sdo", "segmented download + readback (0x2000)",
          a == 0 && b == 0 && std::string(d.begin(), d.end()) == label, SdoAbortText(a));
    auto abort = [&](const char* what, uint32_t want, uint32_t got) {
      Check("sdo abort", Hex(want) + " " + what, got == want, "got " + Hex(got));
    };
    uint8_t init[8] = {0x40, 0x08, 0x10, 0x00};
    h->RawSdo(init);
    uint8_t seg_t1[8] = {0x70};
    abort("toggle bit (segmented upload)", kAbortToggle, h->RawSdo(seg_t1));
    uint8_t dl_init[8] = {0x21, 0x00, 0x20, 0x00, 14, 0, 0, 0};
    h->RawSdo(dl_init);
    uint8_t dl_t1[8] = {0x10, 'a', 'b', 'c', 'd', 'e', 'f', 'g'};  // toggle 1, expected 0
    abort("toggle bit (segmented download)", kAbortToggle, h->RawSdo(dl_t1));
    uint8_t dl[8] = {0x21, 0x00, 0x20, 0x00, 10, 0, 0, 0};
    h->RawSdo(dl);
    abort("timeout", kAbortTimeout, h->WaitAbort(2200));
    uint8_t bad[8] = {0xE0, 0x00, 0x10, 0x00};
    abort("bad command specifier", kAbortCommand, h->RawSdo(bad));
    abort("read of write-only (0x2F00)", kAbortWriteOnly, h->UploadU32(0x2F00, 0, &v));
    abort("write of read-only (0x1018:1)", kAbortReadOnly, h->DownloadU32(0x1018, 1, 1, 4));
    abort("no object (0x1234)", kAbortNoObject, h->UploadU32(0x1234, 0, &v));
    h->DownloadU32(0x1801, 1, 0x80000000u | Cob(0x280), 4);
    h->DownloadU32(0x1A01, 0, 0, 1);
    abort("not mappable (0x1000 into TPDO2)", kAbortNotMappable,
          h->DownloadU32(0x1A01, 1, PdoMapEntry(0x1000, 0, 32), 4));
    abort("length (4 bytes to 0x6040)", kAbortLength, h->DownloadU32(0x6040, 0, 6, 4));
    abort("no sub-index (0x1018:9)", kAbortNoSub, h->UploadU32(0x1018, 9, &v));
    abort("value range (0x6060 = 3)", kAbortValueRange, h->DownloadU32(0x6060, 0, 3, 1));
    h->DownloadU32(0x1006, 0, 500, 4);
    abort("device state (0x1019 while 0x1006 != 0)", kAbortDeviceState,
          h->DownloadU32(0x1019, 0, 10, 1));
    Operational(*h);
    abort("device state (PDO parameter while operational)", kAbortDeviceState,
          h->DownloadU32(0x1400, 2, 1, 1));
  }

  void Pdo() {
    auto h = Fresh();
    bool ok = h->DownloadU32(0x1800, 1, 0x80000000u | Cob(0x180), 4) == 0 &&
              h->DownloadU32(0x1A00, 0, 0, 1) == 0 &&
              h->DownloadU32(0x1A00, 1, PdoMapEntry(0x6041, 0, 16), 4) == 0 &&
              h->DownloadU32(0x1A00, 2, PdoMapEntry(0x6064, 0, 32), 4) == 0 &&
              h->DownloadU32(0x1A00, 3, PdoMapEntry(0x606C, 0, 32), 4) == 0 &&
              h->DownloadU32(0x1A00, 4, PdoMapEntry(0x6077, 0, 16), 4) == 0 &&
              h->DownloadU32(0x1A00, 0, 4, 1) == 0 && h->DownloadU32(0x1800, 1, Cob(0x180), 4) == 0;
    Operational(*h);
    h->motor_velocity_rad_per_s = 1.0;
    h->ClearRx();
    h->SendSync();
    h->Step();
    const Frame* t = h->Last(Cob(0x180));
    int32_t vel = t && t->len >= 10 ? static_cast<int32_t>(GetU32(t->data + 6)) : 0;
    // Without the bench's plant the motor is at rest: 0x606C is not judged.
    Check("pdo", "TPDO1 remapped over SDO to 6041,6064,606C,6077 (12 B FD)",
          ok && t && t->len == 12 && t->is_fd() &&
              (!Bench() || vel == std::lround((1 << 20) / (2 * M_PI))),
          t ? "len " + std::to_string(t->len) + ", 0x606C " + std::to_string(vel) +
                  (Bench() ? "" : " (not judged: no bench plant)")
            : "no TPDO");
    // 64-byte FD PDO.
    h->Nmt(0x80, opt_.node_id);
    h->Step();
    ok = h->DownloadU32(0x1800, 1, 0x80000000u | Cob(0x180), 4) == 0 &&
         h->DownloadU32(0x1A00, 0, 0, 1) == 0;
    for (uint8_t i = 1; i <= 16; ++i)
      ok &= h->DownloadU32(0x1A00, i, PdoMapEntry(0x6064, 0, 32), 4) == 0;
    ok &= h->DownloadU32(0x1A00, 0, 16, 1) == 0 && h->DownloadU32(0x1800, 1, Cob(0x180), 4) == 0;
    Operational(*h);
    h->ClearRx();
    h->SendSync();
    h->Step();
    t = h->Last(Cob(0x180));
    Check("pdo", "CAN FD TPDO of 64 bytes (16 x 0x6064)", ok && t && t->len == 64,
          t ? "len " + std::to_string(t->len) : "no TPDO");
    // Mapping too long.
    h->Nmt(0x80, opt_.node_id);
    h->Step();
    h->DownloadU32(0x1400, 1, 0x80000000u | Cob(0x200), 4);
    h->DownloadU32(0x1600, 0, 0, 1);
    uint32_t a = h->DownloadU32(0x1600, 1, PdoMapEntry(0x6041, 0, 16), 4);
    Check("pdo", "RPDO mapping of a read-only object refused", a == kAbortNotMappable, Hex(a));
    // Wrong-length RPDO.
    auto g = Fresh();
    Operational(*g);
    g->ClearRx();
    uint8_t d[8] = {0x06};
    g->Send(MakeFrame(Cob(0x200), d, 8));
    g->SendSync();
    g->Step();
    uint32_t cw = 1;
    g->UploadU32(0x6040, 0, &cw);
    Check("pdo", "RPDO too short -> EMCY 0x8210, not applied",
          g->SawEmcy(kEmcyPdoLength) && cw == 0, "0x6040 = " + Hex(cw, 4));
    // CiA 301: the error register shows what is present; the condition gone -> 0x1001 = 0 and
    // EMCY 0x0000 (error reset).
    uint32_t reg_set = 0, reg_after = 0;
    g->UploadU32(0x1001, 0, &reg_set);
    g->ClearRx();
    uint8_t right[16] = {0x06};
    g->Send(MakeFrame(Cob(0x200), right, 16));  // 15 mapped, FD-padded 16
    g->SendSync();
    g->Step();
    const bool reset_emcy = g->SawEmcy(kEmcyNoError);
    g->UploadU32(0x1001, 0, &reg_after);
    Check("emcy", "0x1001 clears when the error is gone (valid RPDO) -> EMCY 0x0000",
          (reg_set & kErrRegCommunication) && reg_after == 0 && reset_emcy,
          "0x1001 " + Hex(reg_set, 2) + " -> " + Hex(reg_after, 2) +
              (reset_emcy ? ", EMCY 0x0000" : ", no EMCY 0x0000"));
    g->ClearRx();
    uint8_t longer[24] = {0x06};
    g->Send(MakeFrame(Cob(0x200), longer, 24));  // 15 mapped, FD-padded 16: 24 is too long
    g->SendSync();
    g->Step();
    g->UploadU32(0x6040, 0, &cw);
    Check("pdo", "RPDO too long -> EMCY 0x8220, applied",
          g->SawEmcy(kEmcyPdoLengthExceeded) && cw == 6, "0x6040 = " + Hex(cw, 4));
    g->ClearRx();
    uint8_t one = 1;
    g->Send(MakeFrame(0x080, &one, 1));
    g->Step();
    Check("pdo", "SYNC with a counter byte while 0x1019 = 0 -> EMCY 0x8240",
          g->SawEmcy(kEmcySyncLength), "");
    {
      auto y = Fresh();
      Operational(*y);
      y->Send(MakeFrame(0x080, &one, 1));
      y->Step();
      uint32_t reg_bad = 0, reg_sync = 1;
      y->UploadU32(0x1001, 0, &reg_bad);
      y->ClearRx();
      y->SendSync();
      y->Step();
      y->UploadU32(0x1001, 0, &reg_sync);
      Check("emcy", "0x1001 clears at the next valid SYNC -> EMCY 0x0000",
            (reg_bad & kErrRegCommunication) && reg_sync == 0 && y->SawEmcy(kEmcyNoError),
            "0x1001 " + Hex(reg_bad, 2) + " -> " + Hex(reg_sync, 2));
    }
    // Event-driven TPDO and RPDO deadline.
    auto e = Fresh();
    bool cfg = e->DownloadU32(0x1801, 1, 0x80000000u | Cob(0x280), 4) == 0 &&
               e->DownloadU32(0x1801, 2, 255, 1) == 0 && e->DownloadU32(0x1801, 5, 5, 2) == 0 &&
               e->DownloadU32(0x1801, 1, Cob(0x280), 4) == 0 &&
               e->DownloadU32(0x1400, 5, 3, 2) == 0;
    Operational(*e);
    e->ClearRx();
    e->Steps(40);
    Check("pdo", "TPDO2 type 255, event timer 5 ms: 4 frames in 20 ms",
          cfg && e->Count(Cob(0x280)) == 4, std::to_string(e->Count(Cob(0x280))) + " frames");
    e->Cycle(0x06, 0);
    e->ClearRx();
    e->Steps(8);
    Check("pdo", "RPDO1 deadline 3 ms missed -> EMCY 0x8250", e->SawEmcy(kEmcyRpdoTimeout), "");
  }

  void Nmt() {
    auto h = Fresh();
    h->DownloadU32(0x1017, 0, 5, 2);
    auto hb_state = [&](NodeHarness& n) -> int {
      n.ClearRx();
      n.Steps(12);
      const Frame* f = n.Last(Cob(0x700));
      return f ? f->data[0] : -1;
    };
    Operational(*h);
    int s = hb_state(*h);
    Check("nmt", "start -> operational (0x05)", s == 0x05, Hex(static_cast<uint32_t>(s), 2));
    h->Nmt(0x02, opt_.node_id);
    s = hb_state(*h);
    uint32_t v;
    uint32_t a = h->UploadU32(0x1000, 0, &v);
    Check("nmt", "stop -> stopped (0x04), no SDO", s == 0x04 && a != 0,
          Hex(static_cast<uint32_t>(s), 2));
    h->Nmt(0x80, opt_.node_id);
    s = hb_state(*h);
    Check("nmt", "enter pre-operational (0x7F)", s == 0x7F, Hex(static_cast<uint32_t>(s), 2));
    h->Nmt(0x02, static_cast<uint8_t>(opt_.node_id + 1));
    s = hb_state(*h);
    Check("nmt", "command for another node ignored", s == 0x7F, Hex(static_cast<uint32_t>(s), 2));
    const std::string label = "x";
    h->Download(0x2000, 0, label.data(), 1);
    h->ClearRx();
    h->Nmt(0x82, opt_.node_id);
    h->Steps(2);
    uint32_t hbt = 1;
    h->UploadU32(0x1017, 0, &hbt);
    std::vector<uint8_t> lab;
    h->Upload(0x2000, 0, &lab);
    Check("nmt", "reset communication: boot-up, 0x1xxx defaults, 0x2000 kept",
          h->Count(Cob(0x700)) >= 1 && hbt == 0 && lab.size() == 1,
          "0x1017 = " + std::to_string(hbt));
    h->ClearRx();
    h->Nmt(0x81, 0);
    h->Steps(2);
    h->Upload(0x2000, 0, &lab);
    Check("nmt", "reset node (broadcast): boot-up, application defaults",
          h->Count(Cob(0x700)) >= 1 && lab.empty(), "label length " + std::to_string(lab.size()));
  }

  void Transitions() {
    auto h = Fresh();
    uint32_t sw = 0;
    h->UploadU32(0x6041, 0, &sw);
    Check("402", "0+1: power on -> Switch on disabled (x1xx 0000)", (sw & 0x4F) == 0x40,
          Hex(sw, 4));
    h->DownloadU32(0x6060, 0, 10, 1);
    Operational(*h);
    std::string d;
    auto t = [&](const char* name, uint16_t cw, uint16_t mask, uint16_t value,
                 const char* needs_bench = nullptr) {
      bool ok = Expect(*h, cw, mask, value, &d);
      if (needs_bench && !Bench())
        NotRun("402", name, needs_bench);
      else
        Check("402", name, ok, d);
    };
    const char* inject = "needs the emulator's fault injection 0x2F00";
    t("2: shutdown -> Ready to switch on (x01x 0001)", 0x06, 0x6F, 0x21);
    t("3: switch on -> Switched on (x01x 0011)", 0x07, 0x6F, 0x23);
    t("4: enable operation -> Operation enabled (x01x 0111)", 0x0F, 0x6F, 0x27);
    t("5: disable operation -> Switched on", 0x07, 0x6F, 0x23);
    t("6: shutdown -> Ready to switch on", 0x06, 0x6F, 0x21);
    t("7: disable voltage -> Switch on disabled", 0x00, 0x4F, 0x40);
    Expect(*h, 0x06, 0x6F, 0x21, &d);
    Expect(*h, 0x0F, 0x6F, 0x27, &d);
    t("8: shutdown from Operation enabled -> Ready to switch on", 0x06, 0x6F, 0x21);
    Expect(*h, 0x0F, 0x6F, 0x27, &d);
    t("9: disable voltage from Operation enabled -> Switch on disabled", 0x00, 0x4F, 0x40);
    Expect(*h, 0x06, 0x6F, 0x21, &d);
    Expect(*h, 0x07, 0x6F, 0x23, &d);
    t("10: quick stop from Switched on -> Switch on disabled", 0x02, 0x4F, 0x40);
    Expect(*h, 0x06, 0x6F, 0x21, &d);
    Expect(*h, 0x0F, 0x6F, 0x27, &d);
    h->motor_velocity_rad_per_s = 5.0;
    t("11: quick stop -> Quick stop active (x00x 0111)", 0x02, 0x6F, 0x07);
    h->motor_velocity_rad_per_s = 0.0;
    Expect(*h, 0x02, 0x6F, 0x07, &d);
    t("12: quick stop done (0x605A = 2) -> Switch on disabled", 0x02, 0x4F, 0x40);
    Expect(*h, 0x06, 0x6F, 0x21, &d);
    Expect(*h, 0x0F, 0x6F, 0x27, &d);
    h->Nmt(0x80, opt_.node_id);
    h->Step();
    h->DownloadU32(0x2F00, 0, 0x1000, 2);
    Operational(*h);
    t("13: fault -> Fault reaction active (x0xx 1111)", 0x0F, 0x4F, 0x0F, inject);
    for (int i = 0; i < 20; ++i) {  // the reaction (torque off) lasts a few cycles
      uint16_t sw = 0;
      if (TpdoStatus(*h, &sw) && (sw & 0x4F) != 0x0F) break;
      Expect(*h, 0x0F, 0x4F, 0x0F, &d);
    }
    {
      uint16_t sw = 0;
      bool ok = TpdoStatus(*h, &sw) && (sw & 0x4F) == 0x08;
      if (Bench())
        Check("402", "14: reaction done -> Fault (x0xx 1000)", ok, "sw " + Hex(sw, 4));
      else
        NotRun("402", "14: reaction done -> Fault (x0xx 1000)", inject);
    }
    t("no reset without a rising edge of bit 7", 0x0F, 0x4F, 0x08, inject);
    t("15: fault reset (rising edge) -> Switch on disabled", 0x80, 0x4F, 0x40, inject);
    h->Nmt(0x80, opt_.node_id);
    h->Step();
    h->DownloadU32(0x605A, 0, 6, 2);
    Operational(*h);
    Expect(*h, 0x06, 0x6F, 0x21, &d);
    Expect(*h, 0x0F, 0x6F, 0x27, &d);
    Expect(*h, 0x02, 0x6F, 0x07, &d);
    t("0x605A = 6: stays in Quick stop active at standstill", 0x02, 0x6F, 0x07);
    t("16: enable operation -> Operation enabled", 0x0F, 0x6F, 0x27);
    h->motor_velocity_rad_per_s = 0;
    h->DownloadU32(0x605A, 0, 2, 2);  // allowed in operational (not a PDO parameter)
    h->Nmt(0x80, opt_.node_id);
    h->Steps(3);
    uint32_t s2 = 0;
    h->UploadU32(0x6041, 0, &s2);
    Check("402", "NMT leaves operational in Operation enabled -> quick stop, Switch on disabled",
          (s2 & 0x4F) == 0x40, Hex(s2, 4));
  }

  void Cst() {
    auto h = Fresh();
    h->DownloadU32(0x6060, 0, 10, 1);
    Operational(*h);
    std::string d;
    Expect(*h, 0x06, 0x6F, 0x21, &d);
    Expect(*h, 0x0F, 0x6F, 0x27, &d);
    const double tc = opt_.node_config.motor.torque_time_constant_s;
    const int16_t target = 500;
    bool ok = true;
    std::ostringstream det;
    for (int k = 1; k <= 6; ++k) {
      h->ClearRx();
      h->Cycle(0x0F, target);
      const Frame* t = h->Last(Cob(0x180));
      int16_t act = t ? static_cast<int16_t>(GetU16(t->data + 6)) : -1;
      double want = target * (1 - std::exp(-k * 500e-6 / tc));
      ok &= t && std::fabs(act - want) <= 1.0;
      if (k <= 3) det << act << "/" << std::lround(want) << " ";
    }
    Check("cst", "0x6077 follows 0x6071 within the first-order lag", ok, det.str() + "(per mille)");
    for (int k = 0; k < 10; ++k) h->Cycle(0x0F, 2000, 10, 0, 0, 1000);
    const Frame* t = h->Last(Cob(0x180));
    int16_t act = t ? static_cast<int16_t>(GetU16(t->data + 6)) : 0;
    uint16_t sw = t ? GetU16(t->data) : 0;
    Check("cst", "limit 0x6072 = 100 %: 200 % asked -> 100 %, bit 11", act == 1000 && (sw & 0x800),
          std::to_string(act) + " sw " + Hex(sw, 4));
    for (int k = 0; k < 10; ++k) h->Cycle(0x0F, -5000, 10, 0, 0, 6000);
    t = h->Last(Cob(0x180));
    act = t ? static_cast<int16_t>(GetU16(t->data + 6)) : 0;
    int peak = static_cast<int>(std::lround(1000 * opt_.node_config.motor.peak_torque_Nm /
                                            opt_.node_config.motor.rated_torque_Nm));
    Check("cst", "peak torque limit (0x6072 above peak)", act == -peak, std::to_string(act));
  }

  // Brings a fresh node to Operation enabled (CST) and runs `provoke` until a fault or max cycles.
  void FaultCase(const char* name, uint16_t code, const std::function<void(NodeHarness&)>& setup,
                 const std::function<void(NodeHarness&)>& provoke,
                 const std::function<void(NodeHarness&)>& clear, int max_cycles,
                 bool poll_sdo = false) {
    auto h = Fresh();
    h->DownloadU32(0x6060, 0, 10, 1);
    setup(*h);
    Operational(*h);
    std::string d;
    Expect(*h, 0x06, 0x6F, 0x21, &d);
    Expect(*h, 0x0F, 0x6F, 0x27, &d);
    h->ClearRx();
    int n = 0;
    uint16_t sw = 0x27;
    while (n < max_cycles && (sw & 0x4F) != 0x08) {  // until Fault (after the reaction)
      provoke(*h);
      if (poll_sdo) {  // no SYNC, so no TPDO: read the statusword over SDO
        uint32_t v = 0;
        if (h->UploadU32(0x6041, 0, &v) == 0) sw = static_cast<uint16_t>(v);
      } else {
        TpdoStatus(*h, &sw);
      }
      ++n;
    }
    uint32_t ec = 0;
    h->UploadU32(0x603F, 0, &ec);
    bool emcy = h->SawEmcy(code);
    Check("fault", std::string(name) + " -> EMCY " + Hex(code, 4) + ", 0x603F, sw bit 3",
          emcy && ec == code && (sw & 0x4F) == 0x08,
          "after " + Ms(n * 0.5) + " ms: 0x603F " + Hex(ec, 4) + ", sw " + Hex(sw, 4));
    clear(*h);
    h->Cycle(0x00, 0);
    h->ClearRx();
    h->Cycle(0x80, 0);
    TpdoStatus(*h, &sw);
    Check("fault", std::string(name) + ": fault reset -> Switch on disabled, EMCY 0x0000",
          (sw & 0x4F) == 0x40 && h->SawEmcy(0), "sw " + Hex(sw, 4));
  }

  void Faults() {
    auto none = [](NodeHarness&) {};
    if (!Bench()) {  // a real drive: no simulated plant to spin, and peak torque is not safe
      const char* why = "needs the bench's plant (simulated motor speed)";
      NotRun("fault", "overspeed -> EMCY 0x8400, 0x603F, sw bit 3", why);
      NotRun("fault", "overspeed: fault reset -> Switch on disabled, EMCY 0x0000", why);
      const char* load =
          "needs the bench's plant (peak torque for ~6 s on an unloaded real motor is unsafe)";
      NotRun("fault", "I2t overload at peak torque -> EMCY 0x2310, 0x603F, sw bit 3", load);
      NotRun("fault", "I2t overload at peak torque: fault reset -> Switch on disabled, EMCY 0x0000",
             load);
    } else {
      FaultCase(
          "overspeed", kEmcyOverspeed, none,
          [&](NodeHarness& h) {
            h.motor_velocity_rad_per_s = 1.2 * opt_.node_config.motor.overspeed_rpm * M_PI / 30;
            h.Cycle(0x0F, 0);
          },
          [](NodeHarness& h) { h.motor_velocity_rad_per_s = 0; }, 20);
      FaultCase(
          "I2t overload at peak torque", kEmcyOverload, none,
          [](NodeHarness& h) { h.Cycle(0x0F, 3000, 10, 0, 0, 3000); },
          [](NodeHarness& h) { h.Steps(10000); }, 30000);
    }
    uint8_t op = 5;
    FaultCase(
        "heartbeat loss (consumer 0x1016 = 20 ms)", kEmcyHeartbeat,
        [&](NodeHarness& h) {
          h.DownloadU32(0x1016, 1, (0x7Fu << 16) | 20, 4);
          h.Send(MakeFrame(0x77F, &op, 1));
        },
        [](NodeHarness& h) { h.Cycle(0x0F, 0); },
        [&](NodeHarness& h) { h.Send(MakeFrame(0x77F, &op, 1)); }, 200);
    FaultCase(
        "SYNC loss (0x1006 = 500 us)", kEmcyCommunication,
        [](NodeHarness& h) { h.DownloadU32(0x1006, 0, 500, 4); },
        [](NodeHarness& h) { h.Step(); },  // no SYNC any more
        [](NodeHarness& h) { h.SendSync(); }, 20, true);
  }

  ConformanceOptions opt_;
  std::vector<ConformanceCheck>* out_;
};

}  // namespace

bool RunConformance(const ConformanceOptions& options, std::vector<ConformanceCheck>* checks) {
  checks->clear();
  Suite s(options, checks);
  s.Run();
  bool all = true;
  for (const auto& c : *checks) all &= c.pass || c.not_run;
  return all;
}

std::string FormatConformanceTable(const std::vector<ConformanceCheck>& checks,
                                   bool failures_only) {
  size_t wg = 5, wn = 5;
  for (const auto& c : checks) {
    wg = std::max(wg, c.group.size());
    wn = std::max(wn, c.name.size());
  }
  std::ostringstream o;
  char line[512];
  std::snprintf(line, sizeof(line), "%3s  %-*s  %-*s  %-4s  %s\n", "#", static_cast<int>(wg),
                "group", static_cast<int>(wn), "check", "res", "detail");
  o << line;
  int i = 0, pass = 0, not_run = 0;
  for (const auto& c : checks) {
    ++i;
    pass += c.pass;
    not_run += c.not_run;
    if (failures_only && (c.pass || c.not_run)) continue;
    std::snprintf(line, sizeof(line), "%3d  %-*s  %-*s  %-4s  %s\n", i, static_cast<int>(wg),
                  c.group.c_str(), static_cast<int>(wn), c.name.c_str(),
                  c.pass      ? "ok"
                  : c.not_run ? "n/r"
                              : "FAIL",
                  c.detail.c_str());
    o << line;
  }
  if (not_run)
    o << pass << "/" << checks.size() - not_run << " checks passed, " << not_run
      << " not run (they need the bench: simulated plant, fault injection)\n";
  else
    o << pass << "/" << checks.size() << " checks passed\n";
  return o.str();
}

}  // namespace rapr::drives
