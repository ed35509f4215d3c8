// Survivor against survivor (docs/ALGORITHM.md "Collision avoidance", the neighbours' share):
// the separation layer shares a correction with a neighbour that runs it too (each takes half,
// as in ORCA), but only the room left. A pair that already closes faster than allowed is not
// being corrected by the other's half: the other is pinned against a wall or a closed gap by
// its own obstacle constraints, or hovers in avoidance with no free direction, and halving
// the excess flew us into it. The three runs of the fault campaign's first 300 scenes
// (tools/campaigns/paper_family_faults.toml, copied to tests/integration/data/faults_*.toml
// as the campaign tool wrote them) that broke the separation bound between two survivors.
// Before (main at 0163831): s00132 (15 agents, a 4.9 m gap, no crash) agents 2 and 4 at
// 2.273 m at 25.34 s, agent 2 pressed against the left block's face; s00087 (12 agents, the
// leader crashed at 33.5 s) agents 3 and 5 at 2.375 m at 67.96 s, agent 3 hovering in
// avoidance at the closed gap; s00030 (sense & avoid, 15 agents, follower 2 crashed) agents
// 3 and 7 at 2.92 m at 125.78 s, agent 3 creeping at 0.05 to 0.2 m/s onto agent 7 at rest
// against a wall. Each run is cut a little past the time it broke the bound.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "run_helpers.hpp"

namespace {

void expect_survivors_separated(const std::string& file, double duration_s) {
  auto s = swarm::test::scenario("tests/integration/data/" + file + ".toml");
  s.duration_s = duration_s;
  swarm::sim::RecorderOptions out;
  out.out_dir = swarm::test::out_dir("separation_" + file);
  out.trace = false;
  const auto m = swarm::sim::run_scenario(s, {}, out);
  const auto& safety = m["safety"];
  std::printf(
      "%s: min separation %.3f m (pair %s at %.2f s), %d violating pair-ticks\n", file.c_str(),
      safety["min_separation_m"].get<double>(), safety["min_separation_pair"].dump().c_str(),
      safety["min_separation_t_s"].get<double>(), safety["separation_violation_ticks"].get<int>());
  EXPECT_EQ(safety["separation_violation_ticks"].get<int>(), 0) << safety.dump();
  EXPECT_GE(safety["min_separation_m"].get<double>(), s.separation_m);
  EXPECT_TRUE(safety["bounds_kept"].get<bool>());
}

TEST(SurvivorSeparation, ANeighbourPressedAgainstAWallIsNotLeftHalfTheCorrection) {
  expect_survivors_separated("faults_s00132", 40.0);
}

TEST(SurvivorSeparation, ANeighbourHoveringInAvoidanceIsNotLeftHalfTheCorrection) {
  expect_survivors_separated("faults_s00087", 80.0);
}

TEST(SurvivorSeparation, SenseAndAvoidDoesNotCreepOntoANeighbourAtRest) {
  expect_survivors_separated("faults_s00030_sense_avoid", 140.0);
}

}  // namespace
