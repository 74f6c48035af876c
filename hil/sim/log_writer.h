// Writers of a run's logs: the per-tick log (log_schema.h's columns) and the optional qpos log.
//
// Formats (chosen by the file name): `.csv` plain text, `.csv.zst` the same text compressed with
// zstd (pandas reads it as is: `pd.read_csv("log.csv.zst")`; `zstdcat log.csv.zst`). Rows are
// formatted into a buffer and written every `flush_rows` rows (default 200 = 0.1 s at 2 kHz) and
// on Close(), so the tick path makes no system call except at a flush; a zstd flush ends a block,
// so after a crash (even kill -9) the file is readable up to the last flush: at most flush_rows
// rows are lost. A failed write (full disk, removed folder) is kept as error(): later rows are
// dropped, the rows already written stay readable, and the run reports it.
#pragma once

#include <array>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "hil/sim/log_schema.h"

namespace rapr::sim {

/// A buffered CSV text sink, optionally zstd-compressed (by the path's `.zst` suffix).
class CsvSink {
 public:
  CsvSink();
  ~CsvSink();
  CsvSink(const CsvSink&) = delete;
  CsvSink& operator=(const CsvSink&) = delete;

  /// Creates the file and writes the header line. `row_chars`: the longest row (buffer sizing).
  /// @return false with the reason (naming the file) in *error.
  bool Open(const std::string& path, const std::vector<std::string>& names, size_t row_chars,
            int flush_rows, std::string* error);
  /// A buffer of at least row_chars characters for the next row; Commit(n) adds it. noexcept.
  char* RowBuffer() noexcept;
  void Commit(size_t n) noexcept;
  /// Writes what is buffered. @return false once a write failed (see error()).
  bool Flush() noexcept;
  /// Flushes, ends the zstd frame and closes. @return false when any write failed.
  bool Close() noexcept;
  bool is_open() const noexcept { return f_ != nullptr; }
  bool failed() const noexcept { return failed_; }
  /// The first write error ("PATH: write failed after N rows: strerror", N = the rows written
  /// before it), or "".
  const std::string& error() const noexcept { return error_; }
  uint64_t rows() const noexcept { return rows_; }
  /// The longest row RowBuffer() has room for.
  size_t row_chars() const noexcept { return row_chars_; }
  const std::string& path() const noexcept { return path_; }

 private:
  bool WriteOut(const char* data, size_t n, int zstd_mode) noexcept;
  void Fail(const char* what) noexcept;  ///< records the first error (file, rows written, errno)
  FILE* f_ = nullptr;
  std::string path_, error_;
  std::vector<char> buf_, zbuf_;
  size_t used_ = 0, row_chars_ = 0;
  int flush_rows_ = 200, pending_ = 0;
  uint64_t rows_ = 0;
  bool failed_ = false;
  void* zstd_ = nullptr;  // ZSTD_CCtx*
};

/// The per-tick log.
struct LogWriterOptions {
  LogSides sides = LogSides::kAll;
  LogPrecision precision = LogPrecision::kCompact;
  int every_n_ticks =
      1;                 ///< decimation: write ticks 1, 1 + n, 1 + 2n, ... (metrics see every tick)
  int flush_rows = 200;  ///< rows per write (0.1 s at 2 kHz, n = 1)
};

class LogWriter {
 public:
  /// @return false with the reason in *error (cannot create the file, bad options).
  bool Open(const std::string& path, const std::array<std::string, 9>& joints,
            const LogWriterOptions& options, std::string* error);
  /// One tick (written when tick % n == 1 % n). noexcept, allocation-free.
  void Write(const TickRow& row) noexcept;
  bool Close() noexcept { return sink_.Close(); }
  const CsvSink& sink() const noexcept { return sink_; }

 private:
  CsvSink sink_;
  LogWriterOptions opt_;
};

/// MuJoCo's full qpos every N ticks (`qpos.csv[.zst]`: tick, time_s, qpos_0 .. qpos_{nq-1}, exact
/// round-trip numbers), so that a renderer replays a run without re-solving the passive joints.
class QposWriter {
 public:
  bool Open(const std::string& path, int nq, int every_n_ticks, std::string* error);
  /// noexcept, allocation-free. Written when tick % n == 1 % n.
  void Write(uint64_t tick, double time_s, const double* qpos) noexcept;
  bool Close() noexcept { return sink_.Close(); }
  const CsvSink& sink() const noexcept { return sink_; }

 private:
  CsvSink sink_;
  int nq_ = 0, every_ = 1;
  size_t row_chars_ = 0;
};

}  // namespace rapr::sim
