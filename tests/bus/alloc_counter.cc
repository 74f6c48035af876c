#include "alloc_counter.h"

#include <cstddef>
#include <cstdlib>
#include <new>

#include "hil/heap_interpose.h"

namespace {
thread_local uint64_t t_news = 0;
thread_local uint64_t t_mallocs = 0;
thread_local int t_in_new = 0;  // operator new's own malloc is not counted twice
}  // namespace

namespace rapr::test {
AllocCounts ThreadAllocCounts() noexcept { return {t_news, t_mallocs}; }
}  // namespace rapr::test

#ifndef RAPR_HEAP_TSAN
extern "C" void* malloc(size_t n) {
  if (!t_in_new) ++t_mallocs;
  return __libc_malloc(n);
}
extern "C" void* calloc(size_t a, size_t b) {
  if (!t_in_new) ++t_mallocs;
  return __libc_calloc(a, b);
}
extern "C" void* realloc(void* p, size_t n) {
  if (!t_in_new) ++t_mallocs;
  return __libc_realloc(p, n);
}
#endif  // RAPR_HEAP_TSAN

#ifndef RAPR_HEAP_TSAN
static void* CountedNew(size_t n) {
  ++t_news;
  ++t_in_new;
  void* p = std::malloc(n ? n : 1);
  --t_in_new;
  if (!p) throw std::bad_alloc();
  return p;
}

void* operator new(size_t n) { return CountedNew(n); }
void* operator new[](size_t n) { return CountedNew(n); }
void* operator new(size_t n, const std::nothrow_t&) noexcept {
  try {
    return CountedNew(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](size_t n, const std::nothrow_t&) noexcept {
  try {
    return CountedNew(n);
  } catch (...) {
    return nullptr;
  }
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { std::free(p); }
void operator delete[](void* p, size_t) noexcept { std::free(p); }
#endif  // RAPR_HEAP_TSAN
