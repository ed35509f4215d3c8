// Proves the allocation counter sees the allocations that matter, and only those: a
// zero-allocation test built on it means something only if this passes.
#include "alloc_counter.hpp"

#include <gtest/gtest.h>
#include <malloc.h>

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <string>
#include <thread>
#include <vector>

namespace swarm::test {
namespace {

// Keeps the optimiser from removing an allocation whose result is otherwise unused
// (new/delete and malloc/free pairs may be elided).
void escape(const void* p) {
  asm volatile("" : : "g"(p) : "memory");
}

TEST(AllocCounter, CountsNewInt) {
  arm();
  int* p = new int(7);
  escape(p);
  const AllocationCounts c = disarm();
  delete p;
  EXPECT_EQ(c.news, 1u);
  EXPECT_EQ(c.mallocs, 0u);
  EXPECT_EQ(c.bytes, sizeof(int));
  EXPECT_EQ(c.allocations(), 1u);
}

TEST(AllocCounter, CountsVector) {
  arm();
  {
    std::vector<int> v(10);
    escape(v.data());
  }
  const AllocationCounts c = disarm();
  EXPECT_EQ(c.news, 1u);
  EXPECT_EQ(c.deletes, 1u);
  EXPECT_EQ(c.bytes, 10 * sizeof(int));
}

TEST(AllocCounter, CountsMalloc) {
  arm();
  void* p = std::malloc(16);
  escape(p);
  std::free(p);
  const AllocationCounts c = disarm();
  EXPECT_EQ(c.mallocs, 1u);
  EXPECT_EQ(c.frees, 1u);
  EXPECT_EQ(c.news, 0u);
  EXPECT_EQ(c.bytes, 16u);
}

TEST(AllocCounter, CountsStringBeyondSmallBuffer) {
  std::string text(64, 'x');  // made before arming: not counted
  arm();
  {
    std::string s = text;  // 64 characters: past the small-string buffer
    escape(s.data());
  }
  const AllocationCounts c = disarm();
  EXPECT_EQ(c.news, 1u);
}

TEST(AllocCounter, ShortStringStaysInSmallBuffer) {
  arm();
  {
    std::string s("short");
    escape(s.data());
  }
  EXPECT_EQ(disarm().allocations(), 0u);
}

TEST(AllocCounter, IgnoresUnarmedAllocations) {
  int* before = new int(1);
  void* m = std::malloc(8);
  escape(before);
  escape(m);
  arm();
  const AllocationCounts c = disarm();
  int* after = new int(2);
  escape(after);
  EXPECT_EQ(c.allocations(), 0u);
  EXPECT_EQ(counts().allocations(), 0u);  // still the counts of the last armed period
  EXPECT_FALSE(armed());
  delete before;
  delete after;
  std::free(m);
}

TEST(AllocCounter, CountsOnlyTheArmingThread) {
  std::atomic<int> phase{0};
  std::thread other([&] {
    while (phase.load() != 1) std::this_thread::yield();
    int* p = new int(3);
    escape(p);
    delete p;
    void* q = std::malloc(32);
    escape(q);
    std::free(q);
    phase.store(2);
  });
  arm();
  phase.store(1);
  while (phase.load() != 2) std::this_thread::yield();
  const AllocationCounts c = disarm();
  other.join();
  EXPECT_EQ(c.allocations(), 0u);
}

struct alignas(64) Wide {
  unsigned char bytes[64];
};

TEST(AllocCounter, CountsEveryOperatorNewVariant) {
  arm();
  int* a = new int[3];
  escape(a);
  int* b = new (std::nothrow) int(4);
  escape(b);
  int* c = new (std::nothrow) int[2];
  escape(c);
  Wide* d = new Wide;  // aligned new
  escape(d);
  Wide* e = new Wide[2];  // aligned new[]
  escape(e);
  Wide* f = new (std::nothrow) Wide;  // aligned nothrow new
  escape(f);
  const bool aligned = reinterpret_cast<std::uintptr_t>(d) % 64 == 0 &&
                       reinterpret_cast<std::uintptr_t>(e) % 64 == 0 &&
                       reinterpret_cast<std::uintptr_t>(f) % 64 == 0;
  delete[] a;
  delete b;
  delete[] c;
  delete d;
  delete[] e;
  delete f;
  const AllocationCounts n = disarm();
  EXPECT_EQ(n.news, 6u);
  EXPECT_EQ(n.deletes, 6u);
  EXPECT_EQ(n.mallocs, 0u);
  EXPECT_TRUE(aligned);
}

TEST(AllocCounter, CountsEveryCAllocationFunction) {
  arm();
  void* a = std::calloc(4, 8);
  escape(a);
  a = std::realloc(a, 64);
  escape(a);
  void* b = nullptr;
  ASSERT_EQ(posix_memalign(&b, 64, 128), 0);
  escape(b);
  void* c = std::aligned_alloc(64, 128);
  escape(c);
  void* d = memalign(32, 16);
  escape(d);
  const bool aligned = reinterpret_cast<std::uintptr_t>(b) % 64 == 0 &&
                       reinterpret_cast<std::uintptr_t>(c) % 64 == 0 &&
                       reinterpret_cast<std::uintptr_t>(d) % 32 == 0;
  std::free(a);
  std::free(b);
  std::free(c);
  std::free(d);
  const AllocationCounts n = disarm();
  EXPECT_EQ(n.mallocs, 5u);
  EXPECT_EQ(n.frees, 4u);
  EXPECT_TRUE(aligned);
}

TEST(AllocCounter, ArmingAgainRestartsTheCount) {
  arm();
  int* p = new int(1);
  escape(p);
  arm();
  const AllocationCounts c = disarm();
  delete p;
  EXPECT_EQ(c.allocations(), 0u);
}

TEST(ScopedAllocationGuard, StopReturnsCountsAndDisarms) {
  AllocationCounts c;
  {
    ScopedAllocationGuard guard;
    EXPECT_TRUE(armed());
    std::vector<int> v(100);
    escape(v.data());
    EXPECT_EQ(guard.counts().news, 1u);
    c = guard.stop();
    EXPECT_FALSE(armed());
    EXPECT_EQ(guard.stop().news, c.news);  // stop() again: same counts
  }
  EXPECT_EQ(c.news, 1u);
  EXPECT_EQ(c.deletes, 0u);  // v still lived at stop()
}

TEST(ScopedAllocationGuard, DisarmsAtScopeEnd) {
  { ScopedAllocationGuard guard; }
  EXPECT_FALSE(armed());
}

TEST(AllocCounterDeathTest, AbortModeStopsAtTheAllocation) {
  EXPECT_DEATH(
      {
        arm(OnAllocation::Abort);
        int* p = new int(5);
        escape(p);
      },
      "allocation while armed: operator new");
}

}  // namespace
}  // namespace swarm::test
