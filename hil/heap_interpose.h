// For the allocation counters that replace malloc()/operator new (tests/common/alloc_counter.cc,
// tests/bus/alloc_counter.cc, `rapr bench model`): which sanitizer owns the heap, and glibc's
// allocator entry points to forward to.
//  - RAPR_HEAP_ASAN: under ASan the sanitizer owns the heap (its free() reports a block it did not
//    allocate, and aborts when that happens during its own start-up), so __libc_malloc & co. name
//    ASan's interceptors instead of glibc's.
//  - RAPR_HEAP_TSAN: under TSan nothing is interposed: an instrumented malloc() called during
//    TSan's start-up crashes it, and TSan's runtime defines the global operator new/delete itself
//    (linked whole, so a replacement is a duplicate definition). The counts stay 0 there; the
//    allocation checks are made by the normal and the ASan builds (scripts/sanitize.sh leaves the
//    [alloc] test cases out of its TSan run).
#pragma once

#include <cstddef>

#if defined(__SANITIZE_THREAD__)
#define RAPR_HEAP_TSAN 1
#elif defined(__SANITIZE_ADDRESS__)
#define RAPR_HEAP_ASAN 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define RAPR_HEAP_TSAN 1
#elif __has_feature(address_sanitizer)
#define RAPR_HEAP_ASAN 1
#endif
#endif

#ifdef RAPR_HEAP_ASAN
#define __libc_malloc __interceptor_malloc
#define __libc_calloc __interceptor_calloc
#define __libc_realloc __interceptor_realloc
#define __libc_memalign __interceptor_memalign
#endif
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
}
