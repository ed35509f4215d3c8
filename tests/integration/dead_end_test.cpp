// A successor leader in a passage closed by the crashed leader's held vehicle
// (docs/ALGORITHM.md "A passage closed by a crashed vehicle"). Three scenes of the fault
// campaign (tools/campaigns/paper_family_faults.toml, copied to
// tests/integration/data/faults_*.toml as the campaign tool wrote them), each cut a little past the
// time the swarm now reaches the destination. On main at e310276 the successor hovered in avoidance
// to the end of every one, no destination, every bound kept:
// - s00099 (10 agents, an 8.2 m gap 22 m deep): the leader crashed at 28.5 s in the passage,
//   its disc touching both walls 2.2 m ahead of agent 2, walls 4 m beside it: nothing free
//   within 150 deg. Now it backs out; the swarm is out of the gap at 105.0 s and arrives at
//   165.5 s.
// - s00017 (8 agents, a 9 m gap 23.5 m deep): the leader crashed at 52 s in the passage, the
//   same dead end 3.3 m ahead of agent 2. Now it backs out and arrives at 273.7 s without a
//   gap exit (round the blocks); the formation is not regained within the run.
// - s00201 (16 agents, a 10 m gap 22.5 m deep): the leader crashed at 35.5 s 7 m past the
//   passage's far end; the two ways beside its disc read 5.3 m (< Safe_dist), and the chords
//   closing them passed through agent 2 (every beam ahead read 0): boxed in. Now it arrives at
//   244.9 s (no gap exit; the formation is not regained within the run).
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "run_helpers.hpp"

namespace {

void expect_the_successor_arrives(const std::string& scene, double duration_s) {
  auto s = swarm::test::scenario("tests/integration/data/faults_" + scene + ".toml");
  s.duration_s = duration_s;
  swarm::sim::RecorderOptions out;
  out.out_dir = swarm::test::out_dir("dead_end_" + scene);
  out.trace = false;
  const auto m = swarm::sim::run_scenario(s, {}, out);
  const auto& mission = m["mission"];
  const auto& safety = m["safety"];
  std::printf("%s: gap exit %s s, destination %s s, min separation %.3f m, min clearance %.3f m\n",
              scene.c_str(), mission["gap_exit_t_s"].dump().c_str(),
              mission["destination_t_s"].dump().c_str(), safety["min_separation_m"].get<double>(),
              safety["min_clearance_m"].get<double>());
  ASSERT_FALSE(safety["crashed_agents"].empty());
  EXPECT_TRUE(safety["bounds_kept"].get<bool>()) << safety.dump();
  EXPECT_EQ(safety["separation_violation_ticks"].get<int>(), 0);
  EXPECT_EQ(safety["clearance_violation_ticks"].get<int>(), 0);
  EXPECT_FALSE(mission["destination_t_s"].is_null()) << "the successor never reached it";
}

TEST(DeadEnd, TheSuccessorBacksOutOfAPassageTheCrashedLeaderClosed) {
  expect_the_successor_arrives("s00099", 175.0);
}

TEST(DeadEnd, TheSuccessorGoesRoundTheBlocksWhenTheDiscClosesThePassage) {
  expect_the_successor_arrives("s00017", 285.0);
}

TEST(DeadEnd, TheChordsOfTheWaysBesideTheDiscDoNotBoxTheSuccessorIn) {
  expect_the_successor_arrives("s00201", 255.0);
}

}  // namespace
