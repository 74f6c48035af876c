// Shared by the libFuzzer targets of hil/fuzz: the input as a file (the loaders take paths), and
// the rule every target checks: a loader either returns or throws its documented error type, whose
// message names the file; any other exception, a crash, a sanitizer report or a hang is a finding.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace rapr::fuzz {

/// Writes the input to a per-process temporary file (reused) with the given suffix; returns its
/// path.
inline const std::string& InputFile(const uint8_t* data, size_t size, const char* suffix) {
  static const std::string path = "/tmp/rapr_fuzz_" + std::to_string(getpid()) + suffix;
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}

/// A documented error must name the input it is about.
inline void CheckNames(const std::string& what, const std::string& name) {
  if (what.find(name) == std::string::npos) {
    std::fprintf(stderr, "error message does not name '%s': %s\n", name.c_str(), what.c_str());
    std::abort();
  }
}

}  // namespace rapr::fuzz
