#include "sim_host/worker_pool.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace swarm::sim {

namespace {

// A few microseconds of spinning (a pause is some 10 to 140 cycles) before sleeping on the
// futex: enough to catch a loop that follows at once, short enough that a waiting thread
// burns little of a core the machine shares (with 4000 rounds, two threads on a loaded
// 2-core machine took a third more CPU time than one for the same run).
constexpr int kSpinRounds = 300;

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

// The index of a loop word while the loop's parameters are being written.
constexpr std::uint32_t kNoIndex = std::numeric_limits<std::uint32_t>::max();

constexpr std::uint64_t pack(std::uint32_t loop, std::uint32_t index) {
  return (static_cast<std::uint64_t>(loop) << 32) | index;
}

}  // namespace

WorkerPool::WorkerPool(unsigned threads) {
  if (threads > 1) {
    workers_.reserve(threads - 1);
    for (unsigned i = 1; i < threads; ++i) workers_.emplace_back([this] { worker_main(); });
  }
}

WorkerPool::~WorkerPool() {
  stop_.store(true, std::memory_order_release);
  started_.fetch_add(1, std::memory_order_release);
  started_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void WorkerPool::run(std::size_t n, std::size_t grain, Call fn, void* ctx) {
  if (n >= kNoIndex) {
    throw std::length_error("WorkerPool: more than 2^32 indices");
  }
  const auto loop = static_cast<std::uint32_t>((claim_.load(std::memory_order_relaxed) >> 32) + 1);
  // First the word moves on (no index of it can be claimed), then the parameters change: a
  // thread that reads a new parameter is then bound to see the new word and fail its claim.
  claim_.store(pack(loop, kNoIndex), std::memory_order_seq_cst);
  n_.store(n, std::memory_order_release);
  grain_.store(grain, std::memory_order_release);
  call_.store(fn, std::memory_order_release);
  ctx_.store(ctx, std::memory_order_release);
  done_.store(0, std::memory_order_relaxed);
  claim_.store(pack(loop, 0), std::memory_order_release);
  started_.fetch_add(1, std::memory_order_release);
  started_.notify_all();

  work(loop);

  const auto total = static_cast<std::uint32_t>(n);
  int spins = 0;
  for (std::uint32_t d = done_.load(std::memory_order_acquire); d != total;
       d = done_.load(std::memory_order_acquire)) {
    if (++spins < kSpinRounds) {
      cpu_relax();
    } else {
      done_.wait(d, std::memory_order_acquire);
    }
  }
  if (error_) {
    std::exception_ptr e;
    std::swap(e, error_);
    std::rethrow_exception(e);
  }
}

void WorkerPool::work(std::uint32_t loop) {
  std::uint64_t word = claim_.load(std::memory_order_acquire);
  // The loop's parameters, read after its word was seen: a claim that succeeds below proves
  // the loop is still unfinished, so they cannot belong to a later loop.
  const std::size_t n = n_.load(std::memory_order_acquire);
  const std::size_t grain = grain_.load(std::memory_order_acquire);
  const Call fn = call_.load(std::memory_order_acquire);
  void* const ctx = ctx_.load(std::memory_order_acquire);
  for (;;) {
    if ((word >> 32) != loop) return;
    const auto first = static_cast<std::uint32_t>(word);
    if (first >= n) return;
    const auto last = static_cast<std::uint32_t>(std::min<std::size_t>(n, first + grain));
    if (!claim_.compare_exchange_weak(word, pack(loop, last), std::memory_order_acq_rel,
                                      std::memory_order_acquire)) {
      continue;  // `word` now holds the current value
    }
    try {
      fn(ctx, first, last);
    } catch (...) {
      const std::lock_guard<std::mutex> lock(error_mutex_);
      if (!error_) error_ = std::current_exception();
    }
    const std::uint32_t count = last - first;
    if (done_.fetch_add(count, std::memory_order_acq_rel) + count == n) done_.notify_one();
    word = claim_.load(std::memory_order_acquire);
  }
}

void WorkerPool::worker_main() {
  std::uint32_t seen = 0;
  for (;;) {
    int spins = 0;
    std::uint32_t now = started_.load(std::memory_order_acquire);
    while (now == seen) {
      if (++spins < kSpinRounds) {
        cpu_relax();
      } else {
        started_.wait(seen, std::memory_order_acquire);
      }
      now = started_.load(std::memory_order_acquire);
    }
    seen = now;
    if (stop_.load(std::memory_order_acquire)) return;
    work(static_cast<std::uint32_t>(claim_.load(std::memory_order_acquire) >> 32));
  }
}

}  // namespace swarm::sim
