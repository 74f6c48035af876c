// Heap-allocation counter for tests (in the spirit of Drake's LimitMalloc).
//
// Linking `rapr::test_common` into a test binary replaces every global operator new / new[]
// (plain, nothrow, aligned, aligned nothrow) and the matching operator delete variants with
// versions that forward to malloc/free and count, per thread, how many allocations the thread made.
// An AllocationCounter reports the calling thread's allocations since it was constructed:
//
//   rapr::test::AllocationCounter guard;
//   controller.StepFromJoints(q, qdot, target, &out);   // code under test
//   REQUIRE(guard.count() == 0);
//
// Only C++ allocations (operator new) are counted; malloc called directly by C code is not.
// Counts are per thread: work done on other threads does not show up in a guard.
// rapr::test_common is a CMake OBJECT library, so the replaced operators are always linked in.
#pragma once

#include <cstdint>

namespace rapr::test {

/// Number of operator new calls (all variants) the calling thread has made since it started.
uint64_t ThreadAllocationCount() noexcept;

/// Counts the calling thread's allocations from construction on. Cheap; may be nested; not
/// copyable.
class AllocationCounter {
 public:
  AllocationCounter() noexcept : start_(ThreadAllocationCount()) {}
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;

  /// Allocations by this thread since construction (or the last reset()).
  uint64_t count() const noexcept { return ThreadAllocationCount() - start_; }
  /// Starts counting from zero again.
  void reset() noexcept { start_ = ThreadAllocationCount(); }

 private:
  uint64_t start_;
};

}  // namespace rapr::test
