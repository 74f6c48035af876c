// Counts heap allocations made by the current thread: global operator new is replaced in this test
// binary (alloc_counter.cc), and glibc's malloc/calloc/realloc are interposed so C libraries are
// counted too.
#pragma once

#include <cstdint>

namespace rapr::test {

struct AllocCounts {
  uint64_t news = 0;  ///< operator new / new[] calls
  uint64_t mallocs =
      0;  ///< malloc / calloc / realloc calls (operator new's own malloc not included)
};

/// Counts of the calling thread since it started.
AllocCounts ThreadAllocCounts() noexcept;

/// Counts allocations of this thread between construction and news()/mallocs().
class AllocScope {
 public:
  AllocScope() noexcept : start_(ThreadAllocCounts()) {}
  uint64_t news() const noexcept { return ThreadAllocCounts().news - start_.news; }
  uint64_t mallocs() const noexcept { return ThreadAllocCounts().mallocs - start_.mallocs; }

 private:
  AllocCounts start_;
};

}  // namespace rapr::test
