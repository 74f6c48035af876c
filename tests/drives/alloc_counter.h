// Counts calls of the global operator new (replaced in tests/drives/main.cc).
#pragma once

#include <atomic>
#include <cstdint>

namespace rapr::test {
extern std::atomic<uint64_t> g_allocations;
inline uint64_t Allocations() { return g_allocations.load(std::memory_order_relaxed); }
}  // namespace rapr::test
