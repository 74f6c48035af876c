#include "drives/canopen/sdo_client.h"

#include <algorithm>
#include <cstring>

#include "drives/canopen/od.h"
#include "drives/canopen/sdo_server.h"

namespace rapr::canopen {

void SdoClient::Send(FrameSink& tx, const uint8_t* d) noexcept {
  tx.Send(MakeFrame(static_cast<uint16_t>(0x600 + node_id_), d, 8));
  since_us_ = 0;
}

void SdoClient::Fail(uint32_t code, FrameSink& tx) noexcept {
  tx.Send(MakeSdoAbort(static_cast<uint16_t>(0x600 + node_id_), index_, sub_, code));
  abort_ = code;
  status_ = Status::kAborted;
  phase_ = Phase::kNone;
}

uint32_t SdoClient::value_u32() const noexcept {
  uint8_t b[4] = {};
  std::memcpy(b, buf_.data(), std::min<size_t>(size_, 4));
  return GetU32(b);
}

bool SdoClient::StartUpload(uint16_t index, uint8_t sub, FrameSink& tx) noexcept {
  if (busy()) return false;
  index_ = index;
  sub_ = sub;
  size_ = 0;
  abort_ = 0;
  status_ = Status::kBusy;
  phase_ = Phase::kInitUpload;
  uint8_t d[8] = {0x40};
  PutU16(d + 1, index);
  d[3] = sub;
  Send(tx, d);
  return true;
}

bool SdoClient::StartDownload(uint16_t index, uint8_t sub, const uint8_t* data, size_t len,
                              FrameSink& tx, bool segmented) noexcept {
  if (busy() || len > kBufferSize) return false;
  index_ = index;
  sub_ = sub;
  size_ = len;
  offset_ = 0;
  toggle_ = 0;
  abort_ = 0;
  if (len) std::memcpy(buf_.data(), data, len);
  status_ = Status::kBusy;
  phase_ = Phase::kInitDownload;
  uint8_t d[8] = {};
  PutU16(d + 1, index);
  d[3] = sub;
  if (len <= 4 && len > 0 && !segmented) {
    d[0] = static_cast<uint8_t>(0x23 | ((4 - len) << 2));
    std::memcpy(d + 4, data, len);
    size_ = 0;  // nothing left to send
  } else {
    d[0] = 0x21;
    PutU32(d + 4, static_cast<uint32_t>(len));
  }
  Send(tx, d);
  return true;
}

bool SdoClient::StartDownloadU32(uint16_t index, uint8_t sub, uint32_t v, size_t len,
                                 FrameSink& tx) noexcept {
  uint8_t b[4];
  PutU32(b, v);
  return StartDownload(index, sub, b, len, tx);
}

void SdoClient::SendRaw(const uint8_t d[8], FrameSink& tx) noexcept {
  status_ = Status::kBusy;
  phase_ = Phase::kRaw;
  abort_ = 0;
  index_ = GetU16(d + 1);
  sub_ = d[3];
  Send(tx, d);
}

void SdoClient::SendNextSegment(FrameSink& tx) noexcept {
  size_t n = std::min<size_t>(7, size_ - offset_);
  bool last = offset_ + n >= size_;
  uint8_t d[8] = {};
  d[0] = static_cast<uint8_t>((toggle_ << 4) | ((7 - n) << 1) | (last ? 1 : 0));
  std::memcpy(d + 1, buf_.data() + offset_, n);
  offset_ += n;
  Send(tx, d);
}

void SdoClient::OnFrame(const Frame& f, FrameSink& tx) noexcept {
  if (f.cob_id() != 0x580 + node_id_ || status_ != Status::kBusy) return;
  if (f.len != 8) return;
  last_ = f;
  const uint8_t cmd = f.data[0];
  const uint8_t scs = cmd >> 5;
  if (phase_ == Phase::kRaw) {
    abort_ = scs == kCcsAbort ? GetU32(f.data + 4) : 0;
    status_ = scs == kCcsAbort ? Status::kAborted : Status::kDone;
    phase_ = Phase::kNone;
    return;
  }
  if (scs == kCcsAbort) {
    abort_ = GetU32(f.data + 4);
    status_ = Status::kAborted;
    phase_ = Phase::kNone;
    return;
  }
  switch (phase_) {
    case Phase::kInitUpload: {
      if (scs != 2) return Fail(kAbortCommand, tx);
      if (cmd & 0x02) {  // expedited
        size_ = (cmd & 0x01) ? 4 - ((cmd >> 2) & 3) : 4;
        std::memcpy(buf_.data(), f.data + 4, size_);
        status_ = Status::kDone;
        phase_ = Phase::kNone;
        return;
      }
      size_ = 0;
      offset_ = (cmd & 0x01) ? GetU32(f.data + 4) : kBufferSize;  // indicated size
      if (offset_ > kBufferSize) return Fail(kAbortOutOfMemory, tx);
      toggle_ = 0;
      phase_ = Phase::kUploadSeg;
      uint8_t d[8] = {static_cast<uint8_t>(0x60 | (toggle_ << 4))};
      return Send(tx, d);
    }
    case Phase::kUploadSeg: {
      if (scs != 0) return Fail(kAbortCommand, tx);
      if (((cmd >> 4) & 1) != toggle_) return Fail(kAbortToggle, tx);
      size_t n = 7 - ((cmd >> 1) & 7);
      if (size_ + n > kBufferSize) return Fail(kAbortOutOfMemory, tx);
      std::memcpy(buf_.data() + size_, f.data + 1, n);
      size_ += n;
      toggle_ ^= 1;
      if (cmd & 0x01) {
        status_ = Status::kDone;
        phase_ = Phase::kNone;
        return;
      }
      uint8_t d[8] = {static_cast<uint8_t>(0x60 | (toggle_ << 4))};
      return Send(tx, d);
    }
    case Phase::kInitDownload: {
      if (scs != 3) return Fail(kAbortCommand, tx);
      if (size_ == 0) {
        status_ = Status::kDone;
        phase_ = Phase::kNone;
        return;
      }
      phase_ = Phase::kDownloadSeg;
      return SendNextSegment(tx);
    }
    case Phase::kDownloadSeg: {
      if (scs != 1) return Fail(kAbortCommand, tx);
      if (((cmd >> 4) & 1) != toggle_) return Fail(kAbortToggle, tx);
      toggle_ ^= 1;
      if (offset_ >= size_) {
        status_ = Status::kDone;
        phase_ = Phase::kNone;
        return;
      }
      return SendNextSegment(tx);
    }
    default:
      return;
  }
}

void SdoClient::ProcessTransfer(uint32_t elapsed_us, FrameSink& tx) noexcept {
  since_us_ += elapsed_us;
  if (since_us_ >= timeout_us) {
    if (phase_ != Phase::kRaw)
      tx.Send(MakeSdoAbort(static_cast<uint16_t>(0x600 + node_id_), index_, sub_, kAbortTimeout));
    abort_ = kAbortTimeout;
    status_ = Status::kTimeout;
    phase_ = Phase::kNone;
  }
}

}  // namespace rapr::canopen
