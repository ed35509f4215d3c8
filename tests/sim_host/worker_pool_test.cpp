// WorkerPool: every index of every loop runs exactly once, whatever the thread count and the
// grain (the caller claims from the front, the workers from the back, so the two ends meet
// anywhere), and an exception thrown by a range reaches the caller after the loop.
#include "sim_host/worker_pool.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace swarm::sim {
namespace {

TEST(WorkerPool, EveryIndexOfEveryLoopRunsExactlyOnce) {
  for (unsigned threads : {1u, 2u, 3u, 5u}) {
    WorkerPool pool(threads);
    std::vector<std::atomic<int>> runs(200);
    for (std::size_t n = 0; n < runs.size(); n += 7) {
      for (std::size_t grain : {0u, 1u, 3u, 64u}) {
        for (auto& r : runs) r.store(0);
        pool.for_each(n, grain, [&](std::size_t first, std::size_t last) {
          ASSERT_LT(first, last);
          ASSERT_LE(last, n);
          for (std::size_t i = first; i < last; ++i) runs[i].fetch_add(1);
        });
        for (std::size_t i = 0; i < runs.size(); ++i)
          ASSERT_EQ(runs[i].load(), i < n ? 1 : 0)
              << "threads " << threads << " n " << n << " grain " << grain << " index " << i;
      }
    }
  }
}

TEST(WorkerPool, ManyShortLoopsInARow) {
  // The ticks' pattern: thousands of loops a few microseconds apart.
  WorkerPool pool(2);
  std::atomic<long> sum{0};
  for (int loop = 0; loop < 20000; ++loop) {
    pool.for_each(64, 1, [&](std::size_t first, std::size_t last) {
      for (std::size_t i = first; i < last; ++i) sum.fetch_add(static_cast<long>(i));
    });
  }
  EXPECT_EQ(sum.load(), 20000L * (63 * 64 / 2));
}

TEST(WorkerPool, AnExceptionReachesTheCallerAfterTheLoop) {
  WorkerPool pool(3);
  std::atomic<int> ran{0};
  EXPECT_THROW(pool.for_each(100, 1,
                             [&](std::size_t first, std::size_t) {
                               ran.fetch_add(1);
                               if (first == 50) throw std::runtime_error("range 50");
                             }),
               std::runtime_error);
  EXPECT_EQ(ran.load(), 100);  // the other ranges still ran
  // and the pool still works
  std::atomic<int> after{0};
  pool.for_each(10, 1, [&](std::size_t first, std::size_t last) {
    after.fetch_add(static_cast<int>(last - first));
  });
  EXPECT_EQ(after.load(), 10);
}

TEST(WorkerPool, ProfileCountsEveryLoopOfEachCallSiteAndTheRangesAllThreadsRan) {
  // SWARM_POOL_PROFILE: one row per call site in the order they first ran, with its index
  // count and how often it ran, pooled and inline (n <= grain) alike; the time inside ranges
  // is at most the loops' wall clock times the threads.
  ::setenv("SWARM_POOL_PROFILE", "1", 1);
  testing::internal::CaptureStderr();
  {
    WorkerPool pool(2);
    std::atomic<long> sum{0};
    const auto add = [&](std::size_t first, std::size_t last) {
      for (std::size_t i = first; i < last; ++i) sum.fetch_add(static_cast<long>(i));
    };
    for (int tick = 0; tick < 50; ++tick) {
      pool.for_each(64, 1, [&](std::size_t first, std::size_t last) { add(first, last); });
      pool.for_each(3, 8, [&](std::size_t first, std::size_t last) { add(first, last); });
    }
    EXPECT_EQ(sum.load(), 50L * (63 * 64 / 2 + 3));
  }
  const std::string out = testing::internal::GetCapturedStderr();
  ::unsetenv("SWARM_POOL_PROFILE");
  std::istringstream lines(out);
  std::string line;
  std::vector<std::string> rows;
  double wall = -1.0, inside = -1.0;
  while (std::getline(lines, line)) {
    if (line.rfind("0 ", 0) == 0 || line.rfind("1 ", 0) == 0) rows.push_back(line);
    if (line.rfind("totals", 0) == 0)
      std::sscanf(line.c_str(), "totals (ms): loops' wall %lf, inside ranges %lf", &wall, &inside);
  }
  ASSERT_EQ(rows.size(), 2u) << out;
  std::istringstream r0(rows[0]), r1(rows[1]);
  std::size_t site = 9, n = 0, count = 0;
  r0 >> site >> n >> count;
  EXPECT_EQ(n, 64u);
  EXPECT_EQ(count, 50u);
  r1 >> site >> n >> count;
  EXPECT_EQ(n, 3u);
  EXPECT_EQ(count, 50u);
  EXPECT_NE(out.find("2 thread(s)"), std::string::npos) << out;
  EXPECT_GE(wall, 0.0);
  EXPECT_GE(inside, 0.0);
  EXPECT_LE(inside, 2.0 * wall + 0.1) << out;
}

}  // namespace
}  // namespace swarm::sim
