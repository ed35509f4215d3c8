// Replacement global allocation functions that count while the calling thread is armed.
// They forward to glibc's allocator through its exported __libc_* entry points, so memory
// from either side can be freed by the other (a block allocated before arming may be freed
// while armed and vice versa). glibc routes its own internal malloc calls (strdup, fopen...)
// through the replaced symbols too, so those are counted as well.
#include "alloc_counter.hpp"

#include <malloc.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <new>

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void __libc_free(void* p);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void* __libc_valloc(std::size_t size);
void* __libc_pvalloc(std::size_t size);
}

namespace swarm::test {
namespace {

// Plain thread-locals with constant initialisation: static TLS, no allocation on first use,
// safe inside malloc itself.
struct ThreadState {
  bool armed;
  bool abort_on_allocation;
  AllocationCounts counts;
};
constinit __attribute__((tls_model("initial-exec"))) thread_local ThreadState tls_state{};

// Process-wide counting (every thread, e.g. a worker pool's): lock-free atomics, constant
// initialisation, so equally safe inside malloc.
constinit std::atomic<bool> process_armed{false};
constinit std::atomic<std::uint64_t> process_allocations{0};
constinit std::atomic<std::uint64_t> process_bytes{0};

inline void count_process(std::size_t size) {
  if (!process_armed.load(std::memory_order_relaxed)) return;
  process_allocations.fetch_add(1, std::memory_order_relaxed);
  process_bytes.fetch_add(size, std::memory_order_relaxed);
}

[[noreturn]] void die_allocating(const char* what) {
  tls_state.armed = false;
  static constexpr char kPrefix[] = "alloc_counter: allocation while armed: ";
  (void)!::write(2, kPrefix, sizeof kPrefix - 1);
  std::size_t n = 0;
  while (what[n] != '\0') ++n;
  (void)!::write(2, what, n);
  (void)!::write(2, "\n", 1);
  std::abort();
}

inline void count_new(std::size_t size) {
  count_process(size);
  ThreadState& s = tls_state;
  if (!s.armed) return;
  if (s.abort_on_allocation) die_allocating("operator new");
  ++s.counts.news;
  s.counts.bytes += size;
}

inline void count_delete(void* p) {
  ThreadState& s = tls_state;
  if (s.armed && p != nullptr) ++s.counts.deletes;
}

inline void count_malloc(const char* what, std::size_t size) {
  count_process(size);
  ThreadState& s = tls_state;
  if (!s.armed) return;
  if (s.abort_on_allocation) die_allocating(what);
  ++s.counts.mallocs;
  s.counts.bytes += size;
}

void* new_impl(std::size_t size) {
  count_new(size);
  if (size == 0) size = 1;
  for (;;) {
    if (void* p = __libc_malloc(size)) return p;
    std::new_handler h = std::get_new_handler();
    if (h == nullptr) throw std::bad_alloc();
    h();
  }
}

void* new_aligned_impl(std::size_t size, std::align_val_t al) {
  count_new(size);
  if (size == 0) size = 1;
  for (;;) {
    if (void* p = __libc_memalign(static_cast<std::size_t>(al), size)) return p;
    std::new_handler h = std::get_new_handler();
    if (h == nullptr) throw std::bad_alloc();
    h();
  }
}

void* new_nothrow_impl(std::size_t size) noexcept {
  try {
    return new_impl(size);
  } catch (...) {
    return nullptr;
  }
}

void* new_aligned_nothrow_impl(std::size_t size, std::align_val_t al) noexcept {
  try {
    return new_aligned_impl(size, al);
  } catch (...) {
    return nullptr;
  }
}

void delete_impl(void* p) noexcept {
  count_delete(p);
  __libc_free(p);
}

}  // namespace

void arm(OnAllocation mode) {
  ThreadState& s = tls_state;
  s.counts = AllocationCounts{};
  s.abort_on_allocation = mode == OnAllocation::Abort;
  s.armed = true;
}

AllocationCounts disarm() {
  ThreadState& s = tls_state;
  s.armed = false;
  s.abort_on_allocation = false;
  return s.counts;
}

AllocationCounts counts() {
  return tls_state.counts;
}

bool armed() {
  return tls_state.armed;
}

void arm_process() {
  process_allocations.store(0, std::memory_order_relaxed);
  process_bytes.store(0, std::memory_order_relaxed);
  process_armed.store(true, std::memory_order_seq_cst);
}

ProcessAllocationCounts disarm_process() {
  process_armed.store(false, std::memory_order_seq_cst);
  return {process_allocations.load(std::memory_order_relaxed),
          process_bytes.load(std::memory_order_relaxed)};
}

}  // namespace swarm::test

using swarm::test::count_malloc;

// --- C allocation functions ----------------------------------------------------------------
extern "C" {

void* malloc(std::size_t size) noexcept {
  count_malloc("malloc", size);
  return __libc_malloc(size);
}

void* calloc(std::size_t n, std::size_t size) noexcept {
  count_malloc("calloc", n * size);
  return __libc_calloc(n, size);
}

void* realloc(void* p, std::size_t size) noexcept {
  count_malloc("realloc", size);
  return __libc_realloc(p, size);
}

void free(void* p) noexcept {
  swarm::test::ThreadState& s = swarm::test::tls_state;
  if (s.armed && p != nullptr) ++s.counts.frees;
  __libc_free(p);
}

void* memalign(std::size_t alignment, std::size_t size) noexcept {
  count_malloc("memalign", size);
  return __libc_memalign(alignment, size);
}

void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  count_malloc("aligned_alloc", size);
  return __libc_memalign(alignment, size);
}

int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  count_malloc("posix_memalign", size);
  // Alignment must be a power of two multiple of sizeof(void*).
  if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0 || alignment == 0) {
    return EINVAL;
  }
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}

void* valloc(std::size_t size) noexcept {
  count_malloc("valloc", size);
  return __libc_valloc(size);
}

void* pvalloc(std::size_t size) noexcept {
  count_malloc("pvalloc", size);
  return __libc_pvalloc(size);
}

}  // extern "C"

// --- C++ allocation functions --------------------------------------------------------------
using swarm::test::delete_impl;
using swarm::test::new_aligned_impl;
using swarm::test::new_aligned_nothrow_impl;
using swarm::test::new_impl;
using swarm::test::new_nothrow_impl;

void* operator new(std::size_t size) {
  return new_impl(size);
}
void* operator new[](std::size_t size) {
  return new_impl(size);
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  return new_nothrow_impl(size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  return new_nothrow_impl(size);
}
void* operator new(std::size_t size, std::align_val_t al) {
  return new_aligned_impl(size, al);
}
void* operator new[](std::size_t size, std::align_val_t al) {
  return new_aligned_impl(size, al);
}
void* operator new(std::size_t size, std::align_val_t al, const std::nothrow_t&) noexcept {
  return new_aligned_nothrow_impl(size, al);
}
void* operator new[](std::size_t size, std::align_val_t al, const std::nothrow_t&) noexcept {
  return new_aligned_nothrow_impl(size, al);
}

void operator delete(void* p) noexcept {
  delete_impl(p);
}
void operator delete[](void* p) noexcept {
  delete_impl(p);
}
void operator delete(void* p, const std::nothrow_t&) noexcept {
  delete_impl(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept {
  delete_impl(p);
}
void operator delete(void* p, std::size_t) noexcept {
  delete_impl(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  delete_impl(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  delete_impl(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  delete_impl(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  delete_impl(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  delete_impl(p);
}
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept {
  delete_impl(p);
}
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept {
  delete_impl(p);
}
