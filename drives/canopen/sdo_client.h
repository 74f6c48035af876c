// SDO client (CiA 301 §7.2.4), non-blocking: expedited and segmented upload/download to one server
// at a time, driven by OnFrame/Process. Used by the master and the conformance suite. No
// allocation.
#pragma once

#include <array>
#include <cstdint>

#include "drives/canopen/cob_id.h"

namespace rapr::canopen {

class SdoClient {
 public:
  static constexpr size_t kBufferSize = 256;
  enum class Status : uint8_t { kIdle, kBusy, kDone, kAborted, kTimeout };

  void SetServer(uint8_t node_id) noexcept { node_id_ = node_id; }
  uint8_t server() const noexcept { return node_id_; }
  uint32_t timeout_us = 100000;

  /// Starts reading index:sub. False when a transfer is in progress.
  bool StartUpload(uint16_t index, uint8_t sub, FrameSink& tx) noexcept;
  /// Starts writing `len` bytes (<= kBufferSize); expedited when len <= 4 unless `segmented`.
  bool StartDownload(uint16_t index, uint8_t sub, const uint8_t* data, size_t len, FrameSink& tx,
                     bool segmented = false) noexcept;
  bool StartDownloadU32(uint16_t index, uint8_t sub, uint32_t v, size_t len,
                        FrameSink& tx) noexcept;
  /// A frame from the bus (only 0x580+server is looked at).
  void OnFrame(const Frame& f, FrameSink& tx) noexcept;
  /// Advances the response timeout; on expiry sends abort 0x05040000 and ends with kTimeout.
  void Process(uint32_t elapsed_us, FrameSink& tx) noexcept {
    if (status_ == Status::kBusy) ProcessTransfer(elapsed_us, tx);  // else nothing (inline)
  }
  /// Sends a raw request frame (conformance: malformed requests) and waits for any answer.
  void SendRaw(const uint8_t d[8], FrameSink& tx) noexcept;

  Status status() const noexcept { return status_; }
  bool busy() const noexcept { return status_ == Status::kBusy; }
  /// Abort code received (kAborted) or sent (kTimeout).
  uint32_t abort_code() const noexcept { return abort_; }
  const uint8_t* data() const noexcept { return buf_.data(); }
  size_t size() const noexcept { return size_; }
  uint32_t value_u32() const noexcept;
  /// The last raw answer (SendRaw).
  const Frame& last_response() const noexcept { return last_; }
  void Reset() noexcept { status_ = Status::kIdle; }

 private:
  void ProcessTransfer(uint32_t elapsed_us, FrameSink& tx) noexcept;
  enum class Phase : uint8_t { kNone, kInitUpload, kUploadSeg, kInitDownload, kDownloadSeg, kRaw };
  void Send(FrameSink& tx, const uint8_t* d) noexcept;
  void SendNextSegment(FrameSink& tx) noexcept;
  void Fail(uint32_t code, FrameSink& tx) noexcept;

  uint8_t node_id_ = 1;
  Status status_ = Status::kIdle;
  Phase phase_ = Phase::kNone;
  uint16_t index_ = 0;
  uint8_t sub_ = 0;
  uint8_t toggle_ = 0;
  size_t size_ = 0, offset_ = 0;
  uint32_t abort_ = 0;
  uint64_t since_us_ = 0;
  std::array<uint8_t, kBufferSize> buf_{};
  Frame last_{};
};

}  // namespace rapr::canopen
