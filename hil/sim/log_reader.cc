#include "hil/sim/log_reader.h"

#include <zstd.h>

#include <charconv>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>

namespace rapr::sim {

namespace fs = std::filesystem;

int LogTable::index(const std::string& name) const {
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<int>(i);
  return -1;
}

const std::vector<double>& LogTable::col(const std::string& name) const {
  const int i = index(name);
  if (i < 0) throw LogReadError(path + ": no column '" + name + "'");
  return columns[static_cast<size_t>(i)];
}

std::string ResolveLogPath(const std::string& p, const std::string& stem) {
  std::error_code ec;
  if (!fs::is_directory(p, ec)) return p;
  const fs::path plain = fs::path(p) / (stem + ".csv");
  const fs::path zst = fs::path(p) / (stem + ".csv.zst");
  if (fs::exists(plain, ec)) return plain.string();
  if (fs::exists(zst, ec)) return zst.string();
  return plain.string();
}

namespace {

std::string ReadAll(const std::string& path, std::vector<std::string>* warnings) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw LogReadError(path + ": cannot read the log");
  std::string s((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (path.size() > 4 && path.compare(path.size() - 4, 4, ".zst") == 0) {
    // Streaming decompression: a file cut short by a crash decodes up to its last whole block.
    std::unique_ptr<ZSTD_DCtx, size_t (*)(ZSTD_DCtx*)> ctx(ZSTD_createDCtx(), ZSTD_freeDCtx);
    if (!ctx) throw LogReadError(path + ": cannot create a zstd decompressor");
    ZSTD_DCtx* d = ctx.get();
    std::string out;
    std::vector<char> buf(ZSTD_DStreamOutSize());
    ZSTD_inBuffer in{s.data(), s.size(), 0};
    size_t r = 0;
    while (in.pos < in.size) {
      ZSTD_outBuffer o{buf.data(), buf.size(), 0};
      r = ZSTD_decompressStream(d, &o, &in);
      if (ZSTD_isError(r))
        throw LogReadError(path + ": corrupt zstd stream: " + ZSTD_getErrorName(r));
      out.append(buf.data(), o.pos);
      if (o.pos == 0 && r != 0 && in.pos == in.size) break;
    }
    // Drain what is still buffered.
    for (;;) {
      ZSTD_inBuffer none{nullptr, 0, 0};
      ZSTD_outBuffer o{buf.data(), buf.size(), 0};
      const size_t rr = ZSTD_decompressStream(d, &o, &none);
      if (ZSTD_isError(rr) || o.pos == 0) break;
      r = rr;
      out.append(buf.data(), o.pos);
    }
    if (r != 0)
      warnings->push_back(path +
                          ": the zstd stream has no frame end (the log was not closed: a run "
                          "killed or out of disk); read up to its last whole block");
    s.swap(out);
  }
  // A row is whole only with its newline: a log cut short (crash, full disk) keeps whole rows.
  const size_t nl = s.rfind('\n');
  const size_t whole = nl == std::string::npos ? 0 : nl + 1;
  if (whole < s.size()) {
    size_t line = 1;
    for (size_t i = 0; i < whole; ++i) line += s[i] == '\n';
    warnings->push_back(path + ":" + std::to_string(line) + ": torn final row (" +
                        std::to_string(s.size() - whole) +
                        " bytes without a newline: a run killed or out of disk); dropped");
  }
  s.resize(whole);
  return s;
}

}  // namespace

LogTable ReadLog(const std::string& path_or_dir) {
  LogTable t;
  t.path = ResolveLogPath(path_or_dir);
  const std::string text = ReadAll(t.path, &t.warnings);
  const char* p = text.data();
  const char* const end = p + text.size();
  auto line_end = [&](const char* q) {
    while (q < end && *q != '\n') ++q;
    return q;
  };
  // Header.
  const char* e = line_end(p);
  if (p == e) throw LogReadError(t.path + ":1: empty file (no header)");
  {
    std::map<std::string, int> seen;
    const char* c = p;
    for (;;) {
      const char* q = c;
      while (q < e && *q != ',') ++q;
      std::string name(c, q);
      if (!name.empty() && name.back() == '\r') name.pop_back();
      if (name.empty())
        throw LogReadError(t.path + ":1: empty column name (column " +
                           std::to_string(t.names.size() + 1) + ")");
      if (seen.count(name)) throw LogReadError(t.path + ":1: column '" + name + "' twice");
      seen[name] = 1;
      t.names.push_back(name);
      if (q == e) break;
      c = q + 1;
    }
  }
  const size_t nc = t.names.size();
  t.columns.assign(nc, {});
  // Rows.
  size_t line = 1;
  for (p = e + (e < end ? 1 : 0); p < end; p = e + (e < end ? 1 : 0)) {
    ++line;
    e = line_end(p);
    if (e == p || (e == p + 1 && *p == '\r')) continue;  // blank line
    const char* c = p;
    for (size_t j = 0; j < nc; ++j) {
      const char* q = c;
      while (q < e && *q != ',') ++q;
      const char* qe = (q > c && q[-1] == '\r') ? q - 1 : q;
      double v = 0;
      auto r = std::from_chars(c, qe, v);
      if (r.ec != std::errc() || r.ptr != qe)
        throw LogReadError(t.path + ":" + std::to_string(line) + ": column '" + t.names[j] +
                           "': '" + std::string(c, qe) + "' is not a number");
      t.columns[j].push_back(v);
      if (j + 1 < nc) {
        if (q == e)
          throw LogReadError(t.path + ":" + std::to_string(line) + ": " + std::to_string(j + 1) +
                             " cells, the header has " + std::to_string(nc));
        c = q + 1;
      } else if (q != e) {
        throw LogReadError(t.path + ":" + std::to_string(line) + ": more cells than the header's " +
                           std::to_string(nc));
      }
    }
  }
  return t;
}

}  // namespace rapr::sim
