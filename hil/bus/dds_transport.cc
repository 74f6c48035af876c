#include "hil/bus/dds_transport.h"

#include <dds/dds.h>
#include <time.h>

#include <chrono>
#include <cstring>
#include <random>
#include <thread>

#include "rapr_bus.h"

namespace rapr::bus {

using CanFrameSample = rapr_msgs_msg_dds__CanFrame_;
static_assert(sizeof(CanFrameSample().data) == canopen::kFdMaxLen,
              "IDL data[] must hold a CAN FD payload");

std::string DdsFrameTopicName(const std::string& bus) { return "rt/rapr/" + bus + "/can_frames"; }
std::string DdsCommandTopicName(const std::string& bus) {
  return "rt/rapr/" + bus + "/drive_command";
}
std::string DdsStateTopicName(const std::string& bus) { return "rt/rapr/" + bus + "/drive_state"; }

namespace {

std::string Where(const std::string& what, const DdsOptions& o) {
  return "dds: " + what + " (domain " + std::to_string(o.domain_id) + ", partition '" +
         o.partition + "')";
}

[[noreturn]] void Fail(const std::string& what, const DdsOptions& o, dds_return_t rc) {
  std::string uri =
      std::getenv("CYCLONEDDS_URI") ? std::getenv("CYCLONEDDS_URI") : "(CYCLONEDDS_URI unset)";
  throw BusError(Where(what, o) + " failed: " + dds_strretcode(rc) + "; config " + uri);
}

// Participant + publisher + subscriber with the partition; returns the participant.
dds_entity_t MakeParticipant(const DdsOptions& o, dds_entity_t* pub, dds_entity_t* sub) {
  dds_entity_t p = dds_create_participant(o.domain_id, nullptr, nullptr);
  if (p < 0) Fail("dds_create_participant", o, p);
  dds_qos_t* q = dds_create_qos();
  const char* parts[] = {o.partition.c_str()};
  dds_qset_partition(q, 1, parts);
  *pub = dds_create_publisher(p, q, nullptr);
  *sub = dds_create_subscriber(p, q, nullptr);
  dds_delete_qos(q);
  if (*pub < 0 || *sub < 0) {
    dds_delete(p);
    Fail("create publisher/subscriber", o, *pub < 0 ? *pub : *sub);
  }
  return p;
}

int64_t MonotonicNs() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace

DdsTransport::DdsTransport(std::string bus, std::string node, ReceiveConfig rx, DdsOptions options)
    : Transport("dds:" + bus + "/" + node),
      bus_(std::move(bus)),
      rx_(std::move(rx)),
      options_(std::move(options)),
      topic_name_(DdsFrameTopicName(bus_)) {
  if (options_.batch == 0) options_.batch = 1;
  if (bus_.empty()) throw BusError("dds: empty bus name");
}

DdsTransport::~DdsTransport() { Close(); }

void DdsTransport::Open() {
  if (participant_ > 0) return;
  dds_entity_t pub = 0, sub = 0;
  dds_entity_t p = MakeParticipant(options_, &pub, &sub);
  dds_entity_t t = dds_create_topic(p, &rapr_msgs_msg_dds__CanFrame__desc, topic_name_.c_str(),
                                    nullptr, nullptr);
  if (t < 0) {
    dds_delete(p);
    Fail("create topic " + topic_name_, options_, t);
  }
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, 0);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, kFrameHistoryDepth);
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  dds_qset_ignorelocal(q, DDS_IGNORELOCAL_PARTICIPANT);
  dds_entity_t w = dds_create_writer(pub, t, q, nullptr);
  dds_listener_t* listener = nullptr;
  if (callback_) {
    callback_frames_.assign(options_.batch, TimedFrame{});
    listener = dds_create_listener(this);
    dds_lset_data_available(listener, &DdsTransport::OnDataAvailable);
  }
  // The sample buffers must exist before the reader can call the listener.
  const size_t b = options_.batch;
  samples_.assign(b * sizeof(CanFrameSample), 0);
  sample_ptrs_.resize(b);
  for (size_t i = 0; i < b; ++i) sample_ptrs_[i] = samples_.data() + i * sizeof(CanFrameSample);
  infos_.assign(b * sizeof(dds_sample_info_t), 0);
  std::random_device rd;
  sender_id_ = rd() | 1u;
  // A listener may write from Cyclone's thread as soon as the reader exists.
  participant_ = p;
  writer_ = w;
  dds_entity_t r = w < 0 ? w : dds_create_reader(sub, t, q, listener);
  if (listener) dds_delete_listener(listener);
  dds_delete_qos(q);
  if (w < 0 || r < 0) {
    dds_delete(p);
    participant_ = writer_ = 0;
    Fail("create writer/reader on " + topic_name_, options_, w < 0 ? w : r);
  }
  // No waitset with a callback: nobody waits, and an attached read condition costs a signal per
  // sample in Cyclone's thread.
  dds_entity_t rc = 0, ws = 0;
  if (!callback_) {
    rc = dds_create_readcondition(r, DDS_ANY_STATE);
    ws = dds_create_waitset(p);
  }
  if (!callback_ && (rc < 0 || ws < 0 || dds_waitset_attach(ws, rc, 0) != DDS_RETCODE_OK)) {
    dds_delete(p);
    participant_ = writer_ = 0;
    Fail("create waitset on " + topic_name_, options_, rc < 0 ? rc : ws);
  }
  participant_ = p;
  topic_ = t;
  writer_ = w;
  reader_ = r;
  waitset_ = ws;
  readcond_ = rc;
}

