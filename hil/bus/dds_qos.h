// Cyclone DDS topics and QoS of the rapr-bench bus, and why.
//
// Topics (names the ROS 2 way: "rt/" prefix = a ROS 2 topic; types rapr_msgs::msg::dds_::<T>_):
//   rt/rapr/<bus>/can_frames      CanFrames_     every frame of bus <bus>, mirroring SocketCAN; one
//                                                sample = one sender's burst (one Transport::Send)
//   rt/rapr/<bus>/drive_command   DriveCommand_  observers only: what the master commanded (6040h
//   ...) rt/rapr/<bus>/drive_state     DriveState_    observers only: what each drive reported
//   (6041h ...)
//
// Frame topic QoS (the bus itself):
//   RELIABLE, max_blocking_time 0  a CAN bus retransmits until acknowledged; lockstep needs every
//   frame.
//                                  Writers never block (KEEP_LAST below), so Send stays
//                                  non-blocking.
//   KEEP_LAST(kFrameHistoryDepth)  writer and reader history; one cycle is ~19 frames per bus, the
//   depth
//                                  covers more than 50 cycles of backlog before the oldest are
//                                  replaced.
//   VOLATILE                       a late joiner must not replay old cycles (CAN has no memory
//   either). ignore_local = PARTICIPANT     like CAN_RAW_RECV_OWN_MSGS=0: an endpoint does not get
//   its own frames
//                                  (each DdsTransport has its own participant).
//   partition = DdsOptions::partition and domain = DdsOptions::domain_id, so two benches on one
//   host
//                                  never cross (set both per bench; e.g. partition
//                                  "rapr-<user>-<bench>").
//
// Observer topic QoS: BEST_EFFORT, KEEP_LAST(1), VOLATILE — observers must never slow the bus down.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace rapr::bus {

inline constexpr int32_t kFrameHistoryDepth = 1024;

/// Where a DDS endpoint lives.
struct DdsOptions {
  uint32_t domain_id = 0;          ///< DDS domain; also CYCLONEDDS_URI selects the network config
  std::string partition = "rapr";  ///< publisher/subscriber partition
  size_t batch = 16;               ///< samples per dds_take call (buffers preallocated at Open)
  /// Frames per sample, 1..64 (kDdsFramesPerSample): a Send's span goes out as samples of up to
  /// this many frames. 64 (default): one sample per burst. 1: one sample per frame, as before
  /// (kept to measure the difference). Spec parameter `framespersample=N`.
  uint32_t frames_per_sample = 64;
  /// Cyclone write batching (Internal/WriteBatch): the samples of one Send go out as one RTPS
  /// message (one UDP datagram). Process-wide in Cyclone 0.10 (dds_write_set_batch, which also
  /// switches existing writers): the last endpoint opened decides, and every writer of ours flushes
  /// after its writes (Send, DdsObserver::Publish). Spec parameter `writebatch=0|1`. Off by
  /// default: with one sample per burst it saves nothing (one sample per flush), and it measured a
  /// little slower on the frame ping-pong (hil/bus/README.md).
  bool write_batch = false;
  /// > 0: Open puts this process's Cyclone receive threads in SCHED_FIFO at this priority
  /// (SetDdsReceiveThreadPriority; Open throws BusError when not permitted). 0: left as created
  /// (they inherit the policy of the thread that created the process's first participant). Spec
  /// parameter `recvprio=N`.
  int recv_priority = 0;
  /// > 0: WaitReadable polls (sched_yield between polls) for up to this long before it blocks on
  /// the waitset: no wake-up on the path when the frames come within the window, at the price of
  /// a CPU busy meanwhile. For real-time runs (the split pair: SYNC -> last feedback p50 ~205 ->
  /// ~125 us here, hil/bus/README.md). 0 (default): block at once. Spec parameter `spinus=N`
  /// (0..2000).
  uint32_t spin_us = 0;
};

/// "rt/rapr/<bus>/can_frames" etc.
std::string DdsFrameTopicName(const std::string& bus);
std::string DdsCommandTopicName(const std::string& bus);
std::string DdsStateTopicName(const std::string& bus);

}  // namespace rapr::bus
