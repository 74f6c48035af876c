#include "hil/bus/dds_transport.h"

#include <dds/dds.h>
#include <dirent.h>
#include <errno.h>
#include <sched.h>
#include <time.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <random>
#include <thread>

#include "rapr_bus.h"

namespace rapr::bus {

using CanFrameElem = rapr_msgs_msg_dds__CanFrame_;
using CanFramesSample = rapr_msgs_msg_dds__CanFrames_;
static_assert(sizeof(CanFrameElem().data) == canopen::kFdMaxLen,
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

int SetDdsReceiveThreadPriority(int priority, std::string* why) {
  DIR* d = opendir("/proc/self/task");
  if (!d) {
    if (why) *why = "cannot list /proc/self/task";
    return -1;
  }
  int changed = 0;
  while (dirent* e = readdir(d)) {
    if (e->d_name[0] == '.') continue;
    char path[300], comm[32] = "";
    std::snprintf(path, sizeof path, "/proc/self/task/%s/comm", e->d_name);
    FILE* f = std::fopen(path, "r");
    if (!f) continue;
    const bool got = std::fgets(comm, sizeof comm, f) != nullptr;
    std::fclose(f);
    // Cyclone 0.10's receive threads: "recv" (discovery, and everything with a single receive
    // thread), "recvUC" (unicast data with Internal/MultipleReceiveThreads), "recvMC" (multicast).
    if (!got || std::strncmp(comm, "recv", 4) != 0) continue;
    sched_param sp{};
    sp.sched_priority = priority;
    const int tid = std::atoi(e->d_name);
    if (sched_setscheduler(tid, priority > 0 ? SCHED_FIFO : SCHED_OTHER, &sp) != 0) {
      comm[std::strcspn(comm, "\n")] = '\0';
      if (why)
        *why = std::string("sched_setscheduler(") + comm + ", SCHED_FIFO " +
               std::to_string(priority) + "): " + std::strerror(errno);
      closedir(d);
      return -1;
    }
    ++changed;
  }
  closedir(d);
  return changed;
}

DdsTransport::DdsTransport(std::string bus, std::string node, ReceiveConfig rx, DdsOptions options)
    : Transport("dds:" + bus + "/" + node),
      bus_(std::move(bus)),
      rx_(std::move(rx)),
      options_(std::move(options)),
      topic_name_(DdsFrameTopicName(bus_)) {
  if (options_.batch == 0) options_.batch = 1;
  if (options_.frames_per_sample == 0 || options_.frames_per_sample > kDdsFramesPerSample)
    throw BusError("dds: frames per sample " + std::to_string(options_.frames_per_sample) +
                   " is not in 1.." + std::to_string(kDdsFramesPerSample));
  if (bus_.empty()) throw BusError("dds: empty bus name");
}

DdsTransport::~DdsTransport() { Close(); }

void DdsTransport::Open() {
  if (participant_ > 0) return;
  dds_entity_t pub = 0, sub = 0;
  dds_entity_t p = MakeParticipant(options_, &pub, &sub);
  dds_entity_t t = dds_create_topic(p, &rapr_msgs_msg_dds__CanFrames__desc, topic_name_.c_str(),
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
  // Write batching (Cyclone's Internal/WriteBatch): dds_write queues the sample in the writer's
  // message, Send flushes once per span. Cyclone 0.10 has only a process-wide switch
  // (dds_write_set_batch, which also switches the existing writers), so the last endpoint opened
  // decides, and every writer of ours flushes after its writes (Send, DdsObserver::Publish).
  dds_write_set_batch(options_.write_batch);
  dds_entity_t w = dds_create_writer(pub, t, q, nullptr);
  dds_listener_t* listener = nullptr;
  if (callback_) {
    callback_frames_.assign(kDdsFramesPerSample, TimedFrame{});
    listener = dds_create_listener(this);
    dds_lset_data_available(listener, &DdsTransport::OnDataAvailable);
  }
  // The sample buffers must exist before the reader can call the listener. Each sample's frame
  // sequence points into rx_elems_ (maximum kDdsFramesPerSample, not released): Cyclone
  // deserialises into it without allocating.
  const size_t b = options_.batch;
  samples_.assign(b * sizeof(CanFramesSample), 0);
  rx_elems_.assign(b * kDdsFramesPerSample * sizeof(CanFrameElem), 0);
  sample_ptrs_.resize(b);
  for (size_t i = 0; i < b; ++i) {
    auto* smp = reinterpret_cast<CanFramesSample*>(samples_.data() + i * sizeof(CanFramesSample));
    smp->frames._buffer =
        reinterpret_cast<CanFrameElem*>(rx_elems_.data()) + i * kDdsFramesPerSample;
    smp->frames._maximum = kDdsFramesPerSample;
    smp->frames._length = 0;
    smp->frames._release = false;
    sample_ptrs_[i] = smp;
  }
  infos_.assign(b * sizeof(dds_sample_info_t), 0);
  tx_elems_.assign(kDdsFramesPerSample * sizeof(CanFrameElem), 0);
  pending_.assign(b * kDdsFramesPerSample, TimedFrame{});
  pending_head_ = pending_count_ = 0;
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
  if (options_.recv_priority > 0) {
    std::string why;
    if (SetDdsReceiveThreadPriority(options_.recv_priority, &why) < 0) {
      Close();
      throw BusError(Where("receive threads' priority (recvprio=" +
                               std::to_string(options_.recv_priority) + ") on " + topic_name_,
                           options_) +
                     ": " + why + "; run with CAP_SYS_NICE (or as root), or drop recvprio");
    }
  }
}

bool DdsTransport::WaitReadable(int64_t timeout_ns) noexcept {
  if (participant_ <= 0) return false;
  if (callback_) {  // frames go to the callback: nothing to wait for here
    if (timeout_ns > 0) std::this_thread::sleep_for(std::chrono::nanoseconds(timeout_ns));
    return false;
  }
  if (pending_count_ > 0) return true;  // frames of a sample already taken
  // Polling first (options_.spin_us): a blocked reader needs a cross-CPU wake-up, which costs
  // ~15-65 us on this VM; sched_yield lets Cyclone's receive threads (same SCHED_FIFO priority
  // when inherited) run on this CPU meanwhile.
  const int64_t spin_ns = int64_t{options_.spin_us} * 1000;
  if (spin_ns > 0 && timeout_ns > 0) {
    const int64_t end = MonotonicNs() + std::min(spin_ns, timeout_ns);
    do {
      if (dds_waitset_wait(waitset_, nullptr, 0, 0) > 0) return true;
      sched_yield();
    } while (MonotonicNs() < end);
    timeout_ns -= spin_ns;
    if (timeout_ns <= 0) return false;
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
  // One sample per kDdsFramesPerSample frames (normally one per Send: a cycle's burst on a bus).
  size_t n = 0;
  auto* elems = reinterpret_cast<CanFrameElem*>(tx_elems_.data());
  CanFramesSample s{};
  s.sender_id = sender_id_;
  s.frames._buffer = elems;
  s.frames._maximum = kDdsFramesPerSample;
  s.frames._release = false;
  bool failed = false;
  while (n < frames.size() && !failed) {
    uint32_t k = 0;
    while (k < options_.frames_per_sample && n + k < frames.size()) {
      const TimedFrame& tf = frames[n + k];
      const Frame& f = tf.frame;
      if (!canopen::IsValidLength(f.len, f.is_fd())) {
        SetLastError("Send: invalid frame length", EINVAL);
        failed = true;
        break;
      }
      CanFrameElem& e = elems[k];
      e.can_id = f.can_id;
      e.len = f.len;
      e.flags = f.flags;
      std::memcpy(e.data, f.data, sizeof e.data);
      e.time_ns = tf.time_ns;
      ++k;
    }
    if (k == 0) break;
    s.frames._length = k;
    const dds_return_t rc = dds_write(writer_, &s);
    if (rc != DDS_RETCODE_OK) {
      std::snprintf(last_error_, sizeof last_error_, "%s: dds_write: %s", name_.c_str(),
                    dds_strretcode(rc));
      break;
    }
    n += k;
  }
  // One RTPS message (one sendmsg) for the whole span when write batching is on; a no-op otherwise.
  if (n) dds_write_flush(writer_);
  stats_.tx_frames += n;
  stats_.tx_failed += frames.size() - n;
  if (n) ++stats_.tx_calls;
  return n;
}

void DdsTransport::OnDataAvailable(int32_t reader, void* arg) noexcept {
  auto* self = static_cast<DdsTransport*>(arg);
  auto* infos = reinterpret_cast<dds_sample_info_t*>(self->infos_.data());
  const size_t b = self->options_.batch;
  for (;;) {
    const dds_return_t n =
        dds_take(reader, self->sample_ptrs_.data(), infos, b, static_cast<uint32_t>(b));
    if (n <= 0) break;
    for (dds_return_t i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      const size_t k = self->Unpack(self->sample_ptrs_[i], self->callback_frames_.data());
      if (k) self->callback_(self->callback_ctx_, self->callback_frames_.data(), k);
    }
    if (static_cast<size_t>(n) < b) break;
  }
}

size_t DdsTransport::Receive(Span<TimedFrame> out) noexcept {
  if (participant_ <= 0 || callback_) return 0;
  size_t got = 0;
  while (got < out.size()) {
    if (pending_count_ == 0 && TakeSamples() == 0) break;
    const size_t k = std::min(pending_count_, out.size() - got);
    std::memcpy(static_cast<void*>(&out[got]), &pending_[pending_head_], k * sizeof(TimedFrame));
    pending_head_ += k;
    pending_count_ -= k;
    got += k;
  }
  stats_.rx_frames += got;
  if (got) ++stats_.rx_calls;
  return got;
}

size_t DdsTransport::TakeSamples() noexcept {
  auto* infos = reinterpret_cast<dds_sample_info_t*>(infos_.data());
  pending_head_ = pending_count_ = 0;
  for (;;) {  // until a take yields accepted frames or nothing is left
    const size_t want = options_.batch;
    const dds_return_t n =
        dds_take(reader_, sample_ptrs_.data(), infos, want, static_cast<uint32_t>(want));
    if (n < 0) {
      std::snprintf(last_error_, sizeof last_error_, "%s: dds_take: %s", name_.c_str(),
                    dds_strretcode(n));
      return 0;
    }
    if (n == 0) return 0;
    for (dds_return_t i = 0; i < n; ++i)
      if (infos[i].valid_data)
        pending_count_ += Unpack(sample_ptrs_[i], pending_.data() + pending_count_);
    if (pending_count_ > 0) return pending_count_;
  }
}

size_t DdsTransport::Unpack(const void* sample, TimedFrame* out) noexcept {
  const auto* s = static_cast<const CanFramesSample*>(sample);
  if (s->sender_id == sender_id_) return 0;
  size_t got = 0;
  const uint32_t len = std::min<uint32_t>(s->frames._length, kDdsFramesPerSample);
  for (uint32_t j = 0; j < len; ++j) {
    const CanFrameElem& e = s->frames._buffer[j];
    const bool fd = (e.flags & canopen::kFlagFd) != 0;
    if (!canopen::IsValidLength(e.len, fd)) {
      ++stats_.rx_invalid;
      continue;
    }
    TimedFrame& o = out[got];
    o.frame.can_id = e.can_id;
    o.frame.len = e.len;
    o.frame.flags = e.flags;
    o.frame.res0 = o.frame.res1 = 0;
    std::memcpy(o.frame.data, e.data, sizeof o.frame.data);
    o.time_ns = e.time_ns;
    if (!Accepts(rx_, o.frame)) continue;
    if (o.frame.is_error()) ++stats_.rx_error_frames;
    ++got;
  }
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
  const bool ok = dds_write(cmd_writer_, &m) == DDS_RETCODE_OK;
  dds_write_flush(cmd_writer_);  // when another endpoint switched write batching on
  return ok;
}

bool DdsObserver::Publish(const DriveStateSample& s) noexcept {
  if (participant_ <= 0) return false;
  rapr_msgs_msg_dds__DriveState_ m{s.node_id,         s.statusword,    s.position_actual,
                                   s.velocity_actual, s.torque_actual, s.time_ns};
  const bool ok = dds_write(state_writer_, &m) == DDS_RETCODE_OK;
  dds_write_flush(state_writer_);  // when another endpoint switched write batching on
  return ok;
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
