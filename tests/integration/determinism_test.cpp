// Determinism by construction: the same scenario and seed give the same bytes, whatever
// order the controllers are stepped in and however many threads step them. The scenario
// has obstacles, sensor and localization noise so that every random stream and the ray
// casting take part.
#include <gtest/gtest.h>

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

TEST(Determinism, AnotherSeedOtherBytes) {
  // Guards the test itself: the noise really is seeded, so a different seed must show.
  auto s = noisy();
  const Outputs a = run(s, {}, "det_seed1");
  s.seed += 1;
  const Outputs b = run(s, {}, "det_seed2");
  EXPECT_NE(a.trace, b.trace);
}
