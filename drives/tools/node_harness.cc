#include "drives/tools/node_harness.h"

#include <cstring>

namespace rapr::drives {

using namespace rapr::canopen;

NodeHarness::NodeHarness(uint8_t node_id, const Sgd7sConfig& config)
    : owned_(std::make_unique<LocalNodeLink>(node_id, config)),
      link_(owned_.get()),
      node_id_(node_id) {
  sdo_.SetServer(node_id);
  sdo_.timeout_us = 20000;
}

NodeHarness::NodeHarness(NodeLink& link, uint8_t node_id) : link_(&link), node_id_(node_id) {
  sdo_.SetServer(node_id);
  sdo_.timeout_us = 20000;
}

void NodeHarness::Take(uint32_t us, int count) {
  step_rx_.clear();
  PlantSample plant{motor_angle_rad, motor_velocity_rad_per_s};
  link_->Step(us, static_cast<uint16_t>(count), plant, &step_rx_);  // a broken link: no frames
  for (const Frame& f : step_rx_) {
    rx_.push_back(f);
    sdo_.OnFrame(f, tester());
  }
  for (int i = 0; i < count; ++i) sdo_.Process(us, tester());
}

void NodeHarness::Step(uint32_t us) { Take(us, 1); }

void NodeHarness::Steps(int n, uint32_t us) {
  while (n > 0) {
    if (sdo_.busy()) {  // the client reacts to each answer: one cycle at a time
      Take(us, 1);
      --n;
    } else {
      int k = n < 60000 ? n : 60000;
      Take(us, k);
      n -= k;
    }
  }
}

void NodeHarness::Nmt(uint8_t cmd, uint8_t node_id) {
  uint8_t d[2] = {cmd, node_id};
  Send(MakeFrame(0, d, 2));
}

void NodeHarness::Boot() {
  link_->PowerCycle();
  Step();
}

void NodeHarness::Cycle(uint16_t cw, int16_t torque, int8_t mode, int32_t pos, int32_t vel,
                        uint16_t max_torque) {
  uint8_t d[15] = {};
  PutU16(d, cw);
  PutU32(d + 2, static_cast<uint32_t>(pos));
  PutU32(d + 6, static_cast<uint32_t>(vel));
  PutU16(d + 10, static_cast<uint16_t>(torque));
  PutU16(d + 12, max_torque);
  d[14] = static_cast<uint8_t>(mode);
  Send(MakeFrame(static_cast<uint16_t>(0x200 + node_id_), d, 15));
  SendSync();
  Step();
}

static uint32_t Finish(SdoClient& c) {
  if (c.status() == SdoClient::Status::kDone) return 0;
  return c.abort_code() ? c.abort_code() : kAbortGeneral;
}

uint32_t NodeHarness::Upload(uint16_t index, uint8_t sub, std::vector<uint8_t>* out) {
  sdo_.Reset();
  sdo_.StartUpload(index, sub, tester());
  for (int i = 0; i < 200 && sdo_.busy(); ++i) Step();
  if (out) out->assign(sdo_.data(), sdo_.data() + sdo_.size());
  return Finish(sdo_);
}

uint32_t NodeHarness::UploadU32(uint16_t index, uint8_t sub, uint32_t* v) {
  uint32_t a = Upload(index, sub);
  *v = a == 0 ? sdo_.value_u32() : 0;
  return a;
}

uint32_t NodeHarness::Download(uint16_t index, uint8_t sub, const void* data, size_t len,
                               bool segmented) {
  sdo_.Reset();
  sdo_.StartDownload(index, sub, static_cast<const uint8_t*>(data), len, tester(), segmented);
  for (int i = 0; i < 200 && sdo_.busy(); ++i) Step();
  return Finish(sdo_);
}

uint32_t NodeHarness::DownloadU32(uint16_t index, uint8_t sub, uint32_t v, size_t len) {
  uint8_t b[4];
  PutU32(b, v);
  return Download(index, sub, b, len);
}

uint32_t NodeHarness::RawSdo(const uint8_t d[8], int max_steps) {
  sdo_.Reset();
  sdo_.SendRaw(d, tester());
  for (int i = 0; i < max_steps && sdo_.busy(); ++i) Step();
  if (sdo_.busy()) {
    sdo_.Reset();
    return 0xFFFFFFFFu;
  }
  return sdo_.status() == SdoClient::Status::kAborted ? sdo_.abort_code() : 0;
}

uint32_t NodeHarness::WaitAbort(int max_steps) {
  size_t start = rx_.size();
  for (int i = 0; i < max_steps; ++i) {
    Step();
    for (size_t k = start; k < rx_.size(); ++k) {
      const Frame& f = rx_[k];
      if (f.cob_id() == 0x580 + node_id_ && f.len == 8 && f.data[0] == 0x80)
        return GetU32(f.data + 4);
    }
  }
  return 0;
}

bool NodeHarness::SawEmcy(uint16_t code) const {
  for (const Frame& f : rx_)
    if (f.cob_id() == 0x080 + node_id_ && f.len == 8 && GetU16(f.data) == code) return true;
  return false;
}

int NodeHarness::Count(uint16_t id) const {
  int n = 0;
  for (const Frame& f : rx_) n += f.cob_id() == id;
  return n;
}

const Frame* NodeHarness::Last(uint16_t id) const {
  for (auto it = rx_.rbegin(); it != rx_.rend(); ++it)
    if (it->cob_id() == id) return &*it;
  return nullptr;
}

}  // namespace rapr::drives
