// Gaps in close succession: the rear of the queue still inside the first passage when the
// leader reports the next gap (docs/ALGORITHM.md "Gap passage and the queue", ReportedPassages
// in firmware/gap_passage.hpp). Scenes of the fault campaign (tools/campaigns/
// paper_family_faults.toml, copied to tests/integration/data/ as the campaign tool wrote them),
// frame loss only, no crash, cut a few seconds past the time the whole queue is now out of the
// passage. On main at 5419a80 the leader turned back into Reshape for the second gap at 58 s
// (s00498) and 64 s (s00046); the agents still in the first passage (6.7 m, range noise 0.26
// and 0.23 m) read it below Safe_dist, closed it round themselves and hovered in it to the end:
// no gap exit, every bound kept. Now every agent is out (s00498 at 104.7 s, s00046 at 99.9 s).
#include <gtest/gtest.h>

#include <string>

#include "run_helpers.hpp"

namespace {

void expect_the_queue_out_of_the_first_passage(const std::string& scene, double duration_s) {
  const auto m = swarm::test::fly_campaign_scene(scene, duration_s, "reported_passages");
  const auto& mission = m["mission"];
  const auto& safety = m["safety"];
  EXPECT_TRUE(safety["crashed_agents"].empty());
  swarm::test::expect_bounds_kept(safety);
  ASSERT_FALSE(mission["gap_exit_t_s"].is_null()) << "some agent never left the first passage";
  EXPECT_LT(mission["gap_exit_t_s"].get<double>(), duration_s);
}

TEST(ReportedPassages, TheRearOfTheQueueLeavesTheFirstPassageWhenTheNextIsReported) {
  expect_the_queue_out_of_the_first_passage("s00498", 110.0);
  expect_the_queue_out_of_the_first_passage("s00046", 105.0);
}

}  // namespace
