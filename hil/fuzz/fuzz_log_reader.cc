// libFuzzer target: the log reader fitting, reports and `rapr metrics` use (hil/sim: ReadLog), on
// plain CSV and, from the same bytes, as a .csv.zst file (corrupt zstd streams). Any input either
// reads or throws LogReadError naming the file; a read table is rectangular.
#include <string>

#include "hil/fuzz/fuzz_common.h"
#include "hil/sim/log_reader.h"

namespace {
void Check(const std::string& path) {
  try {
    rapr::sim::LogTable t = rapr::sim::ReadLog(path);
    if (t.columns.size() != t.names.size()) std::abort();
    for (const auto& c : t.columns)
      if (c.size() != t.rows()) std::abort();
  } catch (const rapr::sim::LogReadError& e) {
    rapr::fuzz::CheckNames(e.what(), path);
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > 0 && data[0] == 0x28) {  // a zstd magic's first byte: read as compressed
    Check(rapr::fuzz::InputFile(data, size, "_log.csv.zst"));
  } else {
    Check(rapr::fuzz::InputFile(data, size, "_log.csv"));
  }
  return 0;
}
