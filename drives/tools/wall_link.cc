#include "drives/tools/wall_link.h"

#include <thread>

namespace rapr::drives {

using namespace rapr::canopen;
using Clock = std::chrono::steady_clock;

WallNodeLink::WallNodeLink(FrameIo io, uint8_t node_id, Options options)
    : io_(std::move(io)), node_id_(node_id), options_(options) {}

void WallNodeLink::Collect(std::vector<Frame>* rx) {
  Frame f;
  while (io_.receive(&f)) {
    if (f.can_id & 0xE0000000u) continue;  // error frames, 29-bit identifiers
    if (f.cob_id() == kStepMarkerCob || f.cob_id() == kStepAckCob) continue;
    ++frames_rx_;
    fd_rx_ += f.is_fd();
    if (rx) rx->push_back(f);
  }
}

void WallNodeLink::PowerCycle() {
  if (!error_.empty()) return;
  Collect(nullptr);  // whatever came before the reset is not this power cycle's
  uint8_t d[2] = {0x81, node_id_};
  io_.out->Send(MakeFrame(0x000, d, 2));
  if (!io_.flush()) {
    error_ = io_.description + ": sending NMT reset node failed";
    return;
  }
  const auto deadline = Clock::now() + std::chrono::milliseconds(options_.boot_timeout_ms);
  while (Clock::now() < deadline) {
    const size_t from = pending_.size();
    Collect(&pending_);
    for (size_t i = from; i < pending_.size(); ++i) {
      const Frame& f = pending_[i];
      if (f.cob_id() == 0x700 + node_id_ && f.len == 1 && f.data[0] == 0) {
        next_ = Clock::now();
        return;
      }
    }
    io_.wait(10'000'000);
  }
  error_ = "node " + std::to_string(node_id_) + " on " + io_.description +
           " sent no boot-up (COB-ID 0x700+n) within " +
           std::to_string(options_.boot_timeout_ms) + " ms of NMT reset node";
}

bool WallNodeLink::Step(uint32_t us, uint16_t count, const PlantSample&, std::vector<Frame>* rx) {
  if (!error_.empty()) return false;
  if (!io_.flush()) {
    error_ = io_.description + ": sending the tester's frames failed (step " +
             std::to_string(steps_) + ")";
    return false;
  }
  if (rx) rx->insert(rx->end(), pending_.begin(), pending_.end());
  pending_.clear();
  auto now = Clock::now();
  if (next_ == Clock::time_point{} || now - next_ > std::chrono::milliseconds(100)) next_ = now;
  next_ += std::chrono::microseconds(static_cast<int64_t>(us) * count);
  for (;;) {
    Collect(rx);
    now = Clock::now();
    if (now >= next_) break;
    const int64_t left_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(next_ - now).count();
    if (left_ns > 200'000)
      io_.wait(left_ns - 100'000);
    else
      std::this_thread::yield();
  }
  Collect(rx);
  steps_ += count;
  return true;
}

}  // namespace rapr::drives
