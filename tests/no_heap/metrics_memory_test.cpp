// The mission metrics keep statistics, not series: once a run is under way, sampling them
// allocates nothing more however long the run goes on (a 100 000 s run stays within a few
// MB). Counted with the allocation counter around MissionMetrics::sample() alone.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "firmware/capacities.hpp"
#include "sim_host/mission_metrics.hpp"
#include "sim_host/scenario.hpp"
#include "sim_host/simulation.hpp"
#include "sim_host/streaming_stats.hpp"

namespace {

// Bytes the metrics allocate while sampling from `from_s` to the end of the run.
swarm::test::AllocationCounts sampling_allocations(double duration_s, double from_s) {
  swarm::sim::Scenario s =
      swarm::sim::load_scenario(std::string(SWARM_SOURCE_DIR) + "/scenarios/paper.toml",
                                static_cast<std::uint32_t>(swarm::fw::kMaxAgents));
  s.duration_s = duration_s;
  swarm::sim::Simulation sim(s, {});
  swarm::sim::MissionMetrics metrics;
  std::vector<swarm::sim::DeliveredFrame> delivered;
  swarm::test::AllocationCounts late;
  while (!sim.finished()) {
    delivered.clear();
    sim.prepare_tick();
    sim.step_controllers();
    const bool count = sim.time_s() >= from_s;
    if (count) swarm::test::arm();
    metrics.sample(sim);
    if (count) {
      const swarm::test::AllocationCounts c = swarm::test::disarm();
      late.news += c.news;
      late.mallocs += c.mallocs;
      late.bytes += c.bytes;
    }
    sim.finish_tick(delivered);
  }
  return late;
}

}  // namespace

// The reference run is re-formed and at its destination by 150 s; from 200 s to 1 000 s the
// metrics take 40 000 more samples of every follow distance. Keeping the series, that was
// 40 000 x 8 bytes per pair (in vector growth steps); the streaming statistics take none.
TEST(MetricsMemory, SamplingALongRunAllocatesNothingMore) {
  const swarm::test::AllocationCounts c = sampling_allocations(1000.0, 200.0);
  EXPECT_EQ(c.allocations(), 0u) << c.news << " news, " << c.mallocs << " mallocs, " << c.bytes
                                 << " bytes";
}

TEST(MetricsMemory, TheCounterSeesTheFirstSamples) {
  // Guards the test above: the first samples of a run do allocate (the pairs, the buckets).
  const swarm::test::AllocationCounts c = sampling_allocations(5.0, 0.0);
  EXPECT_GT(c.allocations(), 0u);
}

TEST(MetricsMemory, StreamingStatsAllocateOnlyWhenTheRangeWidens) {
  swarm::sim::StreamingStats s;
  for (int i = 0; i < 1000; ++i) s.add(3.0 + 57.0 * (i % 997) / 996.0);
  swarm::test::arm();
  for (int i = 0; i < 1000000; ++i) s.add(3.0 + 57.0 * (i % 9973) / 9972.0);
  const swarm::test::AllocationCounts c = swarm::test::disarm();
  EXPECT_EQ(c.allocations(), 0u);
  EXPECT_EQ(s.count(), 1001000u);
}
