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

TEST(StuckInQueue, TheFollowersBehindACrashedFollowerGetPastIt) {
  swarm::test::expect_crash_scene_through("s00821", 110.0, "stuck_in_queue");
  swarm::test::expect_crash_scene_through("s00630", 160.0, "stuck_in_queue");
}

}  // namespace
