// The swarm state (firmware/swarm_state.hpp): the only writer of phase, epoch and the slot
// table, on the leader's words (followers) and on the leader planner's transitions.
#include "firmware/swarm_state.hpp"

#include <gtest/gtest.h>

using namespace swarm;
using namespace swarm::fw;

namespace {

AgentConfig follower(can::NodeId id, std::uint8_t n) {
  AgentConfig c;
  c.id = id;
  c.agent_count = n;
  return c;
}

can::ReshapeCommand command(std::uint8_t epoch, can::Phase phase) {
  can::ReshapeCommand m;
  m.epoch = epoch;
  m.reshape_case = can::ReshapeCase::Gap;
  m.merge = can::Merge::LeftIntoRight;
  m.phase = phase;
  return m;
}

}  // namespace

TEST(SwarmState, TheLeaderIsTheFirstLeaderAndTheRoleFollowsFromIt) {
  const SwarmState s(follower(2, 5));
  EXPECT_EQ(s.leader(), kFirstLeader);
  EXPECT_TRUE(s.leads(kFirstLeader));
  EXPECT_FALSE(s.leads(2));
  EXPECT_EQ(s.phase(), can::Phase::Formation);
  EXPECT_EQ(s.slots().slot_of(4), 4);
}

TEST(SwarmState, AFollowerTakesTheLeadersEpisodeAndItsPassages) {
  const AgentConfig c = follower(3, 5);
  SwarmState s(c);
  const std::uint32_t p0 = s.passage();
  s.on_reshape_command(command(1, can::Phase::Reshape), c);
  EXPECT_EQ(s.epoch(), 1);
  EXPECT_EQ(s.phase(), can::Phase::Reshape);
  EXPECT_TRUE(s.navigation().psr());
  EXPECT_EQ(s.decision().reshape_case, can::ReshapeCase::Gap);
  EXPECT_EQ(s.passage(), p0 + 1);
  s.on_reshape_command(command(1, can::Phase::Reshape), c);  // repeated: nothing new
  EXPECT_EQ(s.passage(), p0 + 1);
  s.on_reshape_command(command(1, can::Phase::TurnBack), c);
  EXPECT_EQ(s.phase(), can::Phase::TurnBack);
  EXPECT_EQ(s.passage(), p0 + 1);
  s.on_reshape_command(command(1, can::Phase::Reshape), c);  // the episode goes on: a passage
  EXPECT_EQ(s.passage(), p0 + 2);
  EXPECT_FALSE(s.assignment_applied());
  s.on_reshape_command(command(1, can::Phase::Formation), c);
  EXPECT_EQ(s.phase(), can::Phase::Formation);
  EXPECT_FALSE(s.navigation().psr());
}

TEST(SwarmState, TheLeaderIgnoresReshapeCommandsAndSlotAssignments) {
  const AgentConfig c = follower(kFirstLeader, 3);
  SwarmState s(c);
  s.on_reshape_command(command(4, can::Phase::Reshape), c);
  EXPECT_EQ(s.epoch(), 0);
  EXPECT_EQ(s.phase(), can::Phase::Formation);
  s.on_slot_assignment(can::SlotAssignment{0, 2, 3, 3}, c);
  s.on_slot_assignment(can::SlotAssignment{0, 3, 2, 3}, c);
  s.on_slot_assignment(can::SlotAssignment{0, 1, 1, 3}, c);
  EXPECT_EQ(s.slots().slot_of(2), 2);
  EXPECT_FALSE(s.assignment_applied());
}

TEST(SwarmState, AFollowerAppliesACompleteAssignmentOfItsEpochOnly) {
  const AgentConfig c = follower(2, 3);
  SwarmState s(c);
  s.on_slot_assignment(can::SlotAssignment{1, 2, 3, 3}, c);  // another epoch: ignored
  s.on_slot_assignment(can::SlotAssignment{0, 2, 3, 3}, c);
  s.on_slot_assignment(can::SlotAssignment{0, 3, 2, 3}, c);
  EXPECT_FALSE(s.assignment_applied());  // not complete yet
  s.on_slot_assignment(can::SlotAssignment{0, 1, 1, 3}, c);
  EXPECT_TRUE(s.assignment_applied());
  EXPECT_EQ(s.slots().slot_of(2), 3);
  EXPECT_EQ(s.slots().agent_of(2), 3);
}

TEST(SwarmState, TheLeadersTransitionsWalkThePhases) {
  const AgentConfig c = follower(kFirstLeader, 3);
  SwarmState s(c);
  s.begin_episode();
  EXPECT_EQ(s.epoch(), 1);
  EXPECT_EQ(s.phase(), can::Phase::Reshape);
  s.begin_turn_back();
  EXPECT_EQ(s.phase(), can::Phase::TurnBack);
  std::array<std::uint8_t, kMaxAgents + 1> table{};
  table[1] = 2;  // the leader out of slot 1: refused, but the Turn-Back goes on
  table[2] = 1;
  table[3] = 3;
  EXPECT_FALSE(s.apply_assignment(table, 3));
  EXPECT_TRUE(s.assignment_applied());
  EXPECT_EQ(s.slots().slot_of(1), 1);
  s.continue_episode();
  EXPECT_EQ(s.phase(), can::Phase::Reshape);
  EXPECT_EQ(s.epoch(), 1);
  EXPECT_FALSE(s.assignment_applied());
  s.formation_regained();
  EXPECT_EQ(s.phase(), can::Phase::Formation);
}
