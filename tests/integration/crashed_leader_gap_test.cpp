// A crashed leader's held disc at a passage's exit (docs/ALGORITHM.md "Boxed in behind a
// crashed leader", open_gaps_beside_held_vehicles in firmware/held_vehicles.hpp). Scenes of
// the fault campaign (tools/campaigns/paper_family_faults.toml, copied to
// tests/integration/data/ as the campaign tool wrote them), cut a little past the time the
// swarm now reaches the destination. On main at 0bc87f4 (results.csv: not_through) the
// successor and the follower ahead of it in the queue hovered in or at the passage to the end
// of the run, every bound kept; the sense & avoid baseline passes both:
// - s00672 (7 agents, a 10.2 m gap 9.5 m deep): agents 1 and 2 crash at 39.5 s past the
//   successor (agent 3), which hovered at (132.3, -6.0), setpoint 0, boxed in by the chords
//   to their discs; now every agent is out (gap exit) at 94.1 s and the swarm arrives at 124.5 s.
// - s00681 (4 agents, a 10.2 m gap 7.5 m deep): agent 1 crashes at 56.5 s 5 m past the exit,
//   agent 3 (next in the queue) hovering between its disc and the successor, which dithered
//   at the mouth; now every agent is out at 126.2 s and the swarm arrives at 227.8 s.
#include <gtest/gtest.h>

#include <string>

#include "run_helpers.hpp"

namespace {

TEST(CrashedLeaderGap, TheSuccessorIsNotShutInByChordsToTheHeldDisc) {
  swarm::test::expect_crash_scene_through("s00672", 135.0, "crashed_leader_gap");
  swarm::test::expect_crash_scene_through("s00681", 240.0, "crashed_leader_gap");
}

}  // namespace
