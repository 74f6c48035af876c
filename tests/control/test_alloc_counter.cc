// The allocation counter of tests/common counts what it should, and only on its own thread.
// Counts are read into locals before any assertion: Catch's own assertions allocate.
#include <catch2/catch.hpp>

#include <memory>
#include <new>
#include <thread>
#include <vector>

#include "tests/common/alloc_counter.h"

using rapr::test::AllocationCounter;

namespace {
struct alignas(64) Aligned {
  double x[8];
};
// Keeps the compiler from eliding a new/delete pair (allowed since C++14).
[[gnu::noinline]] void Escape(const void* p) { asm volatile("" : : "r"(p) : "memory"); }
}  // namespace

TEST_CASE("AllocationCounter counts operator new of every kind", "[alloc_counter]") {
  uint64_t c[12];
  bool aligned_ok = true;
  {
    AllocationCounter guard;
    c[0] = guard.count();
    std::vector<int> v;
    v.push_back(1);
    Escape(v.data());
    c[1] = guard.count();
    v.reserve(1000);
    Escape(v.data());
    c[2] = guard.count();
    guard.reset();
    int* i = new int(3);
    Escape(i);
    delete i;
    c[3] = guard.count();
    double* d = new double[7];
    Escape(d);
    delete[] d;
    c[4] = guard.count();
    int* n = new (std::nothrow) int(4);
    Escape(n);
    delete n;
    c[5] = guard.count();
    Aligned* a = new Aligned;  // aligned operator new
    Escape(a);
    aligned_ok &= reinterpret_cast<uintptr_t>(a) % 64 == 0;
    delete a;
    c[6] = guard.count();
    Aligned* b = new Aligned[3];
    Escape(b);
    aligned_ok &= reinterpret_cast<uintptr_t>(b) % 64 == 0;
    delete[] b;
    c[7] = guard.count();
    auto s = std::make_shared<std::vector<double>>(100);  // control block + object, then the buffer
    Escape(s.get());
    c[8] = guard.count();
    s.reset();
    AllocationCounter inner;  // nested guards see only their own scope
    c[9] = inner.count();
    std::unique_ptr<int> p(new int(5));
    Escape(p.get());
    c[10] = inner.count();
    c[11] = guard.count();
  }
  CHECK(c[0] == 0);
  CHECK(c[1] == 1);
  CHECK(c[2] == 2);
  CHECK(c[3] == 1);
  CHECK(c[4] == 2);
  CHECK(c[5] == 3);
  CHECK(c[6] == 4);
  CHECK(c[7] == 5);
  CHECK(c[8] == 7);
  CHECK(c[9] == 0);
  CHECK(c[10] == 1);
  CHECK(c[11] == 8);
  CHECK(aligned_ok);
}

TEST_CASE("AllocationCounter does not see other threads' allocations", "[alloc_counter]") {
  uint64_t n_other = 0, before_join = 0, after_join = 0;
  {
    std::thread th;
    AllocationCounter guard;
    th = std::thread([&] {
      AllocationCounter mine;
      std::vector<std::unique_ptr<int>> v;
      for (int k = 0; k < 100; ++k) v.emplace_back(new int(k));
      n_other = mine.count();
    });
    before_join = guard.count();  // std::thread allocates its state on this thread
    th.join();
    after_join = guard.count();
  }
  CHECK(n_other >= 100);
  CHECK(after_join == before_join);
}
