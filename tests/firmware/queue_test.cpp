// The temporary-leader protocol of the paper, and our fix where it names a missing agent.
#include "firmware/queue.hpp"

#include <gtest/gtest.h>

#include <vector>

using namespace swarm;
using namespace swarm::fw;

namespace {

std::vector<int> leaders(can::Merge merge, std::uint8_t n) {
  std::vector<int> out;
  for (std::uint8_t id = 1; id <= n; ++id) out.push_back(temporary_leader(id, merge, n));
  return out;
}

}  // namespace

TEST(TemporaryLeader, LeftIntoRightEveryAgentFollowsIdMinusOne) {
  EXPECT_EQ(leaders(can::Merge::LeftIntoRight, 5), (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(leaders(can::Merge::LeftIntoRight, 6), (std::vector<int>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(leaders(can::Merge::LeftIntoRight, 7), (std::vector<int>{0, 1, 2, 3, 4, 5, 6}));
  // "Aligned" (ObsAng = 0) uses the same table: Merge::None falls back to it too.
  EXPECT_EQ(leaders(can::Merge::None, 5), leaders(can::Merge::LeftIntoRight, 5));
}

TEST(TemporaryLeader, RightIntoLeftOddFollowsIdMinusThreeEvenFollowsIdPlusOne) {
  // Queue 1,3,2,5,4: 3 -> (rule 0, missing) 1; 2 -> 3; 5 -> 2; 4 -> 5.
  EXPECT_EQ(leaders(can::Merge::RightIntoLeft, 5), (std::vector<int>{0, 3, 1, 5, 2}));
  // N = 7: queue 1,3,2,5,4,7,6 exactly as the paper lists it.
  EXPECT_EQ(leaders(can::Merge::RightIntoLeft, 7), (std::vector<int>{0, 3, 1, 5, 2, 7, 4}));
  // N = 6: the rule gives 6 -> 7, missing; 6 follows 4, the agent ahead of it in 1,3,2,5,4,6.
  EXPECT_EQ(leaders(can::Merge::RightIntoLeft, 6), (std::vector<int>{0, 3, 1, 5, 2, 4}));
}

TEST(TemporaryLeader, EveryAgentOnceInOneLineAtTheMaximum) {
  for (can::Merge merge : {can::Merge::LeftIntoRight, can::Merge::RightIntoLeft}) {
    for (std::uint8_t n :
         {std::uint8_t{2}, std::uint8_t{3}, std::uint8_t{5}, std::uint8_t{6}, std::uint8_t{7},
          static_cast<std::uint8_t>(kMaxAgents - 1), static_cast<std::uint8_t>(kMaxAgents)}) {
      std::array<can::NodeId, kMaxAgents> order{};
      ASSERT_EQ(queue_order(merge, n, order), n);
      std::vector<bool> seen(n + 1u, false);
      for (std::uint8_t i = 0; i < n; ++i) {
        ASSERT_GE(order[i], 1);
        ASSERT_LE(order[i], n);
        EXPECT_FALSE(seen[order[i]]);
        seen[order[i]] = true;
        // Each agent's temporary leader is the one just ahead of it in the queue.
        EXPECT_EQ(temporary_leader(order[i], merge, n), i == 0 ? 0 : order[i - 1u]);
        EXPECT_EQ(queue_position(order[i], merge, n), i);
      }
      if (merge == can::Merge::RightIntoLeft && n >= 7) {
        for (std::uint8_t id = 5; id + 1 < n; id = static_cast<std::uint8_t>(id + 2)) {
          EXPECT_EQ(temporary_leader(id, merge, n), id - 3);  // odd: ID - 3
          EXPECT_EQ(temporary_leader(id - 1, merge, n), id);  // even: ID + 1
        }
      }
    }
  }
  EXPECT_EQ(temporary_leader(200, can::Merge::LeftIntoRight, 5), 0);
}
