// The leader going round a long face keeps its side (docs/ALGORITHM.md "Going round a long face:
// followers do not turn the leader back"). Scenes of the fault campaign
// (tools/campaigns/paper_family_faults.toml, copied to tests/integration/data/ as the campaign
// tool wrote them), no crash, frame loss only; the gap is narrower than Safe_dist, so Algorithm 3
// goes round the blocks (case 2). On main at 5419a80 a follower catching up along the face in
// front of the leader closed the side the leader was going round on, and the leader turned
// back along the face, again each time that happened:
// - s00828 (14 agents, a 3.5 m gap, blocks reaching 102.6 m either side): reversed at y = +95.5 m
//   (66 s) and -95.7 m (155 s); never got round, no destination in 410 s. Now round the end
//   and through by 145.6 s, destination 157.4 s.
// - s00475 (15 agents, a 3.4 m gap, blocks reaching 85.7 m): reversed at -53, +27 and -74 m
//   (68, 124, 196 s), round the far end at 305 s, some followers never through. Now out at
//   170.8 s, destination 213.4 s.
// Each run is cut a few seconds past the destination it now reaches.
#include <gtest/gtest.h>

#include <string>

#include "run_helpers.hpp"

namespace {

void expect_round_the_face(const std::string& scene, double duration_s) {
  const auto m = swarm::test::fly_campaign_scene(scene, duration_s, "face_side");
  const auto& mission = m["mission"];
  const auto& safety = m["safety"];
  swarm::test::expect_bounds_kept(safety);
  EXPECT_FALSE(mission["gap_exit_t_s"].is_null()) << "some agent never got past the blocks";
  EXPECT_FALSE(mission["destination_t_s"].is_null()) << "the leader never reached it";
}

TEST(FaceSide, FollowersAlongTheFaceDoNotTurnTheLeaderBack_s00828) {
  expect_round_the_face("s00828", 162.0);
}

TEST(FaceSide, FollowersAlongTheFaceDoNotTurnTheLeaderBack_s00475) {
  expect_round_the_face("s00475", 218.0);
}

}  // namespace
