#include "firmware/neighbour_table.hpp"

#include <gtest/gtest.h>

using namespace swarm;
using namespace swarm::fw;

TEST(NeighbourTable, OfflineAfterHeartbeatTimeout) {
  NeighbourTable t;
  EXPECT_FALSE(t.online(2, 0, 150));
  t.on_heartbeat(2, can::Heartbeat{}, 100);
  EXPECT_TRUE(t.online(2, 249, 150));
  EXPECT_FALSE(t.online(2, 250, 150));
  EXPECT_EQ(t.online_count(200, 150), 1);
  EXPECT_FALSE(t.online(0, 100, 150));  // invalid IDs
  EXPECT_FALSE(t.online(static_cast<can::NodeId>(kMaxAgents + 1), 100, 150));
}

TEST(NeighbourTable, StateIsExtrapolatedAndGoesStale) {
  NeighbourTable t;
  NeighbourState s;
  EXPECT_FALSE(t.state(3, 0, 25, 0.02f, s));
  t.on_pose(3, can::AgentPose{10.0f, 5.0f, 90.0f}, 100);
  EXPECT_FALSE(t.state(3, 100, 25, 0.02f, s));  // pose without motion
  t.on_motion(3, can::AgentMotion{2.0f, 0.0f, can::Mode::Formation, can::Role::Follower, 1, 3},
              100);
  ASSERT_TRUE(t.state(3, 104, 25, 0.02f, s));
  EXPECT_NEAR(s.position.x, 10.0f + 2.0f * 0.1f, 1e-5);  // 4 ticks + 1 tick of bus latency
  EXPECT_NEAR(s.heading_rad, 1.5707963f, 1e-6);
  EXPECT_EQ(s.slot, 3);
  EXPECT_FALSE(t.state(3, 126, 25, 0.02f, s));
}

TEST(NeighbourTable, SequenceRejectsRepeatsAndCountsLoss) {
  NeighbourTable t;
  std::uint32_t lost = 0, resync = 0;
  EXPECT_TRUE(t.accept_sequence(2, NeighbourTable::kPose, 0, lost, resync));
  EXPECT_FALSE(t.accept_sequence(2, NeighbourTable::kPose, 0, lost, resync));
  EXPECT_TRUE(t.accept_sequence(2, NeighbourTable::kPose, 3, lost, resync));
  EXPECT_EQ(lost, 2u);
  EXPECT_TRUE(t.accept_sequence(2, NeighbourTable::kPose, 12, lost, resync));
  EXPECT_EQ(resync, 1u);
  // Streams and senders are independent.
  EXPECT_TRUE(t.accept_sequence(2, NeighbourTable::kMotion, 12, lost, resync));
  EXPECT_TRUE(t.accept_sequence(4, NeighbourTable::kPose, 12, lost, resync));
  EXPECT_FALSE(t.accept_sequence(0, NeighbourTable::kPose, 1, lost, resync));
}
