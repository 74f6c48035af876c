#include "hil/sim/log_writer.h"

#include <zstd.h>

#include <cerrno>
#include <charconv>
#include <cstring>

namespace rapr::sim {

CsvSink::CsvSink() = default;
CsvSink::~CsvSink() { Close(); }

bool CsvSink::Open(const std::string& path, const std::vector<std::string>& names, size_t row_chars,
                   int flush_rows, std::string* error) {
  Close();
  path_ = path;
  error_.clear();
  failed_ = false;
  rows_ = 0;
  pending_ = 0;
  used_ = 0;
  if (flush_rows < 1) {
    *error = path + ": flush_rows must be >= 1";
    return false;
  }
  flush_rows_ = flush_rows;
  row_chars_ = row_chars;
  f_ = std::fopen(path.c_str(), "wb");
  if (!f_) {
    *error = path + ": cannot write the log: " + std::strerror(errno);
    return false;
  }
  std::setvbuf(f_, nullptr, _IONBF, 0);  // we buffer ourselves
  const bool zst = path.size() > 4 && path.compare(path.size() - 4, 4, ".zst") == 0;
  if (zst) {
    ZSTD_CCtx* c = ZSTD_createCCtx();
    if (!c) {
      std::fclose(f_);
      f_ = nullptr;
      *error = path + ": cannot create a zstd compressor";
      return false;
    }
    // Level 1, by measurement (rapr bench log): as small as level 3 with 200-row flushes, ~30 %
    // cheaper per tick.
    ZSTD_CCtx_setParameter(c, ZSTD_c_compressionLevel, 1);
    zstd_ = c;
    zbuf_.resize(ZSTD_CStreamOutSize());
  }
  // Header and the rows of one flush.
  std::string header;
  for (size_t i = 0; i < names.size(); ++i) header += (i ? "," : "") + names[i];
  header += "\n";
  buf_.resize(header.size() + static_cast<size_t>(flush_rows_ + 1) * row_chars_);
  std::memcpy(buf_.data(), header.data(), header.size());
  used_ = header.size();
  if (!Flush()) {
    *error = error_;
    return false;
  }
  return true;
}

char* CsvSink::RowBuffer() noexcept {
  if (used_ + row_chars_ > buf_.size()) Flush();
  return buf_.data() + used_;
}

void CsvSink::Commit(size_t n) noexcept {
  used_ += n;
  ++rows_;
  if (++pending_ >= flush_rows_) Flush();
}

bool CsvSink::WriteOut(const char* data, size_t n, int mode) noexcept {
  if (!zstd_) return std::fwrite(data, 1, n, f_) == n;
  ZSTD_inBuffer in{data, n, 0};
  for (;;) {
    ZSTD_outBuffer out{zbuf_.data(), zbuf_.size(), 0};
    const size_t left = ZSTD_compressStream2(static_cast<ZSTD_CCtx*>(zstd_), &out, &in,
                                             static_cast<ZSTD_EndDirective>(mode));
    if (ZSTD_isError(left)) return false;
    if (out.pos && std::fwrite(zbuf_.data(), 1, out.pos, f_) != out.pos) return false;
    if (mode == ZSTD_e_continue ? in.pos == in.size : left == 0) return true;
  }
}

bool CsvSink::Flush() noexcept {
  if (!f_) return false;
  if (failed_) {
    used_ = 0;
    pending_ = 0;
    return false;
  }
  const uint64_t pending = static_cast<uint64_t>(pending_);
  const bool ok = WriteOut(buf_.data(), used_, ZSTD_e_flush) && std::fflush(f_) == 0;
  used_ = 0;
  pending_ = 0;
  if (!ok) {
    rows_ -= pending;  // those were not written
    Fail("write failed");
  }
  return ok;
}

void CsvSink::Fail(const char* what) noexcept {
  failed_ = true;
  if (!error_.empty()) return;  // the first error is the one to report
  char msg[200];
  std::snprintf(msg, sizeof msg, ": %s after %llu rows: %s", what,
                static_cast<unsigned long long>(rows_), std::strerror(errno));
  try {
    error_ = path_ + msg;
  } catch (...) {
  }
}

bool CsvSink::Close() noexcept {
  if (!f_) return !failed_;
  Flush();
  if (zstd_ && !failed_ && !WriteOut("", 0, ZSTD_e_end)) Fail("the end of the zstd frame failed");
  if (std::fclose(f_) != 0 && !failed_) Fail("close failed");
  f_ = nullptr;
  if (zstd_) ZSTD_freeCCtx(static_cast<ZSTD_CCtx*>(zstd_));
  zstd_ = nullptr;
  return !failed_;
}

bool LogWriter::Open(const std::string& path, const std::array<std::string, 9>& joints,
                     const LogWriterOptions& o, std::string* error) {
  if (o.every_n_ticks < 1) {
    *error = path + ": log decimation (every N ticks) must be >= 1";
    return false;
  }
  opt_ = o;
  return sink_.Open(path, LogColumnNames(joints, o.sides), LogRowMaxChars(o.sides), o.flush_rows,
                    error);
}

void LogWriter::Write(const TickRow& row) noexcept {
  if (!sink_.is_open() || sink_.failed()) return;
  const uint64_t n = static_cast<uint64_t>(opt_.every_n_ticks);
  if (n > 1 && row.tick % n != 1 % n) return;
  char* p = sink_.RowBuffer();
  sink_.Commit(FormatLogRow(row, opt_.sides, opt_.precision, p, sink_.row_chars()));
}

bool QposWriter::Open(const std::string& path, int nq, int every_n, std::string* error) {
  if (every_n < 1) {
    *error = path + ": qpos logging every N ticks needs N >= 1";
    return false;
  }
  nq_ = nq;
  every_ = every_n;
  std::vector<std::string> names = {"tick", "time_s"};
  for (int i = 0; i < nq; ++i) names.push_back("qpos_" + std::to_string(i));
  row_chars_ = static_cast<size_t>(nq + 2) * 32 + 2;
  return sink_.Open(path, names, row_chars_, std::max(1, 200 / every_n), error);
}

void QposWriter::Write(uint64_t tick, double time_s, const double* qpos) noexcept {
  if (!sink_.is_open() || sink_.failed()) return;
  const uint64_t n = static_cast<uint64_t>(every_);
  if (n > 1 && tick % n != 1 % n) return;
  char* const b = sink_.RowBuffer();
  char* p = b;
  char* const end = b + row_chars_;
  p = std::to_chars(p, end, static_cast<unsigned long long>(tick)).ptr;
  *p++ = ',';
  p = std::to_chars(p, end, time_s).ptr;
  for (int i = 0; i < nq_; ++i) {
    *p++ = ',';
    p = std::to_chars(p, end, qpos[i]).ptr;
  }
  *p++ = '\n';
  sink_.Commit(static_cast<size_t>(p - b));
}

}  // namespace rapr::sim
