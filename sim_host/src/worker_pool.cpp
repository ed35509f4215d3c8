#include "sim_host/worker_pool.hpp"

#include <algorithm>
#include <chrono>
#include <limits>
#include <stdexcept>

#if defined(__linux__)
#include <linux/futex.h>
#include <sched.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

namespace swarm::sim {

namespace {

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

// How long a thread with nothing to do spins (pause) before it sleeps. The gaps between a
// tick's loops are the serial parts (the bus model, the recorder's merge): tens of
// microseconds at 64 agents. A thread that sleeps in a gap costs a futex wake on the
// publishing thread (some 10 us of system call on the VMs this runs on) and the sleeper's
// wake-up latency on the critical path, four times a tick: with a spin of a few
// microseconds that made two threads slower than one. Spinning through the gaps costs a
// busy core while the run lasts; between runs (or when a tick's serial part takes longer, a
// hosted node's round trip) the thread still sleeps. On a machine whose cores other
// processes hold, a longer spin only takes CPU from the thread that has work.
constexpr std::chrono::microseconds kSpinBudget{100};
// With more threads than cores a spinning thread takes the core a working one needs.
constexpr std::chrono::microseconds kOversubscribedSpin{2};

// Sleeps while `word` holds `expected` (returns at once if it does not any longer).
void futex_wait(std::atomic<std::uint32_t>& word, std::uint32_t expected) {
#if defined(__linux__)
  static_assert(sizeof(std::atomic<std::uint32_t>) == sizeof(std::uint32_t));
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word), FUTEX_WAIT_PRIVATE, expected, nullptr,
          nullptr, 0);
#else
  word.wait(expected, std::memory_order_seq_cst);
#endif
}

void futex_wake_all(std::atomic<std::uint32_t>& word) {
#if defined(__linux__)
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word), FUTEX_WAKE_PRIVATE,
          std::numeric_limits<int>::max(), nullptr, nullptr, 0);
#else
  word.notify_all();
#endif
}

// Waits until done(word) holds: spins for `budget`, then announces itself in `sleepers` and
// sleeps on the word. The publisher changes the word first, then reads `sleepers` (both
// sequentially consistent): either it sees the announcement and wakes the sleeper, or the
// sleeper's re-read after announcing sees the changed word. No wake-up is lost, and no
// system call is made while nobody sleeps.
// The processor the calling thread runs on, -1 where that is unknown.
int current_cpu() {
#if defined(__linux__)
  return sched_getcpu();
#else
  return -1;
#endif
}

// Waits until done(word) holds: spins for `budget`, then announces itself in `sleepers` and
// sleeps on the word. The publisher changes the word first, then reads `sleepers` (both
// sequentially consistent): either it sees the announcement and wakes the sleeper, or the
// sleeper's re-read after announcing sees the changed word. No wake-up is lost, and no
// system call is made while nobody sleeps.
//
// The scheduler of a shared machine sometimes puts both threads on one processor: a thread
// that spins there delays the very thread it waits for. So every 64 pauses the waiter
// publishes its processor in `mine` and, when `shares(cpu)` says a thread it waits for runs
// on the same one, yields it instead of spinning on.
template <typename Done, typename Shares>
void await(std::atomic<std::uint32_t>& word, std::atomic<std::uint32_t>& sleepers,
           std::chrono::microseconds budget, std::atomic<int>& mine, Shares shares, Done done) {
  using Clock = std::chrono::steady_clock;
  Clock::time_point since = Clock::now();
  for (unsigned spin = 1;; ++spin) {
    if (done(word.load(std::memory_order_acquire))) return;
    cpu_relax();
    if (spin % 64 != 0) continue;
    const int cpu = current_cpu();
    mine.store(cpu, std::memory_order_relaxed);
    if (cpu >= 0 && shares(cpu)) std::this_thread::yield();
    if (Clock::now() - since < budget) continue;
    sleepers.fetch_add(1, std::memory_order_seq_cst);
    const std::uint32_t seen = word.load(std::memory_order_seq_cst);
    if (!done(seen)) futex_wait(word, seen);
    sleepers.fetch_sub(1, std::memory_order_seq_cst);
    since = Clock::now();
  }
}

// A loop word: the loop's number (24 bits) and the unclaimed indices [front, back) (20 bits
// each). The caller claims from the front, the workers from the back, so an agent is served
// by the same thread tick after tick except near where they meet: its state stays in that
// core's cache (claiming from one end made every agent change cores at random, and two
// threads ran the parallel loops slower than one).
constexpr unsigned kIndexBits = 20;
constexpr std::uint64_t kIndexMask = (std::uint64_t{1} << kIndexBits) - 1;
constexpr std::uint32_t kLoopMask = (std::uint32_t{1} << 24) - 1;

