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
//
// Separation under frame loss, the full fault campaign (docs/ALGORITHM.md "Separation under
// frame loss"): of its 2000 runs (main c221fcf, docs/CAMPAIGN.md) 10 broke the 3 m separation
// bound, all with random frame loss (4 to 20 %). The scene files are copied from the campaign
// (tests/integration/data/faults_*.toml, as tools/swarm_campaign.py wrote them) and each run is
// cut 1 s past the time it broke the bound on e310276.
//
// Three defects of the layer (SafetyFilter::filter), each a rule now, each alone flown over
// the 10 scenes (docs/ALGORITHM.md has the numbers):
//   A, 8 runs: a follower behind a neighbour that moved away credited that neighbour's
//     velocity whole, and the neighbour came to a stop against a wall, faster than the
//     follower could brake at the half acceleration it plans with. Now the follower's velocity
//     towards it is what can still stop short of where the neighbour would stop braking at the
//     vehicle's full acceleration (the following-distance rule).
//   C, 791: braking commanded but not flown, the command's sideways change taking the
//     vehicle's acceleration. Now the braking towards the neighbour keeps the planned share.
//   B, 569 (agent 2 crashed at 40.5 s): agent 6 parked 3.17 m from where it held the crashed
//     vehicle, which was 2.61 m away. Inside the margin a neighbour that does not react now
//     pushes us back out to it.
// On e310276 (min separation, pair, time):
//   s00703 DFRPSR, 14 agents, 4 % loss: 2.250 m, agents 4-14 at 37.02 s (14 at 4.8 m/s behind 4)
//   s00586 DFRPSR, 15 agents, 5 % loss, agents 2 and 1 crashed: 2.828 m, 9-11 at 44.88 s
//   s00733 DFRPSR, 11 agents, 7 % loss: 2.321 m, 7-9 at 106.08 s
//   s00741 DFRPSR, 11 agents, 16 % loss: 2.803 m, 2-8 at 141.44 s
//   s00388 sense & avoid, 5 agents, 12 % loss: 2.807 m, 3-5 at 30.18 s
//   s00577 sense & avoid, 37 agents, 20 % loss: 2.009 m, 16-18 at 198.58 s
//   s00791 sense & avoid, 13 agents, 13 % loss, leader crashed: 2.938 m, 4-6 at 34.88 s
//   s00569 sense & avoid, 12 agents, 4 % loss, agent 2 crashed: 2.608 m, 2-6 at 43.06 s
// (s00363 and s00407, sense & avoid with 53 and 64 agents, class A, are left to the campaign
// rerun: 5 to 7 s of run each.)
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "run_helpers.hpp"

namespace {

void expect_survivors_separated(const std::string& file, double duration_s) {
  auto s = swarm::test::scenario("tests/integration/data/" + file + ".toml");
  s.duration_s = duration_s;
  const auto m = swarm::test::fly_without_trace(s, "separation_" + file);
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

TEST(FollowingDistance, DfrpsrFollowerBehindANeighbourStoppingAtAWall) {
  expect_survivors_separated("faults_s00703", 38.0);
}

TEST(FollowingDistance, DfrpsrFollowerAfterTwoCrashes) {
  expect_survivors_separated("faults_s00586", 46.0);
}

TEST(FollowingDistance, DfrpsrFollowerInTheQueue) {
  expect_survivors_separated("faults_s00733", 107.0);
}

TEST(FollowingDistance, DfrpsrFollowerAtHighLoss) {
  expect_survivors_separated("faults_s00741", 142.5);
}

TEST(FollowingDistance, SenseAndAvoidSmallSwarm) {
  expect_survivors_separated("faults_s00388_sense_avoid", 31.0);
}

TEST(FollowingDistance, SenseAndAvoidLargeSwarmAtTwentyPercentLoss) {
  expect_survivors_separated("faults_s00577_sense_avoid", 199.5);
}

TEST(BrakingFirst, SenseAndAvoidCrossingAfterTheLeaderCrashed) {
  expect_survivors_separated("faults_s00791_sense_avoid", 36.0);
}

TEST(HeldVehicleMargin, SenseAndAvoidKeepsTheMarginFromACrashedVehicle) {
  expect_survivors_separated("faults_s00569_sense_avoid", 44.0);
}

}  // namespace
