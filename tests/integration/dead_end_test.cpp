// A successor leader in a passage closed by the crashed leader's held vehicle
// (docs/ALGORITHM.md "A passage closed by a crashed vehicle"). A scene of the fault
// campaign (tools/campaigns/paper_family_faults.toml, copied to tests/integration/data/ as the
// campaign tool wrote it), cut a little past the time the swarm now reaches the destination. On
// main at e310276 the successor hovered in avoidance to the end, no destination, every bound
// kept:
// - s00099 (10 agents, an 8.2 m gap 22 m deep): the leader crashed at 28.5 s in the passage,
//   its disc touching both walls 2.2 m ahead of agent 2, walls 4 m beside it: nothing free
//   within 150 deg. Now it backs out; the swarm is out of the gap at 124.4 s and arrives at
//   165.5 s.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "run_helpers.hpp"

namespace {

void expect_the_successor_arrives(const std::string& scene, double duration_s) {
  auto s = swarm::test::scenario("tests/integration/data/faults_" + scene + ".toml");
  s.duration_s = duration_s;
  const auto m = swarm::test::fly_without_trace(s, "dead_end_" + scene);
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

}  // namespace
