// Heap allocations per tick of the host simulator in steady state: a count that cannot go
// stale (docs/PERFORMANCE.md, "Deterministic counts"). After a warm-up (every buffer at its
// working size) the whole tick loop of a run — sensors, controller steps, plant, bus, the
// recorder's trace rows and candump lines — runs with the process-wide counter armed, on one
// to three threads, and must stay within tests/data/perf_counts.json's bound (zero: the
// buffers are reused, the bus's per-port bookkeeping is a fixed ring).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "firmware/capacities.hpp"
#include "sim_host/run_recorder.hpp"
#include "sim_host/scenario.hpp"
#include "sim_host/simulation.hpp"
#include "sim_host/worker_pool.hpp"

namespace {

nlohmann::json bounds() {
  std::ifstream in(std::string(SWARM_SOURCE_DIR) + "/tests/data/perf_counts.json");
  return nlohmann::json::parse(in);
}

struct TickAllocations {
  std::uint64_t simulation = 0;  // prepare_tick, step_controllers, finish_tick
  std::uint64_t recorder = 0;    // sample (trace rows), frames (candump lines)
  std::uint64_t ticks = 0;
};

TickAllocations count(const std::string& file, unsigned threads, std::uint64_t warmup,
                      std::uint64_t measured) {
  swarm::sim::Scenario s =
      swarm::sim::load_scenario(std::string(SWARM_SOURCE_DIR) + "/" + file,
                                static_cast<std::uint32_t>(swarm::fw::kMaxAgents));
  swarm::sim::Simulation sim(s, {swarm::sim::StepOrder::InOrder, threads});
  swarm::sim::RecorderOptions out;
  out.out_dir =
      (std::filesystem::path(SWARM_TEST_OUT_DIR) /
       ("alloc_" + std::filesystem::path(file).stem().string() + "_" + std::to_string(threads)))
          .string();
  swarm::sim::RunRecorder recorder(sim, out);
  std::vector<swarm::sim::DeliveredFrame> delivered;
  TickAllocations a;
  for (std::uint64_t k = 0; k < warmup + measured && !sim.finished(); ++k) {
    const bool armed = k >= warmup;
    delivered.clear();
    if (armed) swarm::test::arm_process();
    sim.prepare_tick();
    sim.step_controllers();
    if (armed) a.simulation += swarm::test::disarm_process().allocations;
    if (armed) swarm::test::arm_process();
    recorder.sample(sim);
    if (armed) a.recorder += swarm::test::disarm_process().allocations;
    if (armed) swarm::test::arm_process();
    sim.finish_tick(delivered);
    if (armed) a.simulation += swarm::test::disarm_process().allocations;
    if (armed) swarm::test::arm_process();
    recorder.frames(delivered);
    if (armed) a.recorder += swarm::test::disarm_process().allocations;
    if (armed) ++a.ticks;
  }
  recorder.finish(sim);
  return a;
}

void check(const std::string& file, unsigned threads) {
  const nlohmann::json b = bounds()["allocations_per_1000_ticks"];
  // 10 s of warm-up (every buffer grown to its working size), then 20 s measured.
  const TickAllocations a = count(file, threads, 500, 1000);
  ASSERT_EQ(a.ticks, 1000u);
  std::cout << file << ", " << threads << " thread(s): " << a.simulation
            << " allocations by the simulation, " << a.recorder << " by the recorder in " << a.ticks
            << " ticks\n";
  EXPECT_LE(a.simulation, b["simulation"].get<std::uint64_t>());
  EXPECT_LE(a.recorder, b["recorder"].get<std::uint64_t>());
}

}  // namespace

TEST(HostTickAllocations, ObstaclesAndNoiseOneThread) {
  check("tests/integration/data/noisy_obstacles.toml", 1);
}

TEST(HostTickAllocations, ObstaclesAndNoiseTwoThreads) {
  check("tests/integration/data/noisy_obstacles.toml", 2);
}

TEST(HostTickAllocations, VFlightThreeThreads) {
  check("scenarios/v_flight_16.toml", 3);
}

// Not bounded here: runs with faults. A fault's events allocate when they happen (a bus-off
// episode recorded, a new leader-follower pair in the mission metrics), which is not a
// per-tick cost.

TEST(HostTickAllocations, TheProcessCounterSeesAnotherThreadsAllocation) {
  // Guards the tests above: an allocation on a worker thread is counted.
  swarm::sim::WorkerPool pool(2);
  std::vector<std::vector<int>*> made(64, nullptr);
  swarm::test::arm_process();
  pool.for_each(made.size(), 1, [&](std::size_t first, std::size_t last) {
    for (std::size_t i = first; i < last; ++i) made[i] = new std::vector<int>(10);
  });
  const auto c = swarm::test::disarm_process();
  for (auto* v : made) delete v;
  EXPECT_GE(c.allocations, made.size());
}