bool DdsTransport::WaitReadable(int64_t timeout_ns) noexcept {
  if (participant_ <= 0) return false;
  if (callback_) {  // frames go to the callback: nothing to wait for here
    if (timeout_ns > 0) std::this_thread::sleep_for(std::chrono::nanoseconds(timeout_ns));
    return false;
  }
  return dds_waitset_wait(waitset_, nullptr, 0, timeout_ns) > 0;
}

void DdsTransport::Close() noexcept {
  if (participant_ > 0) dds_delete(participant_);
  participant_ = topic_ = writer_ = reader_ = waitset_ = readcond_ = 0;
}

size_t DdsTransport::Send(Span<const TimedFrame> frames) noexcept {
  if (participant_ <= 0) {
    stats_.tx_failed += frames.size();
    SetLastError("Send on a closed endpoint", EBADF);
    return 0;
  }
  size_t n = 0;
  CanFrameSample s;
  for (const TimedFrame& tf : frames) {
    const Frame& f = tf.frame;
    if (!canopen::IsValidLength(f.len, f.is_fd())) {
      SetLastError("Send: invalid frame length", EINVAL);
      break;
    }
    s.can_id = f.can_id;
    s.len = f.len;
    s.flags = f.flags;
    std::memcpy(s.data, f.data, sizeof s.data);
    s.time_ns = tf.time_ns;
    s.sender_id = sender_id_;
    const dds_return_t rc = dds_write(writer_, &s);
    if (rc != DDS_RETCODE_OK) {
      std::snprintf(last_error_, sizeof last_error_, "%s: dds_write: %s", name_.c_str(),
                    dds_strretcode(rc));
      break;
    }
    ++n;
  }
  stats_.tx_frames += n;
  stats_.tx_failed += frames.size() - n;
  if (n) ++stats_.tx_calls;
  return n;
}

void DdsTransport::OnDataAvailable(int32_t reader, void* arg) noexcept {
  auto* self = static_cast<DdsTransport*>(arg);
  for (;;) {
    const size_t n = self->TakeFrames(
        reader, Span<TimedFrame>(self->callback_frames_.data(), self->options_.batch));
    if (n) self->callback_(self->callback_ctx_, self->callback_frames_.data(), n);
    if (n < self->options_.batch) break;
  }
}

size_t DdsTransport::Receive(Span<TimedFrame> out) noexcept {
  if (participant_ <= 0 || callback_) return 0;
  return TakeFrames(reader_, out);
}

size_t DdsTransport::TakeFrames(int32_t reader, Span<TimedFrame> out) noexcept {
  size_t got = 0;
  auto* infos = reinterpret_cast<dds_sample_info_t*>(infos_.data());
  while (got < out.size()) {
    const size_t want = std::min(options_.batch, out.size() - got);
    const dds_return_t n =
        dds_take(reader, sample_ptrs_.data(), infos, want, static_cast<uint32_t>(want));
    if (n < 0) {
      std::snprintf(last_error_, sizeof last_error_, "%s: dds_take: %s", name_.c_str(),
                    dds_strretcode(n));
      break;
    }
    if (n == 0) break;
    for (dds_return_t i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      const auto* s = static_cast<const CanFrameSample*>(sample_ptrs_[i]);
      if (s->sender_id == sender_id_) continue;
      const bool fd = (s->flags & canopen::kFlagFd) != 0;
      if (!canopen::IsValidLength(s->len, fd)) {
        ++stats_.rx_invalid;
        continue;
      }
      TimedFrame& o = out[got];
      o.frame.can_id = s->can_id;
      o.frame.len = s->len;
      o.frame.flags = s->flags;
      o.frame.res0 = o.frame.res1 = 0;
      std::memcpy(o.frame.data, s->data, sizeof o.frame.data);
      o.time_ns = s->time_ns;
      if (!Accepts(rx_, o.frame)) continue;
      if (o.frame.is_error()) ++stats_.rx_error_frames;
      ++got;
    }
    if (static_cast<size_t>(n) < want) break;
  }
  stats_.rx_frames += got;
  if (got) ++stats_.rx_calls;
  return got;
}

