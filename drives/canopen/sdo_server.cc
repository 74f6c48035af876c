#include "drives/canopen/sdo_server.h"

#include <algorithm>
#include <cstring>

namespace rapr::canopen {

Frame MakeSdoAbort(uint16_t cob_id, uint16_t index, uint8_t sub, uint32_t code) noexcept {
  uint8_t d[8] = {0x80};
  PutU16(d + 1, index);
  d[3] = sub;
  PutU32(d + 4, code);
  return MakeFrame(cob_id, d, 8);
}

void SdoServer::Send(FrameSink& tx, const uint8_t* d) noexcept {
  tx.Send(MakeFrame(tx_cob_id(), d, 8));
}

void SdoServer::Abort(FrameSink& tx, uint16_t index, uint8_t sub, uint32_t code) noexcept {
  tx.Send(MakeSdoAbort(tx_cob_id(), index, sub, code));
  state_ = State::kIdle;
  ++aborts_;
  last_abort_ = code;
}

void SdoServer::OnFrame(const Frame& f, FrameSink& tx) noexcept {
  if (f.len != 8 || f.is_rtr()) {
    ++ignored_;
    return;
  }
  uint8_t ccs = f.data[0] >> 5;
  switch (ccs) {
    case kCcsInitiateDownload:
      InitiateDownload(f, tx);
      break;
    case kCcsDownloadSegment:
      DownloadSegment(f, tx);
      break;
    case kCcsInitiateUpload:
      InitiateUpload(f, tx);
      break;
    case kCcsUploadSegment:
      UploadSegment(f, tx);
      break;
    case kCcsAbort:
      state_ = State::kIdle;
      break;  // client aborted: no answer
    default:
      Abort(tx, GetU16(f.data + 1), f.data[3], kAbortCommand);
      break;
  }
}

void SdoServer::InitiateDownload(const Frame& f, FrameSink& tx) noexcept {
  uint16_t index = GetU16(f.data + 1);
  uint8_t sub = f.data[3];
  state_ = State::kIdle;  // a new initiate ends any transfer in progress
  uint32_t abort = 0;
  OdEntry* e = od_->Find(index, sub, &abort);
  if (e == nullptr) return Abort(tx, index, sub, abort);
  if (!e->writable()) return Abort(tx, index, sub, kAbortReadOnly);
  bool expedited = f.data[0] & 0x02;
  bool size_ind = f.data[0] & 0x01;
  if (expedited) {
    size_t n = size_ind ? 4 - ((f.data[0] >> 2) & 0x03) : (e->is_integer() ? e->size : 4);
    if (e->is_integer() && n != e->size) return Abort(tx, index, sub, kAbortLength);
    uint32_t a = od_->Write(*e, f.data + 4, n);
    if (a != kAbortNone) return Abort(tx, index, sub, a);
    if (written_) written_(written_ctx_, index, sub);
    uint8_t d[8] = {0x60};
    PutU16(d + 1, index);
    d[3] = sub;
    return Send(tx, d);
  }
  size_indicated_ = size_ind ? GetU32(f.data + 4) : 0;
  if (size_ind) {
    if (e->is_integer() && size_indicated_ != e->size) return Abort(tx, index, sub, kAbortLength);
    if (size_indicated_ > e->size || size_indicated_ > kBufferSize)
      return Abort(tx, index, sub, kAbortLengthHigh);
  }
  state_ = State::kDownload;
  index_ = index;
  sub_ = sub;
  toggle_ = 0;
  offset_ = 0;
  since_us_ = 0;
  uint8_t d[8] = {0x60};
  PutU16(d + 1, index);
  d[3] = sub;
  Send(tx, d);
}

void SdoServer::DownloadSegment(const Frame& f, FrameSink& tx) noexcept {
  if (state_ != State::kDownload) return Abort(tx, 0, 0, kAbortCommand);
  uint8_t t = (f.data[0] >> 4) & 1;
  if (t != toggle_) return Abort(tx, index_, sub_, kAbortToggle);
  size_t n = 7 - ((f.data[0] >> 1) & 0x07);
  bool last = f.data[0] & 0x01;
  if (offset_ + n > kBufferSize) return Abort(tx, index_, sub_, kAbortLengthHigh);
  std::memcpy(buf_.data() + offset_, f.data + 1, n);
  offset_ += n;
  since_us_ = 0;
  uint8_t d[8] = {static_cast<uint8_t>(0x20 | (toggle_ << 4))};
  toggle_ ^= 1;
  if (last) {
    state_ = State::kIdle;
    if (size_indicated_ != 0 && offset_ != size_indicated_)
      return Abort(tx, index_, sub_, kAbortLength);
    OdEntry* e = od_->Find(index_, sub_);
    if (e == nullptr) return Abort(tx, index_, sub_, kAbortNoObject);
    uint32_t a = od_->Write(*e, buf_.data(), offset_);
    if (a != kAbortNone) return Abort(tx, index_, sub_, a);
    if (written_) written_(written_ctx_, index_, sub_);
  }
  Send(tx, d);
}

void SdoServer::InitiateUpload(const Frame& f, FrameSink& tx) noexcept {
  uint16_t index = GetU16(f.data + 1);
  uint8_t sub = f.data[3];
  state_ = State::kIdle;
  uint32_t abort = 0;
  const OdEntry* e = od_->Find(index, sub, &abort);
  if (e == nullptr) return Abort(tx, index, sub, abort);
  size_t n = od_->Read(*e, buf_.data(), kBufferSize, &abort);
  if (abort != kAbortNone) return Abort(tx, index, sub, abort);
  uint8_t d[8] = {};
  PutU16(d + 1, index);
  d[3] = sub;
  if (n <= 4 && n > 0) {
    d[0] = static_cast<uint8_t>(0x43 | ((4 - n) << 2));
    std::memcpy(d + 4, buf_.data(), n);
    return Send(tx, d);
  }
  d[0] = 0x41;
  PutU32(d + 4, static_cast<uint32_t>(n));
  state_ = State::kUpload;
  index_ = index;
  sub_ = sub;
  toggle_ = 0;
  offset_ = 0;
  total_ = n;
  since_us_ = 0;
  Send(tx, d);
}

void SdoServer::UploadSegment(const Frame& f, FrameSink& tx) noexcept {
  if (state_ != State::kUpload) return Abort(tx, 0, 0, kAbortCommand);
  uint8_t t = (f.data[0] >> 4) & 1;
  if (t != toggle_) return Abort(tx, index_, sub_, kAbortToggle);
  size_t n = std::min<size_t>(7, total_ - offset_);
  bool last = offset_ + n >= total_;
  uint8_t d[8] = {};
  d[0] = static_cast<uint8_t>((toggle_ << 4) | ((7 - n) << 1) | (last ? 1 : 0));
  std::memcpy(d + 1, buf_.data() + offset_, n);
  offset_ += n;
  toggle_ ^= 1;
  since_us_ = 0;
  if (last) state_ = State::kIdle;
  Send(tx, d);
}

void SdoServer::ProcessTransfer(uint32_t elapsed_us, FrameSink& tx) noexcept {
  since_us_ += elapsed_us;
  if (since_us_ >= timeout_us) Abort(tx, index_, sub_, kAbortTimeout);
}

}  // namespace rapr::canopen
