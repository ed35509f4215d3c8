#include "firmware/navigation.hpp"

#include <gtest/gtest.h>

using namespace swarm;
using namespace swarm::fw;

namespace {

AgentConfig config(std::uint8_t n) {
  AgentConfig c;
  c.agent_count = n;
  c.v = VShape{10.0f, 0.6f};
  c.slot_tolerance_m = 1.0f;
  return c;
}

SlotTable slots(std::uint8_t n) {
  SlotTable t;
  t.reset(n);
  return t;
}

Detection gap_detection() {
  Detection d;
  d.obs_flag = true;
  d.count = d.ahead = 2;
  d.has_gap = true;
  d.gap.width_m = 10.0f;
  d.obs_ang_rad = d.gap.bearing_rad = -0.2f;
  return d;
}

}  // namespace

TEST(Navigation, TShapeIsTheVAroundTheLeader) {
  Navigation nav;
  const AgentConfig c = config(3);
  nav.step(Detection{}, 0.0f, SwarmPose{{100.0f, 50.0f}, 0.0f, true}, Shape{}, slots(3), c, true,
           true);
  ASSERT_TRUE(nav.tshape(slots(3)).known[0] && nav.tshape(slots(3)).known[2]);
  EXPECT_FLOAT_EQ(nav.tshape(slots(3)).points(0, 0), 100.0f);
  const Offset o3 = slot_offset(3, c.v);
  EXPECT_FLOAT_EQ(nav.tshape(slots(3)).points(0, 2), 100.0f + o3.forward_m);
  EXPECT_FLOAT_EQ(nav.tshape(slots(3)).points(1, 2), 50.0f + o3.left_m);
  EXPECT_FALSE(nav.psr());
}

TEST(Navigation, PsrLifeCycle) {
  Navigation nav;
  const AgentConfig c = config(3);
  const SwarmPose leader{{0.0f, 0.0f}, 0.0f, true};
  nav.step(Detection{}, 0.0f, leader, Shape{}, slots(3), c, true, true);
  const Shape target = nav.tshape(slots(3));

  // ObsFlag -> Reshape&Avoidance, PSR <- true, ObsFlag reset within the pass.
  nav.step(gap_detection(), 0.0f, leader, Shape{}, slots(3), c, true, true);
  EXPECT_TRUE(nav.psr());
  EXPECT_FALSE(nav.obs_flag());
  EXPECT_EQ(nav.decision().reshape_case, can::ReshapeCase::Gap);
  EXPECT_EQ(nav.decision().merge, can::Merge::LeftIntoRight);
  EXPECT_EQ(nav.reshape_count(), 1u);

  // Out of the gap, shape still distorted: Turn-Back keeps PSR.
  Shape off = target;
  off.points(0, 1) += 5.0f;
  nav.step(Detection{}, 0.0f, leader, off, slots(3), c, true, true);
  EXPECT_TRUE(nav.psr());

  // CShape matches TShape within tolerance: PSR clears.
  Shape near = target;
  near.points(0, 1) += 0.5f;
  nav.step(Detection{}, 0.0f, leader, near, slots(3), c, true, true);
  EXPECT_FALSE(nav.psr());
  EXPECT_EQ(nav.decision().reshape_case, can::ReshapeCase::None);
}

TEST(Navigation, MissingAgentKeepsPsr) {
  Navigation nav;
  const AgentConfig c = config(3);
  const SwarmPose leader{{0.0f, 0.0f}, 0.0f, true};
  nav.step(gap_detection(), 0.0f, leader, Shape{}, slots(3), c, true, true);
  nav.step(Detection{}, 0.0f, leader, Shape{}, slots(3), c, true, true);
  Shape partial = nav.tshape(slots(3));
  partial.known[2] = false;
  nav.step(Detection{}, 0.0f, leader, partial, slots(3), c, true, true);
  EXPECT_TRUE(nav.psr());
  EXPECT_LT(max_deviation(partial, nav.tshape(slots(3)), 3), 0.0f);
}

TEST(Navigation, AdoptedCommandStartsReshapeBeforeOwnDetection) {
  Navigation nav;
  nav.adopt(ReshapeDecision{can::ReshapeCase::Gap, can::Merge::RightIntoLeft, 0.3f});
  EXPECT_TRUE(nav.psr());
  EXPECT_EQ(nav.decision().merge, can::Merge::RightIntoLeft);
  nav.adopt(ReshapeDecision{});  // "none" does not cancel
  EXPECT_TRUE(nav.psr());
  nav.adopt(ReshapeDecision{can::ReshapeCase::Gap, can::Merge::RightIntoLeft, 0.3f});
  EXPECT_EQ(nav.reshape_count(), 1u);  // a repeat of the same command is not a new reshape
}

// Within an episode a decision only moves up, as more of the obstacles comes into view: single
// obstacle -> narrow gap (a second obstacle, too close) -> gap. The way down (the latched gap
// is too narrow after all) is a new episode, decided by the leader (AgentController), never a
// change of this one.
TEST(Navigation, DecisionOnlyUpgradesWithinAnEpisode) {
  using C = can::ReshapeCase;
  Navigation nav;
  nav.adopt(ReshapeDecision{C::SingleObstacle, can::Merge::None, 0.0f});
  EXPECT_EQ(nav.decision().reshape_case, C::SingleObstacle);
  nav.adopt(ReshapeDecision{C::NarrowGap, can::Merge::None, 0.0f});
  EXPECT_EQ(nav.decision().reshape_case, C::NarrowGap);
  nav.adopt(ReshapeDecision{C::Gap, can::Merge::RightIntoLeft, 0.2f});
  EXPECT_EQ(nav.decision().reshape_case, C::Gap);
  EXPECT_EQ(nav.decision().merge, can::Merge::RightIntoLeft);
  nav.adopt(ReshapeDecision{C::NarrowGap, can::Merge::None, 0.0f});
  nav.adopt(ReshapeDecision{C::SingleObstacle, can::Merge::None, 0.0f});
  EXPECT_EQ(nav.decision().reshape_case, C::Gap);
  EXPECT_EQ(nav.decision().merge, can::Merge::RightIntoLeft);
  EXPECT_EQ(nav.reshape_count(), 3u);
}
