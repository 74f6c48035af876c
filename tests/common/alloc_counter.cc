// Replacement global operator new/delete that count allocations per thread (see alloc_counter.h).
#include "tests/common/alloc_counter.h"

#include <cstddef>
#include <cstdlib>
#include <new>

#include "hil/heap_interpose.h"  // RAPR_HEAP_TSAN: nothing is replaced under TSan

namespace {

thread_local uint64_t t_allocations = 0;  // trivially initialised: safe during static init

void* CountedAlloc(std::size_t n) noexcept {
  ++t_allocations;
  return std::malloc(n ? n : 1);
}

void* CountedAlignedAlloc(std::size_t n, std::size_t align) noexcept {
  ++t_allocations;
  if (align < sizeof(void*)) align = sizeof(void*);
  void* p = nullptr;
  if (posix_memalign(&p, align, n ? n : 1) != 0) return nullptr;
  return p;
}

// The standard's loop: call the new-handler until it succeeds or there is none.
void* NewOrThrow(std::size_t n) {
  for (;;) {
    if (void* p = CountedAlloc(n)) return p;
    std::new_handler h = std::get_new_handler();
    if (!h) throw std::bad_alloc();
    h();
  }
}

void* AlignedNewOrThrow(std::size_t n, std::size_t align) {
  for (;;) {
    if (void* p = CountedAlignedAlloc(n, align)) return p;
    std::new_handler h = std::get_new_handler();
    if (!h) throw std::bad_alloc();
    h();
  }
}

}  // namespace

namespace rapr::test {
uint64_t ThreadAllocationCount() noexcept { return t_allocations; }
}  // namespace rapr::test

#ifndef RAPR_HEAP_TSAN
// ---- plain ----
void* operator new(std::size_t n) { return NewOrThrow(n); }
void* operator new[](std::size_t n) { return NewOrThrow(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { return CountedAlloc(n); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { return CountedAlloc(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

// ---- aligned (C++17) ----
void* operator new(std::size_t n, std::align_val_t a) {
  return AlignedNewOrThrow(n, static_cast<std::size_t>(a));
}
void* operator new[](std::size_t n, std::align_val_t a) {
  return AlignedNewOrThrow(n, static_cast<std::size_t>(a));
}
void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return CountedAlignedAlloc(n, static_cast<std::size_t>(a));
}
void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return CountedAlignedAlloc(n, static_cast<std::size_t>(a));
}
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
#endif  // RAPR_HEAP_TSAN
