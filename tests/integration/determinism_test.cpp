// Determinism by construction: the same scenario and seed give the same bytes, whatever
// order the controllers are stepped in and however many threads step them. The scenario
// has obstacles, sensor and localization noise so that every random stream and the ray
// casting take part.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "run_helpers.hpp"

namespace {

struct Outputs {
  std::string log, trace, metrics;
};

Outputs run(const swarm::sim::Scenario& s, swarm::sim::SimulationOptions o,
            const std::string& name) {
  swarm::sim::RecorderOptions out;
  out.out_dir = swarm::test::out_dir(name);
  swarm::sim::run_scenario(s, o, out);
  return {swarm::test::slurp(out.out_dir + "/frames.log"),
          swarm::test::slurp(out.out_dir + "/trace.csv"),
          swarm::test::slurp(out.out_dir + "/metrics.json")};
}

void expect_same(const Outputs& a, const Outputs& b) {
  ASSERT_FALSE(a.log.empty());
  ASSERT_FALSE(a.trace.empty());
  EXPECT_TRUE(a.log == b.log) << "candump logs differ";
  EXPECT_TRUE(a.trace == b.trace) << "traces differ";
  EXPECT_TRUE(a.metrics == b.metrics) << "metrics differ";
}

swarm::sim::Scenario noisy() {
  return swarm::test::scenario("tests/integration/data/noisy_obstacles.toml");
}

}  // namespace

TEST(Determinism, SameSeedSameBytes) {
  const auto s = noisy();
  expect_same(run(s, {}, "det_a"), run(s, {}, "det_b"));
}

TEST(Determinism, ShuffledStepOrderSameBytes) {
  const auto s = noisy();
  expect_same(run(s, {}, "det_in"), run(s, {swarm::sim::StepOrder::Shuffled, 1}, "det_shuffled"));
}

TEST(Determinism, TwoThreadsSameBytes) {
  const auto s = noisy();
  expect_same(run(s, {}, "det_1t"), run(s, {swarm::sim::StepOrder::Shuffled, 2}, "det_2t"));
}

TEST(Determinism, AnyThreadCountSameBytes) {
  // The worker pool serves sensors, controller steps, plant steps and the recorder's rows;
  // 3 threads on 16 agents leave uneven shares, more threads than agents leave idle ones.
  const auto s = noisy();
  const Outputs one = run(s, {}, "det_threads_1");
  for (unsigned threads : {2u, 3u, 17u}) {
    SCOPED_TRACE(threads);
    expect_same(one, run(s, {swarm::sim::StepOrder::InOrder, threads},
                         "det_threads_" + std::to_string(threads)));
  }
}

TEST(Determinism, FaultsOnThreadsSameBytes) {
  // A crash (the crashed vehicle's own setpoint in the parallel plant step), frame loss and
  // sensor faults (applied serially between the parallel loops).
  for (const char* file : {"scenarios/fault_follower_crash.toml", "scenarios/fault_sensors.toml"}) {
    SCOPED_TRACE(file);
    auto s = swarm::test::scenario(file);
    s.duration_s = std::min(s.duration_s, 60.0);
    expect_same(run(s, {}, "det_fault_1"),
                run(s, {swarm::sim::StepOrder::InOrder, 2}, "det_fault_2"));
  }
}

TEST(Determinism, AnotherSeedOtherBytes) {
  // Guards the test itself: the noise really is seeded, so a different seed must show.
  auto s = noisy();
  const Outputs a = run(s, {}, "det_seed1");
  s.seed += 1;
  const Outputs b = run(s, {}, "det_seed2");
  EXPECT_NE(a.trace, b.trace);
}

TEST(Determinism, SixtyFourAgentsOneOrTwoThreadsSameBytes) {
  // The size the two-thread speed-up is measured at (docs/PERFORMANCE.md): 64 agents, with
  // localization and range noise so that every agent's random streams take part, and a 64th
  // agent so that the bus carries the firmware's maximum of senders.
  auto s = swarm::test::scenario("scenarios/v_flight_16.toml");
  s.agents = 64;
  s.duration_s = 8.0;
  s.position_noise_m = 0.05;
  s.range_noise_m = 0.02;
  const Outputs one = run(s, {}, "det64_threads_1");
  expect_same(one, run(s, {swarm::sim::StepOrder::InOrder, 2}, "det64_threads_2"));
  expect_same(one, run(s, {swarm::sim::StepOrder::Shuffled, 2}, "det64_threads_2_shuffled"));
}
