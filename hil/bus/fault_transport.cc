#include "hil/bus/fault_transport.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace rapr::bus {

FrameClass Classify(const Frame& f) noexcept {
  if (f.can_id & (kCanErrFlag | kCanEffFlag)) return FrameClass::kOther;
  const uint16_t id = f.cob_id();
  const uint16_t fc = id & 0x780u, node = id & 0x7Fu;
  if (id == 0x000) return FrameClass::kNmt;
  if (id == 0x080) return FrameClass::kSync;
  if (node == 0) return FrameClass::kOther;
  switch (fc) {
    case 0x080:
      return FrameClass::kEmcy;
    case 0x180:
    case 0x280:
    case 0x380:
    case 0x480:
      return FrameClass::kTpdo;
    case 0x200:
    case 0x300:
    case 0x400:
    case 0x500:
      return FrameClass::kRpdo;
    case 0x580:
      return FrameClass::kSdoServer;
    case 0x600:
      return FrameClass::kSdoClient;
    case 0x700:
      return FrameClass::kHeartbeat;
    default:
      return FrameClass::kOther;
  }
}

uint8_t FrameNode(const Frame& f) noexcept {
  switch (Classify(f)) {
    case FrameClass::kNmt:
    case FrameClass::kSync:
    case FrameClass::kOther:
      return 0;
    default:
      return static_cast<uint8_t>(f.cob_id() & 0x7Fu);
  }
}

namespace {
// SplitMix64 finaliser: a well-mixed 64-bit hash step.
uint64_t Mix(uint64_t x) noexcept {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}
}  // namespace

FaultInjector::FaultInjector(uint64_t seed, size_t max_rules) : seed_(seed), max_rules_(max_rules) {
  rules_.reserve(max_rules);
}

void FaultInjector::AddRule(const WireFaultRule& r) {
  if (rules_.size() >= max_rules_)
    throw std::length_error("FaultInjector: more than " + std::to_string(max_rules_) + " rules");
  if (!(r.rate >= 0 && r.rate <= 1))
    throw std::invalid_argument("FaultInjector: rate must be within 0..1");
  rules_.push_back(r);
}

bool FaultInjector::active() const noexcept {
  for (const WireFaultRule& r : rules_)
    if (now_ns_ >= r.start_ns && now_ns_ < r.end_ns) return true;
  return false;
}

bool FaultInjector::Apply(int bus, Frame* f) noexcept {
  if (rules_.empty()) return true;
  const FrameClass c = Classify(*f);
  const uint8_t node = FrameNode(*f);
  // The frame's identity: the same frame on the same bus at the same time gets the same decision
  // at every receiver.
  uint64_t h = Mix(seed_ ^ Mix(static_cast<uint64_t>(bus) + 0x100 * f->can_id));
  h = Mix(h ^ static_cast<uint64_t>(now_ns_));
  uint64_t payload = 0;
  std::memcpy(&payload, f->data, 8);
  h = Mix(h ^ payload ^ (uint64_t{f->len} << 56));
  for (size_t i = 0; i < rules_.size(); ++i) {
    const WireFaultRule& r = rules_[i];
    if (now_ns_ < r.start_ns || now_ns_ >= r.end_ns) continue;
    if (r.bus >= 0 && r.bus != bus) continue;
    if (!(r.classes & ClassBit(c))) continue;
    if (r.node >= 0 && r.node != node) continue;
    const uint64_t u = Mix(h + i);
    if (r.rate < 1.0 && static_cast<double>(u >> 11) * 0x1.0p-53 >= r.rate) continue;
    if (r.action == WireFaultRule::Action::kDrop) {
      ++dropped_;
      return false;
    }
    if (f->len > 0) {
      const unsigned bit = static_cast<unsigned>(Mix(u) % (8u * f->len));
      f->data[bit / 8] ^= static_cast<uint8_t>(1u << (bit % 8));
      ++corrupted_;
    }
  }
  return true;
}

FaultTransport::FaultTransport(Transport& inner, FaultInjector& injector, int bus, size_t capacity,
                               Direction direction)
    : Transport("fault+" + inner.name()),
      inner_(inner),
      inj_(injector),
      bus_(bus),
      dir_(direction),
      buf_(std::max<size_t>(capacity, 1)),
      idx_(buf_.size()) {}

size_t FaultTransport::Send(Span<const TimedFrame> frames) noexcept {
  if (dir_ == Direction::kReceive) {
    const size_t sent = inner_.Send(frames);
    stats_.tx_frames += sent;
    stats_.tx_failed += frames.size() - sent;
    if (sent) ++stats_.tx_calls;
    return sent;
  }
  size_t done = 0;
  while (done < frames.size()) {
    const size_t chunk = std::min(buf_.size(), frames.size() - done);
    size_t n = 0;
    for (size_t i = 0; i < chunk; ++i) {
      TimedFrame tf = frames[done + i];
      if (Pass(&tf.frame)) {
        idx_[n] = i;
        buf_[n++] = tf;
      }
    }
    const size_t sent = n ? inner_.Send(Span<const TimedFrame>(buf_.data(), n)) : 0;
    stats_.tx_frames += sent;
    if (sent < n) {
      // The inner transport took a prefix of the survivors: every frame before the first survivor
      // it did not take counts as taken (the lost ones were lost on the wire).
      stats_.tx_failed += n - sent;
      return done + idx_[sent];
    }
    if (sent) ++stats_.tx_calls;
    done += chunk;
  }
  return done;
}

size_t FaultTransport::Receive(Span<TimedFrame> out) noexcept {
  const size_t n = inner_.Receive(out);
  if (dir_ == Direction::kSend) {
    stats_.rx_frames += n;
    if (n) ++stats_.rx_calls;
    return n;
  }
  size_t k = 0;
  for (size_t i = 0; i < n; ++i) {
    TimedFrame tf = out[i];
    if (Pass(&tf.frame)) out[k++] = tf;
  }
  stats_.rx_frames += k;
  if (k) ++stats_.rx_calls;
  return k;
}

}  // namespace rapr::bus