bool DdsTransport::WaitForPeers(int peers, int timeout_ms) noexcept {
  if (participant_ <= 0) return false;
  const int64_t deadline = MonotonicNs() + int64_t{timeout_ms} * 1'000'000;
  for (;;) {
    dds_publication_matched_status_t pm{};
    dds_subscription_matched_status_t sm{};
    dds_get_publication_matched_status(writer_, &pm);
    dds_get_subscription_matched_status(reader_, &sm);
    if (static_cast<int>(pm.current_count) >= peers && static_cast<int>(sm.current_count) >= peers)
      return true;
    if (MonotonicNs() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

// ---- DdsObserver ----

DdsObserver::DdsObserver(std::string bus, DdsOptions options, bool subscribe)
    : bus_(std::move(bus)), options_(std::move(options)), subscribe_(subscribe) {}

DdsObserver::~DdsObserver() { Close(); }

void DdsObserver::Open() {
  if (participant_ > 0) return;
  dds_entity_t pub = 0, sub = 0;
  dds_entity_t p = MakeParticipant(options_, &pub, &sub);
  const std::string cn = DdsCommandTopicName(bus_), sn = DdsStateTopicName(bus_);
  dds_entity_t ct =
      dds_create_topic(p, &rapr_msgs_msg_dds__DriveCommand__desc, cn.c_str(), nullptr, nullptr);
  dds_entity_t st =
      dds_create_topic(p, &rapr_msgs_msg_dds__DriveState__desc, sn.c_str(), nullptr, nullptr);
  if (ct < 0 || st < 0) {
    dds_delete(p);
    Fail("create topics " + cn + ", " + sn, options_, ct < 0 ? ct : st);
  }
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  dds_qset_ignorelocal(q, DDS_IGNORELOCAL_PARTICIPANT);
  cmd_writer_ = dds_create_writer(pub, ct, q, nullptr);
  state_writer_ = dds_create_writer(pub, st, q, nullptr);
  if (subscribe_) {
    // Readers keep more than one sample so a test or logger can take a cycle's worth at once.
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 64);
    cmd_reader_ = dds_create_reader(sub, ct, q, nullptr);
    state_reader_ = dds_create_reader(sub, st, q, nullptr);
  }
  dds_delete_qos(q);
  if (cmd_writer_ < 0 || state_writer_ < 0 || cmd_reader_ < 0 || state_reader_ < 0) {
    dds_return_t rc = cmd_writer_ < 0     ? cmd_writer_
                      : state_writer_ < 0 ? state_writer_
                      : cmd_reader_ < 0   ? cmd_reader_
                                          : state_reader_;
    dds_delete(p);
    cmd_writer_ = state_writer_ = cmd_reader_ = state_reader_ = 0;
    Fail("create observer writers/readers", options_, rc);
  }
  participant_ = p;
}

void DdsObserver::Close() noexcept {
  if (participant_ > 0) dds_delete(participant_);
  participant_ = cmd_writer_ = state_writer_ = cmd_reader_ = state_reader_ = 0;
}

bool DdsObserver::Publish(const DriveCommandSample& s) noexcept {
  if (participant_ <= 0) return false;
  rapr_msgs_msg_dds__DriveCommand_ m{s.node_id,         s.controlword,     s.mode_of_operation,
                                     s.target_position, s.target_velocity, s.target_torque,
                                     s.time_ns};
  return dds_write(cmd_writer_, &m) == DDS_RETCODE_OK;
}

bool DdsObserver::Publish(const DriveStateSample& s) noexcept {
  if (participant_ <= 0) return false;
  rapr_msgs_msg_dds__DriveState_ m{s.node_id,         s.statusword,    s.position_actual,
                                   s.velocity_actual, s.torque_actual, s.time_ns};
  return dds_write(state_writer_, &m) == DDS_RETCODE_OK;
}

size_t DdsObserver::Take(Span<DriveCommandSample> out) noexcept {
  if (participant_ <= 0 || cmd_reader_ <= 0) return 0;
  size_t got = 0;
  while (got < out.size()) {
    rapr_msgs_msg_dds__DriveCommand_ m;
    void* ptr = &m;
    dds_sample_info_t info;
    if (dds_take(cmd_reader_, &ptr, &info, 1, 1) <= 0) break;
    if (!info.valid_data) continue;
    out[got++] = {m.node_id,         m.controlword,     m.mode_of_operation,
                  m.target_position, m.target_velocity, m.target_torque,
                  m.time_ns};
  }
  return got;
}

size_t DdsObserver::Take(Span<DriveStateSample> out) noexcept {
  if (participant_ <= 0 || state_reader_ <= 0) return 0;
  size_t got = 0;
  while (got < out.size()) {
    rapr_msgs_msg_dds__DriveState_ m;
    void* ptr = &m;
    dds_sample_info_t info;
    if (dds_take(state_reader_, &ptr, &info, 1, 1) <= 0) break;
    if (!info.valid_data) continue;
    out[got++] = {m.node_id,         m.statusword,    m.position_actual,
                  m.velocity_actual, m.torque_actual, m.time_ns};
  }
  return got;
}

bool DdsObserver::WaitForReaders(int timeout_ms) noexcept {
  if (participant_ <= 0) return false;
  const int64_t deadline = MonotonicNs() + int64_t{timeout_ms} * 1'000'000;
  for (;;) {
    dds_publication_matched_status_t a{}, b{};
    dds_get_publication_matched_status(cmd_writer_, &a);
    dds_get_publication_matched_status(state_writer_, &b);
    if (a.current_count > 0 && b.current_count > 0) return true;
    if (MonotonicNs() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

}  // namespace rapr::bus
