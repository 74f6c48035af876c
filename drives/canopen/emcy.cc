#include "drives/canopen/emcy.h"

namespace rapr::canopen {

bool DecodeEmcy(const Frame& f, EmcyMessage* out) noexcept {
  uint16_t id = f.cob_id();
  if (id <= 0x080 || id > 0x0FF || f.len != 8 || f.is_rtr()) return false;
  out->node_id = static_cast<uint8_t>(id - 0x080);
  out->code = GetU16(f.data);
  out->error_register = f.data[2];
  for (int i = 0; i < 5; ++i) out->manufacturer[i] = f.data[3 + i];
  return true;
}

void EmcyProducer::Raise(uint16_t code, uint8_t reg_bits, uint16_t info) noexcept {
  error_register |= reg_bits;
  if (reg_bits) error_register |= kErrRegGeneric;
  for (int i = kHistory - 1; i > 0; --i) history[i] = history[i - 1];
  history[0] = code | (static_cast<uint32_t>(info) << 16);
  if (history_count < kHistory) ++history_count;
  if (pending_ < queue_.size()) queue_[pending_++] = {code, error_register, info};
}

void EmcyProducer::Clear(uint8_t reg_bits) noexcept {
  uint8_t before = error_register;
  error_register &= static_cast<uint8_t>(~reg_bits);
  if ((error_register & ~kErrRegGeneric) == 0) error_register = 0;
  if (before != 0 && error_register == 0 && pending_ < queue_.size())
    queue_[pending_++] = {kEmcyNoError, 0, 0};
}

void EmcyProducer::SendPending(FrameSink& tx) noexcept {
  for (uint8_t i = 0; i < pending_; ++i) {
    if ((cob_id & 0x80000000u) == 0) {
      uint8_t d[8] = {};
      PutU16(d, queue_[i].code);
      d[2] = queue_[i].reg;
      PutU16(d + 3, queue_[i].info);
      tx.Send(MakeFrame(static_cast<uint16_t>(cob_id & 0x7FF), d, 8));
      ++sent_;
    }
  }
  pending_ = 0;
}

}  // namespace rapr::canopen