constexpr std::uint64_t pack(std::uint32_t loop, std::uint32_t front, std::uint32_t back) {
  return (static_cast<std::uint64_t>(loop & kLoopMask) << (2 * kIndexBits)) |
         (static_cast<std::uint64_t>(front) << kIndexBits) | back;
}
constexpr std::uint32_t loop_of(std::uint64_t word) {
  return static_cast<std::uint32_t>(word >> (2 * kIndexBits));
}
constexpr std::uint32_t front_of(std::uint64_t word) {
  return static_cast<std::uint32_t>((word >> kIndexBits) & kIndexMask);
}
constexpr std::uint32_t back_of(std::uint64_t word) {
  return static_cast<std::uint32_t>(word & kIndexMask);
}

}  // namespace

WorkerPool::WorkerPool(unsigned threads) {
  if (threads > 1) {
    const unsigned cores = std::thread::hardware_concurrency();
    spin_budget_ = cores != 0 && threads > cores ? kOversubscribedSpin : kSpinBudget;
    worker_cpu_ = std::vector<Slot>(threads - 1);
    workers_.reserve(threads - 1);
    for (std::size_t i = 0; i + 1 < threads; ++i)
      workers_.emplace_back([this, i] { worker_main(i); });
  }
}

WorkerPool::~WorkerPool() {
  stop_.store(true, std::memory_order_seq_cst);
  started_.fetch_add(1, std::memory_order_seq_cst);
  futex_wake_all(started_);
  for (std::thread& t : workers_) t.join();
}

void WorkerPool::run(std::size_t n, std::size_t grain, Call fn, void* ctx) {
  if (n > kIndexMask) {
    throw std::length_error("WorkerPool: more than 2^20 indices");
  }
  const std::uint32_t loop = (loop_of(claim_.load(std::memory_order_relaxed)) + 1) & kLoopMask;
  // First the word moves on (no index of it can be claimed), then the parameters change: a
  // thread that reads a new parameter is then bound to see the new word and fail its claim.
  claim_.store(pack(loop, 0, 0), std::memory_order_seq_cst);
  caller_cpu_.store(current_cpu(), std::memory_order_relaxed);
  n_.store(n, std::memory_order_release);
  grain_.store(grain, std::memory_order_release);
  call_.store(fn, std::memory_order_release);
  ctx_.store(ctx, std::memory_order_release);
  done_.store(0, std::memory_order_relaxed);
  claim_.store(pack(loop, 0, static_cast<std::uint32_t>(n)), std::memory_order_release);
  started_.fetch_add(1, std::memory_order_seq_cst);
  if (worker_sleepers_.load(std::memory_order_seq_cst) != 0) futex_wake_all(started_);

  work(loop, true);

  const auto total = static_cast<std::uint32_t>(n);
  await(
      done_, caller_sleeps_, spin_budget_, caller_cpu_,
      [this](int cpu) {
        for (const auto& w : worker_cpu_)
          if (w.cpu.load(std::memory_order_relaxed) == cpu) return true;
        return false;
      },
      [total](std::uint32_t d) { return d == total; });
  if (error_) {
    std::exception_ptr e;
    std::swap(e, error_);
    std::rethrow_exception(e);
  }
}

void WorkerPool::work(std::uint32_t loop, bool from_front) {
  std::uint64_t word = claim_.load(std::memory_order_acquire);
  // The loop's parameters, read after its word was seen: a claim that succeeds below proves
  // the loop is still unfinished, so they cannot belong to a later loop.
  const std::size_t n = n_.load(std::memory_order_acquire);
  const std::size_t grain = grain_.load(std::memory_order_acquire);
  const Call fn = call_.load(std::memory_order_acquire);
  void* const ctx = ctx_.load(std::memory_order_acquire);
  for (;;) {
    if (loop_of(word) != loop) return;
    const std::uint32_t front = front_of(word);
    const std::uint32_t back = back_of(word);
    if (front >= back) return;
    const auto g = static_cast<std::uint32_t>(std::min<std::size_t>(grain, back - front));
    const std::uint32_t first = from_front ? front : back - g;
    const std::uint32_t last = first + g;
    const std::uint64_t claimed = from_front ? pack(loop, last, back) : pack(loop, front, first);
    if (!claim_.compare_exchange_weak(word, claimed, std::memory_order_acq_rel,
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
    if (done_.fetch_add(count, std::memory_order_seq_cst) + count == n &&
        caller_sleeps_.load(std::memory_order_seq_cst) != 0) {
      futex_wake_all(done_);
    }
    word = claim_.load(std::memory_order_acquire);
  }
}

void WorkerPool::worker_main(std::size_t index) {
  Slot& mine = worker_cpu_[index];
  std::uint32_t seen = 0;
  for (;;) {
    await(
        started_, worker_sleepers_, spin_budget_, mine.cpu,
        [this](int cpu) { return caller_cpu_.load(std::memory_order_relaxed) == cpu; },
        [seen](std::uint32_t s) { return s != seen; });
    seen = started_.load(std::memory_order_acquire);
    if (stop_.load(std::memory_order_acquire)) return;
    work(loop_of(claim_.load(std::memory_order_acquire)), false);
  }
}

}  // namespace swarm::sim
