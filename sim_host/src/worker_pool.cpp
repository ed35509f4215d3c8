#include "sim_host/worker_pool.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <stdexcept>

#if defined(__linux__)
#include <linux/futex.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif
#if defined(__x86_64__) || defined(__i386__)
#include <x86intrin.h>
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
  profile_ = std::getenv("SWARM_POOL_PROFILE") != nullptr;
  if (profile_) {
    busy_.resize(std::max(threads, 1u));
    worker_involuntary_.assign(busy_.size(), 0);
    profile_start_ = std::chrono::steady_clock::now();
    profile_start_ticks_ = stamp();
  }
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
  if (profile_) print_profile();
}

std::uint64_t WorkerPool::stamp() {
#if defined(__x86_64__) || defined(__i386__)
  return __rdtsc();
#else
  return static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
#endif
}

void WorkerPool::record(Call fn, std::size_t n, std::uint32_t loop, std::uint64_t t0,
                        std::uint64_t t1) {
  if (last_loop_end_ != 0) serial_ticks_ += t0 - last_loop_end_;
  last_loop_end_ = t1;
  LoopSite* site = nullptr;
  for (LoopSite& s : sites_) {
    if (s.fn == fn) site = &s;
  }
  if (site == nullptr) site = &sites_.emplace_back(LoopSite{fn, n});
  ++site->loops;
  site->wall += t1 - t0;
  std::uint64_t most = 0;
  std::uint64_t first_worker = t1;
  for (std::size_t k = 0; k < busy_.size(); ++k) {
    const Busy& b = busy_[k];
    if (b.loop != loop) continue;  // this thread ran no range of the loop
    site->busy_sum += b.ticks;
    most = std::max(most, b.ticks);
    if (k == 0) site->caller += b.ticks;
    if (k != 0) first_worker = std::min(first_worker, b.first);
  }
  site->busy_max += most;
  if (first_worker < t1) {
    site->start += first_worker - t0;
    ++site->started;
  }
}

void WorkerPool::record_inline(Call fn, std::size_t n, std::uint64_t t0, std::uint64_t t1) {
  constexpr std::uint32_t kInline = ~std::uint32_t{0};  // never a pooled loop's number (24 bits)
  busy_[0] = Busy{kInline, t1 - t0, t0, t1};
  record(fn, n, kInline, t0, t1);
}

void WorkerPool::print_profile() const {
  const double ns = static_cast<double>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                            std::chrono::steady_clock::now() - profile_start_)
                                            .count());
  const double per_tick = ns / static_cast<double>(stamp() - profile_start_ticks_);
  const auto us = [per_tick](std::uint64_t ticks, std::uint64_t count) {
    return count == 0 ? 0.0
                      : static_cast<double>(ticks) * per_tick / 1e3 / static_cast<double>(count);
  };
  const auto threads = static_cast<double>(busy_.size());
  std::fprintf(stderr,
               "pool profile: %zu thread(s); per loop, mean microseconds: wall = the caller's "
               "publish to done; busy = inside ranges (all threads, the busiest, the caller); "
               "imbalance = busiest - all / threads; hand-over = wall - busiest; start = publish "
               "to a worker's first range (loops a worker took part in)\n",
               busy_.size());
  std::fprintf(stderr, "%-5s %5s %8s %9s %9s %9s %9s %9s %9s %9s\n", "loop", "n", "count", "wall",
               "busy all", "busiest", "caller", "imbal.", "hand-over", "start");
  std::uint64_t wall = 0;
  std::uint64_t busy = 0;
  for (std::size_t k = 0; k < sites_.size(); ++k) {
    const LoopSite& s = sites_[k];
    wall += s.wall;
    busy += s.busy_sum;
    std::fprintf(stderr, "%-5zu %5zu %8llu %9.2f %9.2f %9.2f %9.2f %9.2f %9.2f %9.2f\n", k, s.n,
                 static_cast<unsigned long long>(s.loops), us(s.wall, s.loops),
                 us(s.busy_sum, s.loops), us(s.busy_max, s.loops), us(s.caller, s.loops),
                 us(s.busy_max, s.loops) - us(s.busy_sum, s.loops) / threads,
                 us(s.wall, s.loops) - us(s.busy_max, s.loops), us(s.start, s.started));
  }
  std::fprintf(stderr,
               "totals (ms): loops' wall %.1f, inside ranges %.1f (all threads), serial between "
               "loops %.1f\n",
               us(wall, 1) / 1e3, us(busy, 1) / 1e3, us(serial_ticks_, 1) / 1e3);
#if defined(__linux__)
  rusage r{};
  getrusage(RUSAGE_THREAD, &r);
  std::fprintf(stderr, "context switches, involuntary: caller %ld", r.ru_nivcsw);
  for (std::size_t k = 1; k < worker_involuntary_.size(); ++k)
    std::fprintf(stderr, ", worker %zu %ld", k, worker_involuntary_[k]);
  std::fprintf(stderr, "\n");
#endif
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

  const std::uint64_t t0 = profile_ ? stamp() : 0;
  work(loop, true, 0);

  const auto total = static_cast<std::uint32_t>(n);
  await(
      done_, caller_sleeps_, spin_budget_, caller_cpu_,
      [this](int cpu) {
        for (const auto& w : worker_cpu_)
          if (w.cpu.load(std::memory_order_relaxed) == cpu) return true;
        return false;
      },
      [total](std::uint32_t d) { return d == total; });
  if (profile_) record(fn, n, loop, t0, stamp());
  if (error_) {
    std::exception_ptr e;
    std::swap(e, error_);
    std::rethrow_exception(e);
  }
}

void WorkerPool::work(std::uint32_t loop, bool from_front, std::size_t thread) {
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
    const std::uint64_t began = profile_ ? stamp() : 0;
    try {
      fn(ctx, first, last);
    } catch (...) {
      const std::lock_guard<std::mutex> lock(error_mutex_);
      if (!error_) error_ = std::current_exception();
    }
    if (profile_) {  // before the ranges count as done: the caller reads it then
      const std::uint64_t ended = stamp();
      Busy& b = busy_[thread];
      if (b.loop != loop) b = Busy{loop, 0, began, ended};
      b.ticks += ended - began;
      b.last = ended;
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
    if (stop_.load(std::memory_order_acquire)) {
#if defined(__linux__)
      if (profile_) {
        rusage r{};
        getrusage(RUSAGE_THREAD, &r);
        worker_involuntary_[1 + index] = r.ru_nivcsw;
      }
#endif
      return;
    }
    work(loop_of(claim_.load(std::memory_order_acquire)), false, 1 + index);
  }
}

}  // namespace swarm::sim
