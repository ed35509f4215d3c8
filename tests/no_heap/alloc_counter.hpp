#pragma once
// Counts heap allocations made by the calling thread while it is armed. Linked into a test
// binary (CMake: swarm_no_heap_test), the library replaces every global operator new/delete
// and malloc/calloc/realloc/free/posix_memalign/aligned_alloc/memalign/valloc/pvalloc with
// versions that forward to glibc's own allocator (__libc_malloc and friends) and count.
//
//   swarm::test::ScopedAllocationGuard guard;
//   controller.step(tick);                       // code that must not allocate
//   EXPECT_EQ(guard.stop().allocations(), 0u);
//
// Only allocations made by the thread that armed are counted (the flag is thread_local), so
// GoogleTest or other threads cannot disturb a measurement. Not for sanitizer builds:
// AddressSanitizer owns malloc there (CMake skips these tests when SWARM_SANITIZE is on).
#include <cstdint>

namespace swarm::test {

struct AllocationCounts {
  std::uint64_t news = 0;     // operator new / new[], every variant (sized, aligned, nothrow)
  std::uint64_t deletes = 0;  // operator delete / delete[] of a non-null pointer
  std::uint64_t mallocs = 0;  // malloc, calloc, realloc, posix_memalign, aligned_alloc, memalign,
                              // valloc, pvalloc
  std::uint64_t frees = 0;    // free of a non-null pointer
  std::uint64_t bytes = 0;    // bytes requested by the counted news and mallocs

  // Everything that takes memory from the heap.
  std::uint64_t allocations() const { return news + mallocs; }
};

enum class OnAllocation {
  Count,  // count and carry on
  Abort,  // print "allocation while armed" to stderr and abort(): a debugger or core dump
          // then shows the allocating call stack
};

// Starts counting on this thread from zero. Arming an armed thread restarts the count.
void arm(OnAllocation mode = OnAllocation::Count);
// Stops counting on this thread and returns what was counted since arm().
AllocationCounts disarm();
// What has been counted on this thread since arm(), without disarming.
AllocationCounts counts();
bool armed();

// Process-wide: every allocation by any thread (news and the malloc family) between
// arm_process() and disarm_process(), for code that runs on several threads. Independent of
// the per-thread counting above.
struct ProcessAllocationCounts {
  std::uint64_t allocations = 0;
  std::uint64_t bytes = 0;
};
void arm_process();
ProcessAllocationCounts disarm_process();

// Arms on construction, disarms on destruction (or at stop()).
class ScopedAllocationGuard {
 public:
  explicit ScopedAllocationGuard(OnAllocation mode = OnAllocation::Count) { arm(mode); }
  ~ScopedAllocationGuard() {
    if (active_) disarm();
  }
  ScopedAllocationGuard(const ScopedAllocationGuard&) = delete;
  ScopedAllocationGuard& operator=(const ScopedAllocationGuard&) = delete;

  // Disarms and returns the counts; later calls return the same counts.
  AllocationCounts stop() {
    if (active_) {
      final_ = disarm();
      active_ = false;
    }
    return final_;
  }
  // Counts so far; keeps counting.
  AllocationCounts counts() const { return active_ ? swarm::test::counts() : final_; }

 private:
  bool active_ = true;
  AllocationCounts final_{};
};

}  // namespace swarm::test
