// SDO server (CiA 301 §7.2.4): expedited and segmented upload/download on 0x600+n / 0x580+n, with
// toggle checking, a transfer timeout and the abort codes of od.h. Block transfer is not supported
// (answered with abort 0x05040001).
#pragma once

#include <array>
#include <cstdint>

#include "drives/canopen/cob_id.h"
#include "drives/canopen/od.h"

namespace rapr::canopen {

/// SDO command specifiers (bits 7..5 of byte 0).
enum SdoCcs : uint8_t {
  kCcsDownloadSegment = 0,
  kCcsInitiateDownload = 1,
  kCcsInitiateUpload = 2,
  kCcsUploadSegment = 3,
  kCcsAbort = 4,
  kCcsBlockUpload = 5,
  kCcsBlockDownload = 6,
};

/// Builds an SDO abort frame.
Frame MakeSdoAbort(uint16_t cob_id, uint16_t index, uint8_t sub, uint32_t code) noexcept;

class SdoServer {
 public:
  static constexpr size_t kBufferSize = 256;
  using WrittenFn = void (*)(void* ctx, uint16_t index, uint8_t sub);

  SdoServer(ObjectDictionary* od, uint8_t node_id) noexcept : od_(od), node_id_(node_id) {}

  /// Called after every successful download, to let the owner apply the new value.
  void SetWrittenCallback(WrittenFn fn, void* ctx) noexcept {
    written_ = fn;
    written_ctx_ = ctx;
  }
  uint16_t rx_cob_id() const noexcept { return static_cast<uint16_t>(0x600 + node_id_); }
  uint16_t tx_cob_id() const noexcept { return static_cast<uint16_t>(0x580 + node_id_); }

  /// Handles a frame on rx_cob_id(); answers on tx. Frames not 8 bytes long are ignored and
  /// counted.
  void OnFrame(const Frame& f, FrameSink& tx) noexcept;
  /// Advances the segmented-transfer timeout; on expiry sends abort 0x05040000.
  void Process(uint32_t elapsed_us, FrameSink& tx) noexcept {
    if (state_ != State::kIdle) ProcessTransfer(elapsed_us, tx);  // idle: nothing (inline)
  }
  void Reset() noexcept { state_ = State::kIdle; }

  uint32_t timeout_us = 1000000;
  uint32_t ignored_frames() const noexcept { return ignored_; }
  uint32_t aborts_sent() const noexcept { return aborts_; }
  uint32_t last_abort() const noexcept { return last_abort_; }

 private:
  void ProcessTransfer(uint32_t elapsed_us, FrameSink& tx) noexcept;
  enum class State : uint8_t { kIdle, kDownload, kUpload };
  void Abort(FrameSink& tx, uint16_t index, uint8_t sub, uint32_t code) noexcept;
  void InitiateDownload(const Frame& f, FrameSink& tx) noexcept;
  void DownloadSegment(const Frame& f, FrameSink& tx) noexcept;
  void InitiateUpload(const Frame& f, FrameSink& tx) noexcept;
  void UploadSegment(const Frame& f, FrameSink& tx) noexcept;
  void Send(FrameSink& tx, const uint8_t* d) noexcept;

  ObjectDictionary* od_;
  uint8_t node_id_;
  WrittenFn written_ = nullptr;
  void* written_ctx_ = nullptr;
  State state_ = State::kIdle;
  uint16_t index_ = 0;
  uint8_t sub_ = 0;
  uint8_t toggle_ = 0;
  size_t size_indicated_ = 0;  ///< download: 0 = not indicated
  size_t offset_ = 0;
  size_t total_ = 0;
  uint64_t since_us_ = 0;
  std::array<uint8_t, kBufferSize> buf_{};
  uint32_t ignored_ = 0, aborts_ = 0, last_abort_ = 0;
};

}  // namespace rapr::canopen
