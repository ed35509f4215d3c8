// Membership from traffic, in ticks (firmware/membership.hpp), and the queue's predecessor rule
// over agents that are out.
#include "firmware/membership.hpp"

#include <gtest/gtest.h>

#include <random>

#include "firmware/queue.hpp"
#include "firmware/slot_table.hpp"

using namespace swarm;
using namespace swarm::fw;

TEST(Membership, EveryoneIsAMemberUntilTheTimeoutFromBoot) {
  NeighbourTable t;
  Membership m;
  m.reset(4);
  m.update(t, 2, 149, 0, 150);  // nobody heard yet, still within the timeout from boot
  for (can::NodeId id = 1; id <= 4; ++id) EXPECT_TRUE(m.member(id)) << int(id);
  m.update(t, 2, 150, 0, 150);
  EXPECT_FALSE(m.member(1));  // the leader too: a member only while heard (leader election)
  EXPECT_TRUE(m.member(2));   // itself
  EXPECT_FALSE(m.member(3));
  EXPECT_FALSE(m.member(4));
  EXPECT_FALSE(m.member(5));  // beyond the swarm
  EXPECT_EQ(m.count(), 1);
  EXPECT_EQ(m.left(), 3u);
}

TEST(Membership, AnyFrameKeepsANodeInAndSilencePastTheTimeoutPutsItOut) {
  NeighbourTable t;
  Membership m;
  m.reset(3);
  t.on_frame(3, 100);
  t.on_frame(1, 240);  // the leader heard throughout
  m.update(t, 2, 249, 0, 150);
  EXPECT_TRUE(m.member(3));
  m.update(t, 2, 250, 0, 150);  // 150 ticks without a frame
  EXPECT_FALSE(m.member(3));
  t.on_frame(1, 400);
  t.on_frame(3, 400);  // heard again: a member at once
  m.update(t, 2, 400, 0, 150);
  EXPECT_TRUE(m.member(3));
  EXPECT_EQ(m.left(), 1u);
}

TEST(Membership, TheRegisteredSetIsFrozenAndOnlyShrinks) {
  NeighbourTable t;
  Membership m;
  m.reset(4);
  t.on_frame(3, 100);
  t.on_frame(4, 100);
  m.update(t, 2, 260, 0, 150);  // 3 and 4 out
  t.on_frame(4, 260);
  m.update(t, 2, 261, 0, 150);  // 4 back
  m.freeze_registered();
  EXPECT_FALSE(m.registered()[3]);
  EXPECT_TRUE(m.registered()[4]);
  t.on_frame(3, 262);  // 3 back after the registration: not counted in this Turn-Back
  m.update(t, 2, 262, 0, 150);
  EXPECT_TRUE(m.member(3));
  EXPECT_FALSE(m.registered()[3]);
  m.update(t, 2, 260 + 150, 0, 150);  // 4 silent again: out of the registered set too
  EXPECT_FALSE(m.registered()[4]);
}

// The leader is a member only while heard, like any other agent: its silence is what the
// leader election (SwarmState::elect) reacts to.
TEST(Membership, TheLeaderIsAMemberOnlyWhileHeard) {
  NeighbourTable t;
  Membership m;
  m.reset(4);
  t.on_frame(1, 100);
  m.update(t, 2, 249, 0, 150);
  EXPECT_TRUE(m.member(1));
  m.update(t, 2, 250, 0, 150);  // 150 ticks without a frame of the leader
  EXPECT_FALSE(m.member(1));
  EXPECT_TRUE(m.member(2));  // itself
}

