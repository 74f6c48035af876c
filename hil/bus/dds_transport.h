// Cyclone DDS transport: the frames of one bus on the topic rt/rapr/<bus>/can_frames (QoS:
// dds_qos.h), and the typed observer topics (DdsObserver). Needs RAPR_WITH_DDS (RAPR_BUS_HAVE_DDS
// defined).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "hil/bus/dds_qos.h"
#include "hil/bus/transport.h"

namespace rapr::bus {

/// Frames per DDS sample (the bound of CanFrames_::frames in rapr_bus.idl).
inline constexpr uint32_t kDdsFramesPerSample = 64;

/// One endpoint (one DDS participant) on one bus. See Transport for the contract. Send writes the
/// span as one sample (CanFrames_, up to kDdsFramesPerSample frames each; dds_write, reliable,
/// non-blocking) and flushes once; Receive uses dds_take into preallocated samples and applies the
/// ReceiveConfig filters in software (after the take, so filtered frames cost a take but are not
/// returned). Our code allocates nothing per cycle; Cyclone's C core uses malloc internally for
/// serialised samples.
class DdsTransport final : public Transport {
 public:
  DdsTransport(std::string bus, std::string node, ReceiveConfig rx = {}, DdsOptions options = {});
  ~DdsTransport() override;

  /// Creates the participant, topic, writer and reader. @throws BusError naming the domain,
  /// partition and topic with Cyclone's error text (e.g. a bad CYCLONEDDS_URI).
  void Open() override;
  void Close() noexcept override;
  bool is_open() const noexcept override { return participant_ > 0; }
  size_t Send(Span<const TimedFrame> frames) noexcept override;
  size_t Receive(Span<TimedFrame> out) noexcept override;
  bool WaitReadable(int64_t timeout_ns) noexcept override;

  /// Frames delivered in Cyclone's receive thread, without the hop to an application thread (a DDS
  /// listener on data-available, as `ddsperf ... listener` answers): `fn(ctx, frames, n)` is called
  /// there with the accepted frames (filters applied) from a buffer preallocated at Open. Set it
  /// before Open; while it is set, Receive returns nothing and WaitReadable only sleeps its timeout
  /// (no waitset is created). `fn` may call Send (Cyclone permits a write from a listener); the
  /// endpoint must then not be used from another thread at the same time. noexcept, no allocation
  /// in our code.
  using FrameCallback = void (*)(void* ctx, const TimedFrame* frames, size_t n);
  void SetReceiveCallback(FrameCallback fn, void* ctx) noexcept {
    callback_ = fn;
    callback_ctx_ = ctx;
  }

  /// Waits until at least `peers` other endpoints' readers match our writer and their writers match
  /// our reader (DDS discovery), up to `timeout_ms`. Returns true when matched. Not for the cycle
  /// path.
  bool WaitForPeers(int peers, int timeout_ms) noexcept;
  const std::string& topic() const noexcept { return topic_name_; }

 private:
  std::string bus_;
  ReceiveConfig rx_;
  DdsOptions options_;
  std::string topic_name_;
  uint32_t sender_id_ = 0;
  int32_t participant_ = 0, topic_ = 0, writer_ = 0, reader_ = 0, waitset_ = 0, readcond_ = 0;
  std::vector<unsigned char> samples_;   // batch * sizeof(CanFrames_), opaque here
  std::vector<unsigned char> rx_elems_;  // their frame sequences' buffers
  std::vector<void*> sample_ptrs_;
  std::vector<unsigned char> infos_;     // batch * sizeof(dds_sample_info_t)
  std::vector<unsigned char> tx_elems_;  // kDdsFramesPerSample CanFrame_ for Send
  // Accepted frames of the samples taken last, not yet returned by Receive.
  std::vector<TimedFrame> pending_;
  size_t pending_head_ = 0, pending_count_ = 0;
  FrameCallback callback_ = nullptr;
  void* callback_ctx_ = nullptr;
  std::vector<TimedFrame> callback_frames_;  // kDdsFramesPerSample, preallocated at Open
  static void OnDataAvailable(int32_t reader, void* self) noexcept;
  // Takes samples into pending_ until one yields accepted frames; returns pending_count_.
  size_t TakeSamples() noexcept;
  // The frames of one sample that pass the filters (not our own) into out; returns how many.
  size_t Unpack(const void* sample, TimedFrame* out) noexcept;
};

/// Puts this process's Cyclone receive threads ("recv", "recvUC", "recvMC": they take the
/// packets off the sockets and deliver them to the readers) in SCHED_FIFO at `priority` (0:
/// SCHED_OTHER). Cyclone's XML can name only "recv" (Threads/Thread[@name=recv]; "recvUC" is
/// rejected as an unknown thread), and its threads otherwise inherit the policy of the thread that
/// created the first participant. Call after Open. Returns the number of threads changed, or -1
/// with *why (e.g. EPERM).
int SetDdsReceiveThreadPriority(int priority, std::string* why = nullptr);

/// The decoded observer samples (rapr_msgs::msg::dds_::DriveCommand_ / DriveState_).
struct DriveCommandSample {
  uint8_t node_id = 0;
  uint16_t controlword = 0;      ///< 6040h
  int8_t mode_of_operation = 0;  ///< 6060h
  int32_t target_position = 0;   ///< 607Ah
  int32_t target_velocity = 0;   ///< 60FFh
  int16_t target_torque = 0;     ///< 6071h
  int64_t time_ns = 0;
};
struct DriveStateSample {
  uint8_t node_id = 0;
  uint16_t statusword = 0;      ///< 6041h
  int32_t position_actual = 0;  ///< 6064h
  int32_t velocity_actual = 0;  ///< 606Ch
  int16_t torque_actual = 0;    ///< 6077h
  int64_t time_ns = 0;
};

/// Publishes (or, with `subscribe`, also reads) the typed observer topics of one bus, for ROS 2
/// tools and loggers. Best effort; Publish* never block, never allocate in our code, never throw.
class DdsObserver {
 public:
  DdsObserver(std::string bus, DdsOptions options = {}, bool subscribe = false);
  ~DdsObserver();
  DdsObserver(const DdsObserver&) = delete;
  DdsObserver& operator=(const DdsObserver&) = delete;
  /// @throws BusError as DdsTransport::Open.
  void Open();
  void Close() noexcept;
  bool Publish(const DriveCommandSample& s) noexcept;
  bool Publish(const DriveStateSample& s) noexcept;
  /// With subscribe: takes up to out.size() samples; returns how many.
  size_t Take(Span<DriveCommandSample> out) noexcept;
  size_t Take(Span<DriveStateSample> out) noexcept;
  /// Waits until the writers of both topics match at least one reader elsewhere (or `timeout_ms`).
  bool WaitForReaders(int timeout_ms) noexcept;

 private:
  std::string bus_;
  DdsOptions options_;
  bool subscribe_;
  int32_t participant_ = 0, cmd_writer_ = 0, state_writer_ = 0, cmd_reader_ = 0, state_reader_ = 0;
};

}  // namespace rapr::bus
