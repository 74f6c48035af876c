#include "alloc_counter.h"

#include <cstddef>
#include <cstdlib>
#include <new>

// TSan's runtime defines the global operator new/delete itself (linked whole, so a replacement
// here is a duplicate definition): under TSan nothing is replaced and the counts stay 0. The
// allocation checks are made by the normal and the ASan builds; scripts/sanitize.sh leaves the
// [alloc] test cases out of its TSan run.
#if defined(__SANITIZE_THREAD__)
#define RAPR_ALLOC_TSAN 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define RAPR_ALLOC_TSAN 1
#endif
#endif

// Under ASan the sanitizer owns the heap (its free() reports a block it did not allocate, and
// aborts when that happens during its own start-up): forward to its allocator instead of glibc's.
// Under TSan nothing is interposed (an instrumented malloc() called during TSan's start-up
// crashes it): the counts stay 0 there. Without a sanitizer, glibc's.
#if defined(__SANITIZE_ADDRESS__)
#define RAPR_ALLOC_ASAN 1
#elif defined(__SANITIZE_THREAD__)
#define RAPR_ALLOC_NO_INTERPOSE 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define RAPR_ALLOC_ASAN 1
#elif __has_feature(thread_sanitizer)
#define RAPR_ALLOC_NO_INTERPOSE 1
#endif
#endif
#ifdef RAPR_ALLOC_ASAN
#define __libc_malloc __interceptor_malloc
#define __libc_calloc __interceptor_calloc
#define __libc_realloc __interceptor_realloc
#define __libc_memalign __interceptor_memalign
#endif
extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
}

namespace {
thread_local uint64_t t_news = 0;
thread_local uint64_t t_mallocs = 0;
thread_local int t_in_new = 0;  // operator new's own malloc is not counted twice
}  // namespace

namespace rapr::test {
AllocCounts ThreadAllocCounts() noexcept { return {t_news, t_mallocs}; }
}  // namespace rapr::test

#ifndef RAPR_ALLOC_NO_INTERPOSE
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
#endif  // RAPR_ALLOC_NO_INTERPOSE

#ifndef RAPR_ALLOC_TSAN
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
#endif  // RAPR_ALLOC_TSAN