// Membership::update skips its scan while nothing can change: the same sets, count and
// departures every step as the plain scan of every ID (the oracle below), over random traffic
// with silences, rejoins, a frozen registration and the timeout from boot.
TEST(Membership, SkippingTheScanGivesThePlainScansResult) {
  constexpr std::uint8_t n = 12;
  constexpr std::uint16_t timeout = 40;
  constexpr can::NodeId self = 5;
  std::mt19937 rng(7);
  for (int run = 0; run < 20; ++run) {
    NeighbourTable t;
    Membership m;
    m.reset(n);
    AgentSet live{};
    for (std::uint8_t id = 1; id <= n; ++id) live[id] = true;
    AgentSet registered = live;
    std::uint32_t left = 0;
    std::array<std::uint32_t, n + 1> silent_until{};  // a node sends nothing before this tick
    const hal::Tick boot = 3;
    for (hal::Tick now = boot; now < boot + 1500; ++now) {
      for (std::uint8_t id = 1; id <= n; ++id) {
        if (id == self) continue;
        if (rng() % 400 == 0) silent_until[id] = now + rng() % 120;  // goes quiet a while
        if (now >= silent_until[id] && rng() % 6 == 0) t.on_frame(id, now);
      }
      m.update(t, self, now, boot, timeout);
      const bool grace = now - boot < timeout;
      for (std::uint8_t id = 1; id <= n; ++id) {
        const bool l = id == self || grace || t.heard(id, now, timeout);
        if (live[id] && !l) ++left;
        live[id] = l;
        registered[id] = registered[id] && l;
      }
      if (rng() % 300 == 0) {
        m.freeze_registered();
        registered = live;
      }
      ASSERT_EQ(m.members(), live) << "run " << run << " tick " << now;
      ASSERT_EQ(m.registered(), registered) << "run " << run << " tick " << now;
      ASSERT_EQ(m.left(), left) << "run " << run << " tick " << now;
      std::uint8_t count = 0;
      for (std::uint8_t id = 1; id <= n; ++id) count = static_cast<std::uint8_t>(count + live[id]);
      ASSERT_EQ(m.count(), count);
    }
    EXPECT_GT(left, 0u);  // the traffic did put nodes out
  }
}

TEST(Membership, TheSlotTableWantsTheNamedLeaderInSlotOne) {
  SlotTable s;
  s.reset(3);
  std::array<std::uint8_t, kMaxAgents + 1> slot_of{};
  slot_of[1] = 2;
  slot_of[2] = 3;
  slot_of[3] = 1;
  EXPECT_FALSE(s.assign(slot_of, 3, 1));  // leader 1 not in slot 1: refused
  EXPECT_EQ(s.slot_of(3), 3);
  EXPECT_TRUE(s.assign(slot_of, 3, 3));
  EXPECT_EQ(s.slot_of(3), 1);
  EXPECT_EQ(s.agent_of(1), 3);
  EXPECT_FALSE(s.assign(slot_of, 3, 4));  // a leader outside the swarm
}

// fly_queue's rule: past a temporary leader that is out, to the one ahead of it.
TEST(Membership, APredecessorThatIsOutIsSkippedInTheQueue) {
  AgentSet member{};
  member.fill(true);
  const auto present = [&](std::uint8_t id) { return member[id]; };
  // Right into left: queue 1,3,2,5,4.
  EXPECT_EQ(temporary_leader(5, can::Merge::RightIntoLeft, 5, present), 2);
  member[2] = false;
  EXPECT_EQ(temporary_leader(5, can::Merge::RightIntoLeft, 5, present), 3);
  EXPECT_EQ(temporary_leader(4, can::Merge::RightIntoLeft, 5, present), 5);
  member[3] = false;
  EXPECT_EQ(temporary_leader(5, can::Merge::RightIntoLeft, 5, present), 1);
  // Left into right: 1,2,3,4,5; two out in a row.
  member.fill(true);
  member[3] = member[4] = false;
  EXPECT_EQ(temporary_leader(5, can::Merge::LeftIntoRight, 5, present), 2);
  EXPECT_EQ(temporary_leader(2, can::Merge::LeftIntoRight, 5, present), 1);
  EXPECT_EQ(temporary_leader(1, can::Merge::LeftIntoRight, 5, present), 0);  // the leader
}
