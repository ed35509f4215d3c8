// Followers stuck in the queue behind a crashed follower (docs/ALGORITHM.md "Stuck behind a
// wreck", StuckInQueue in firmware/follower_planner.hpp). Scenes of the fault campaign
// (tools/campaigns/paper_family_faults.toml, copied to tests/integration/data/ as the campaign
// tool wrote them), cut a little past the time the swarm now reaches the destination. On main
// at ee97be8 the leader arrived and the agents behind the wreck hovered in the queue to the
// end, no gap exit, every bound kept:
// - s00821 (4 agents, a 6.3 m gap 11 m deep): agent 2 crashed at 28 s; now every agent is out
//   (gap exit 57.3 s in this cut run) and the swarm arrives at 102.9 s.
// - s00630 (15 agents, a 6.1 m gap 25 m deep): agent 2 crashed at 39.5 s just past the exit;
//   agents 4 to 7 hovered inside the passage behind its disc and 8 to 15 in a line at the mouth.
//   Now they back out and go round the blocks: every agent is out at 131.6 s, and the swarm
//   (the leader) arrives at 117.7 s.
#include <gtest/gtest.h>

#include <string>

#include "run_helpers.hpp"

namespace {

void expect_the_queue_past_the_wreck(const std::string& scene, double duration_s) {
  const auto m = swarm::test::fly_campaign_scene(scene, duration_s, "stuck_in_queue");
  const auto& mission = m["mission"];
  const auto& safety = m["safety"];
  ASSERT_FALSE(safety["crashed_agents"].empty());
  swarm::test::expect_bounds_kept(safety);
  ASSERT_FALSE(mission["gap_exit_t_s"].is_null()) << "some agent never got past the obstacles";
  EXPECT_FALSE(mission["destination_t_s"].is_null());
}

TEST(StuckInQueue, TheFollowersBehindACrashedFollowerGetPastIt) {
  expect_the_queue_past_the_wreck("s00821", 110.0);
  expect_the_queue_past_the_wreck("s00630", 160.0);
}

}  // namespace
