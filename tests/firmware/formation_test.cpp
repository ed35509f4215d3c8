#include "firmware/formation.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace swarm::fw;

TEST(Formation, LegsFollowThePaperNumbering) {
  EXPECT_FALSE(is_left_leg(1));
  EXPECT_TRUE(is_left_leg(2));
  EXPECT_FALSE(is_left_leg(3));
  EXPECT_TRUE(is_left_leg(4));
  EXPECT_EQ(immediate_leader_slot(2), 1);  // d21
  EXPECT_EQ(immediate_leader_slot(3), 1);  // d31
  EXPECT_EQ(immediate_leader_slot(4), 2);  // d42
  EXPECT_EQ(immediate_leader_slot(5), 3);
  EXPECT_EQ(rank_on_leg(2), 1);
  EXPECT_EQ(rank_on_leg(5), 2);
}

TEST(Formation, SlotOffsetsAreSpacingAlongTheLegs) {
  const VShape v{10.0f, 30.0f * 0.0174532925f};
  EXPECT_FLOAT_EQ(slot_offset(1, v).forward_m, 0.0f);
  const Offset s2 = slot_offset(2, v), s3 = slot_offset(3, v), s6 = slot_offset(6, v);
  EXPECT_NEAR(s2.forward_m, -10.0 * std::cos(M_PI / 6), 1e-5);
  EXPECT_NEAR(s2.left_m, 5.0, 1e-5);   // left leg: +y
  EXPECT_NEAR(s3.left_m, -5.0, 1e-5);  // right leg: -y
  EXPECT_NEAR(s6.left_m, 15.0, 1e-4);
  // Chaining immediate-leader offsets reproduces the leader-relative offset.
  const Offset step = offset_from_immediate_leader(6, v);
  EXPECT_NEAR(3 * step.forward_m, s6.forward_m, 1e-4);
  EXPECT_NEAR(3 * step.left_m, s6.left_m, 1e-4);
  EXPECT_FLOAT_EQ(offset_from_immediate_leader(1, v).left_m, 0.0f);
}
