#pragma once
// A fixed set of threads, created once, that run the simulator's per-tick loops over the
// agents. for_each(n, grain, f) calls f(first, last) on consecutive index ranges covering
// [0, n) exactly once, on the caller's thread and the workers, and returns when every range
// is done. Ranges are claimed dynamically (a busy or preempted core takes fewer; the caller
// from the front, the workers from the back, so an index keeps its thread), so f must
// not depend on which thread runs which range: in the simulator each index touches only its
// own agent, and whatever depends on the order is merged afterwards in index order.
//
// Between loops the workers spin (pause) for up to 100 microseconds, then sleep on a futex:
// a tick has several loops some microseconds apart, and a sleeping thread's wake-up (a system
// call on the publishing thread, the scheduler's latency on the sleeper) costs more than the
// work it would share. Nobody makes a system call while nobody sleeps.
//
// With SWARM_POOL_PROFILE set in the environment the pool times every loop (the time stamp
// counter around each range) and writes, when it is destroyed, a table to stderr: per loop of
// the tick, how long it took on the wall clock, how much of that each thread spent running
// ranges, so what went into imbalance and hand-over, and the serial time between loops. It
// is what tells two threads' lost time apart (docs/PERFORMANCE.md); it changes no output.
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace swarm::sim {

class WorkerPool {
 public:
  // `threads` counts the caller: 0 or 1 means no worker, every loop runs inline.
  explicit WorkerPool(unsigned threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  unsigned threads() const { return static_cast<unsigned>(workers_.size()) + 1u; }

  // Rethrows (on the caller's thread) the first exception a range threw, after every range
  // has finished. Not reentrant: f must not call for_each on the same pool.
  template <typename F>
  void for_each(std::size_t n, std::size_t grain, F&& f) {
    if (grain == 0) grain = 1;
    if (workers_.empty() || n <= grain) {
      if (n == 0) return;
      if (!profile_) {
        f(std::size_t{0}, n);
        return;
      }
      const std::uint64_t t0 = stamp();
      f(std::size_t{0}, n);
      record_inline(&invoke<F>, n, t0, stamp());
      return;
    }
    run(n, grain, &invoke<F>, &f);
  }

 private:
  using Call = void (*)(void* ctx, std::size_t first, std::size_t last);
  template <typename F>
  static void invoke(void* ctx, std::size_t first, std::size_t last) {
    (*static_cast<F*>(ctx))(first, last);
  }

  void run(std::size_t n, std::size_t grain, Call fn, void* ctx);

  // --- the profile (SWARM_POOL_PROFILE) ---
  static std::uint64_t stamp();  // time stamp counter (steady_clock where there is none)
  // What one thread did in one loop: written by that thread before it counts its ranges
  // done, read by the caller once the loop is done.
  struct alignas(64) Busy {
    std::uint32_t loop = 0;
    std::uint64_t ticks = 0;  // inside ranges
    std::uint64_t first = 0;  // its first range began
    std::uint64_t last = 0;   // its last range ended
  };
  struct LoopSite {  // totals of one call site (one loop of the tick)
    Call fn = nullptr;
    std::size_t n = 0;
    std::uint64_t loops = 0;
    std::uint64_t wall = 0;      // publish to done, as the caller saw it
    std::uint64_t busy_sum = 0;  // every thread's time inside ranges
    std::uint64_t busy_max = 0;  // the busiest thread's, loop by loop
    std::uint64_t caller = 0;    // the caller's
    std::uint64_t start = 0;     // publish to the first range a worker began
    std::uint64_t started = 0;   // loops in which a worker ran a range
  };
  void record(Call fn, std::size_t n, std::uint32_t loop, std::uint64_t t0, std::uint64_t t1);
  void record_inline(Call fn, std::size_t n, std::uint64_t t0, std::uint64_t t1);
  void print_profile() const;
  bool profile_ = false;
  std::vector<Busy> busy_;  // [0] the caller, [1 + i] worker i
  std::vector<LoopSite> sites_;
  std::uint64_t last_loop_end_ = 0;  // to time the serial gaps between loops
  std::uint64_t serial_ticks_ = 0;
  std::uint64_t profile_start_ticks_ = 0;
  std::chrono::steady_clock::time_point profile_start_{};
  std::vector<long> worker_involuntary_;  // context switches, written by each worker at exit
  // Claims and runs ranges of the current loop until none is left: the caller from the
  // front, the workers from the back.
  void work(std::uint32_t loop, bool from_front, std::size_t thread);
  void worker_main(std::size_t index);

  // The current loop: its number in the high half of `claim_`, the next unclaimed index in
  // the low half. A thread claims a range with a compare-exchange on the whole word, so a
  // thread still holding a finished loop's word can never claim from the next loop.
  alignas(64) std::atomic<std::uint64_t> claim_{0};
  std::atomic<std::size_t> n_{0};
  std::atomic<std::size_t> grain_{1};
  std::atomic<Call> call_{nullptr};
  std::atomic<void*> ctx_{nullptr};
  alignas(64) std::atomic<std::uint32_t> done_{0};     // indices finished in the current loop
  alignas(64) std::atomic<std::uint32_t> started_{0};  // loops published; workers sleep on it
  std::atomic<bool> stop_{false};
  std::atomic<std::uint32_t> worker_sleepers_{0};  // workers asleep (or about to be) on started_
  std::atomic<std::uint32_t> caller_sleeps_{0};    // the caller asleep (or about to be) on done_
  std::chrono::microseconds spin_budget_{0};
  // The processor each thread last waited on (-1 unknown), so that a waiter on the same
  // processor as the thread it waits for yields instead of spinning.
  struct alignas(64) Slot {
    std::atomic<int> cpu{-1};
  };
  alignas(64) std::atomic<int> caller_cpu_{-1};
  std::vector<Slot> worker_cpu_;
  std::mutex error_mutex_;
  std::exception_ptr error_;
  std::vector<std::thread> workers_;
};

}  // namespace swarm::sim
