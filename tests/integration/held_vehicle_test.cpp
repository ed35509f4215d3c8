// Crashed vehicles and the separation bound (docs/ALGORITHM.md "Leader loss": a silent agent
// is a vehicle held where it may have stopped). Three scenes of the fault campaign
// (tools/campaigns/paper_family_faults.toml, copied to tests/integration/data/faults_*.toml
// as the campaign tool wrote them) where a survivor flew into a crashed agent's hovering
// vehicle while the survivors held it at its last pose: the vehicle flies its last setpoint
// for the autopilot's hold (0.5 s), then brakes, and stops metres beyond it. Every pair with
// the crashed vehicle counts for the bound (scenarios/README.md "Crashed agents and the safety
// bounds"). Before (main at eb99d2e): s00139 follower 2 crashed at 41 s, 0.589 m from agent 4;
// s00144 follower 2 at 26 s, 1.737 m from agent 5; s00109 the leader at 29 s, 2.814 m from
// agent 2.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "run_helpers.hpp"

namespace {

void expect_clear_of_the_crashed(const std::string& scene) {
  const auto s = swarm::test::scenario("tests/integration/data/faults_" + scene + ".toml");
  swarm::sim::RecorderOptions out;
  out.out_dir = swarm::test::out_dir("held_" + scene);
  out.trace = false;
  const auto m = swarm::sim::run_scenario(s, {}, out);
  const auto& safety = m["safety"];
  std::printf(
      "%s: min separation %.3f m (pair %s at %.2f s), %d violating pair-ticks\n", scene.c_str(),
      safety["min_separation_m"].get<double>(), safety["min_separation_pair"].dump().c_str(),
      safety["min_separation_t_s"].get<double>(), safety["separation_violation_ticks"].get<int>());
  ASSERT_FALSE(safety["crashed_agents"].empty());
  EXPECT_EQ(safety["separation_violation_ticks"].get<int>(), 0) << safety.dump();
  EXPECT_GE(safety["min_separation_m"].get<double>(), s.separation_m);
  EXPECT_TRUE(safety["bounds_kept"].get<bool>());
}

TEST(HeldVehicle, AFollowerCrashedInTheQueueIsKeptClearOf) {
  expect_clear_of_the_crashed("s00139");
}

TEST(HeldVehicle, AFollowerCrashedInVFlightIsKeptClearOf) {
  expect_clear_of_the_crashed("s00144");
}

TEST(HeldVehicle, ALeaderCrashedBeforeTheGapIsKeptClearOf) {
  expect_clear_of_the_crashed("s00109");
}

}  // namespace

namespace {

// The last survivor (docs/ALGORITHM.md "Failsafe"): a swarm of two, the leader crashed at
// 12.5 s (fault campaign scene 18). Agent 2 hears nobody, but the bus takes its frames and
// brings none it cannot use: the other is gone, not the bus. It holds the bus-silent hover
// for offline_after (3 s) less state_stale_after (0.5 s), then elects itself and flies the
// mission alone. Before (eb99d2e): it hovered in bus_silent to the end, no destination.
TEST(HeldVehicle, TheLastSurvivorFliesTheMissionAlone) {
  const auto s = swarm::test::scenario("tests/integration/data/faults_s00018.toml");
  swarm::sim::RecorderOptions out;
  out.out_dir = swarm::test::out_dir("held_s00018");
  out.trace = false;
  const auto m = swarm::sim::run_scenario(s, {}, out);
  const auto& bus_silent = m["agent_diagnostics"][1]["failsafe"]["bus_silent"];
  std::printf("s00018: destination %s s, agent 2 bus_silent %d steps (%d entries)\n",
              m["mission"]["destination_t_s"].dump().c_str(), bus_silent["steps"].get<int>(),
              bus_silent["entries"].get<int>());
  EXPECT_TRUE(m["safety"]["bounds_kept"].get<bool>());
  ASSERT_FALSE(m["mission"]["destination_t_s"].is_null());
  EXPECT_LE(bus_silent["steps"].get<int>(), static_cast<int>(s.offline_after_ms / s.step_ms));
  EXPECT_EQ(bus_silent["entries"].get<int>(), 1);
}

}  // namespace
