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

#include <string>

#include "run_helpers.hpp"

namespace {

void expect_the_successor_arrives(const std::string& scene, double duration_s) {
  const auto m = swarm::test::fly_campaign_scene(scene, duration_s, "dead_end");
  const auto& mission = m["mission"];
  const auto& safety = m["safety"];
  ASSERT_FALSE(safety["crashed_agents"].empty());
  swarm::test::expect_bounds_kept(safety);
  EXPECT_FALSE(mission["destination_t_s"].is_null()) << "the successor never reached it";
}

TEST(DeadEnd, TheSuccessorBacksOutOfAPassageTheCrashedLeaderClosed) {
  expect_the_successor_arrives("s00099", 175.0);
}

}  // namespace
