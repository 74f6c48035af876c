#include "alloc_counter.h"

#include <cstddef>
#include <cstdlib>
#include <new>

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
