// The swarm state (firmware/swarm_state.hpp): the only writer of phase, epoch and the slot
// table, on the leader's words (followers) and on the leader planner's transitions.
#include "firmware/swarm_state.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <initializer_list>
#include <numeric>
#include <random>

#include "firmware/body_frame.hpp"
#include "firmware/formation.hpp"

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

// --- leader election (SwarmState::elect, docs/ALGORITHM.md "Leader loss") ---------------------

namespace {

AgentSet set_of(std::initializer_list<int> ids) {
  AgentSet s{};
  for (int id : ids) s[static_cast<std::size_t>(id)] = true;
  return s;
}

}  // namespace

TEST(LeaderElection, AHeardLeaderStays) {
  SwarmState s(follower(3, 5));
  EXPECT_EQ(s.elect(set_of({1, 2, 3, 4, 5}), set_of({1}), 5, 3), SwarmState::LeaderChange::None);
  EXPECT_EQ(s.leader(), 1);
  EXPECT_EQ(s.term(), 0u);
  EXPECT_FALSE(s.take_over_due());
}

TEST(LeaderElection, ALostLeaderIsSucceededByTheLowestMember) {
  SwarmState s(follower(4, 5));
  EXPECT_EQ(s.elect(set_of({3, 4, 5}), set_of({}), 5, 4), SwarmState::LeaderChange::Elected);
  EXPECT_EQ(s.leader(), 3);  // 1 and 2 both unheard
  EXPECT_EQ(s.term(), 1u);
  EXPECT_FALSE(s.take_over_due());  // not this agent
  // Its successor lost too: the next lowest, which may be this agent.
  EXPECT_EQ(s.elect(set_of({4, 5}), set_of({}), 5, 4), SwarmState::LeaderChange::Elected);
  EXPECT_EQ(s.leader(), 4);
  EXPECT_TRUE(s.leads(4));
  EXPECT_TRUE(s.take_over_due());
  EXPECT_EQ(s.term(), 2u);
}

TEST(LeaderElection, ThisAgentIsAlwaysACandidate) {
  SwarmState s(follower(5, 5));
  // Nobody heard, not even itself in the set: it leads alone.
  EXPECT_EQ(s.elect(set_of({}), set_of({}), 5, 5), SwarmState::LeaderChange::Elected);
  EXPECT_EQ(s.leader(), 5);
}

TEST(LeaderElection, EverySurvivorReachesTheSameLeaderFromTheSameMembers) {
  const AgentSet members = set_of({2, 3, 5, 6});
  for (can::NodeId self : {2, 3, 5, 6}) {
    SwarmState s(follower(self, 6));
    s.elect(members, set_of({}), 6, self);
    EXPECT_EQ(s.leader(), 2) << int(self);
    EXPECT_EQ(s.take_over_due(), self == 2) << int(self);
  }
}

TEST(LeaderElection, ALowerClaimantIsFollowedAndALeaderYieldsToIt) {
  // Agent 3 leads (1 and 2 were lost); 2 comes back claiming the lead (a partition healed).
  SwarmState s(follower(3, 5));
  s.elect(set_of({3, 4, 5}), set_of({}), 5, 3);
  ASSERT_TRUE(s.leads(3));
  s.take_over();
  // Followed once the claim stood for state_stale_after_ticks (25): a claim replayed from a
  // transmit queue flushed after a silence is gone before that.
  const AgentConfig cfg = follower(3, 5);
  for (int k = 1; k < cfg.state_stale_after_ticks; ++k) {
    ASSERT_EQ(s.elect(set_of({2, 3, 4, 5}), set_of({2}), 5, 3), SwarmState::LeaderChange::None)
        << k;
  }
  EXPECT_EQ(s.elect(set_of({2, 3, 4, 5}), set_of({2}), 5, 3), SwarmState::LeaderChange::Yielded);
  EXPECT_EQ(s.leader(), 2);
  EXPECT_FALSE(s.take_over_due());
  // A claim from an agent that is not a member (its last words, long ago) counts for nothing.
  SwarmState f(follower(4, 5));
  EXPECT_EQ(f.elect(set_of({3, 4, 5}), set_of({}), 5, 4), SwarmState::LeaderChange::Elected);
  EXPECT_EQ(f.elect(set_of({3, 4, 5}), set_of({1}), 5, 4), SwarmState::LeaderChange::None);
  EXPECT_EQ(f.leader(), 3);
}

TEST(LeaderElection, AHigherClaimantIsIgnoredButALeaderTakesItsFollowersOverOnce) {
  // Follower 4 of leader 1 hears 3 claim: 1 is heard, 3 is no successor.
  SwarmState f(follower(4, 5));
  EXPECT_EQ(f.elect(set_of({1, 2, 3, 4, 5}), set_of({3}), 5, 4), SwarmState::LeaderChange::None);
  EXPECT_EQ(f.leader(), 1);
  // Leader 1 hears the rival 3: it keeps the lead and owes one take-over (another epoch for
  // the rival's followers), not one per step the rival is heard.
  SwarmState l(follower(1, 5));
  EXPECT_EQ(l.elect(set_of({1, 2, 3, 4, 5}), set_of({3}), 5, 1), SwarmState::LeaderChange::None);
  EXPECT_TRUE(l.take_over_due());
  l.take_over();
  l.elect(set_of({1, 2, 3, 4, 5}), set_of({3}), 5, 1);
  EXPECT_FALSE(l.take_over_due());
  l.elect(set_of({1, 2, 3, 4, 5}), set_of({}), 5, 1);
  l.elect(set_of({1, 2, 3, 4, 5}), set_of({3}), 5, 1);  // another rival later: another one
  EXPECT_TRUE(l.take_over_due());
}

TEST(LeaderElection, AClaimGoneBeforeItStoodIsNotFollowed) {
  // The old leader's queue flushed after a silence: two claims of it, then its fresh word
  // (follower). Nobody yields: the successor keeps the swarm.
  SwarmState s(follower(2, 5));
  s.elect(set_of({2, 3, 4, 5}), set_of({}), 5, 2);
  ASSERT_TRUE(s.leads(2));
  s.take_over();
  EXPECT_EQ(s.elect(set_of({1, 2, 3, 4, 5}), set_of({1}), 5, 2), SwarmState::LeaderChange::None);
  EXPECT_EQ(s.elect(set_of({1, 2, 3, 4, 5}), set_of({1}), 5, 2), SwarmState::LeaderChange::None);
  for (int k = 0; k < 100; ++k) s.elect(set_of({1, 2, 3, 4, 5}), set_of({}), 5, 2);
  EXPECT_EQ(s.leader(), 2);
}

TEST(LeaderElection, ALeaderThatHearsItsSuccessorClaimForTheTimeoutIsUnheardAndYields) {
  // Leader 1's transmitter is silent: 2 succeeded it and claims the lead. 1 hears the claim
  // for offline_after_ticks without a break: it yields to 2, follows it from 2's old slot,
  // and takes every separation correction whole (unheard()).
  const AgentConfig cfg = follower(1, 5);
  SwarmState l(cfg);
  ASSERT_TRUE(l.leads(1));
  for (int k = 1; k < cfg.offline_after_ticks; ++k) {
    ASSERT_EQ(l.elect(set_of({1, 2, 3, 4, 5}), set_of({2, 3}), 5, 1),
              SwarmState::LeaderChange::None)
        << k;
    if (k == 1) l.take_over();  // the rival's edge
  }
  EXPECT_FALSE(l.unheard());
  EXPECT_EQ(l.elect(set_of({1, 2, 3, 4, 5}), set_of({2, 3}), 5, 1),
            SwarmState::LeaderChange::Yielded);
  EXPECT_EQ(l.leader(), 2);  // the lowest claimant
  EXPECT_TRUE(l.unheard());
  EXPECT_EQ(l.slots().slot_of(2), 1);
  EXPECT_EQ(l.slots().slot_of(1), 2);
  EXPECT_EQ(l.slots().slot_of(3), 3);
  // A break in the claim restarts the count.
  SwarmState m(cfg);
  for (int k = 0; k < 2 * cfg.offline_after_ticks; ++k) {
    m.elect(set_of({1, 2, 3, 4, 5}), k % 100 == 99 ? set_of({}) : set_of({2}), 5, 1);
  }
  EXPECT_TRUE(m.leads(1));
  EXPECT_FALSE(m.unheard());
}

TEST(LeaderElection, ALeaderThatAMemberStillNamesIsHeardAndDoesNotYield) {
  // Agent 2 is deaf to leader 1 alone: it claims the lead without a break, but 3's Heartbeat
  // names 1 leader. 1 is heard: it keeps the lead, however long 2 claims, and knows a rival
  // claims (rival_heard(): whole separation corrections). Once nobody names it (its
  // transmitter fails as well), the claim counts from then: it yields offline_after later.
  const AgentConfig cfg = follower(1, 5);
  SwarmState l(cfg);
  const AgentSet all = set_of({1, 2, 3, 4, 5});
  for (int k = 0; k < 3 * cfg.offline_after_ticks; ++k) {
    ASSERT_EQ(l.elect(all, set_of({2}), 5, 1, set_of({3})), SwarmState::LeaderChange::None) << k;
    if (k == 0) l.take_over();
  }
  EXPECT_TRUE(l.leads(1));
  EXPECT_FALSE(l.unheard());
  EXPECT_TRUE(l.rival_heard());
  for (int k = 1; k < cfg.offline_after_ticks; ++k) {
    ASSERT_EQ(l.elect(all, set_of({2}), 5, 1, set_of({})), SwarmState::LeaderChange::None) << k;
  }
  EXPECT_EQ(l.elect(all, set_of({2}), 5, 1, set_of({})), SwarmState::LeaderChange::Yielded);
  EXPECT_EQ(l.leader(), 2);
  EXPECT_TRUE(l.unheard());
  EXPECT_FALSE(l.rival_heard());  // it follows 2 now
}

TEST(LeaderElection, ATakeOverStartsAnEpochBeyondItsOwnAndTheRivals) {
  SwarmState s(follower(2, 5));
  s.on_reshape_command(command(4, can::Phase::Reshape), follower(2, 5));
  s.elect(set_of({2, 3, 4, 5}), set_of({}), 5, 2);
  s.take_over();
  EXPECT_EQ(s.epoch(), 5);
  EXPECT_EQ(s.phase(), can::Phase::Formation);
  EXPECT_FALSE(s.assignment_applied());
  s.on_rival_reshape(command(9, can::Phase::TurnBack));
  s.take_over();
  EXPECT_EQ(s.epoch(), 10);
  s.on_rival_reshape(command(7, can::Phase::TurnBack));  // behind this agent: its own + 1
  s.take_over();
  EXPECT_EQ(s.epoch(), 11);
  // 8-bit epochs compare by their difference (a window of 127): 255 is 12 behind 11.
  s.on_rival_reshape(command(255, can::Phase::TurnBack));
  s.take_over();
  EXPECT_EQ(s.epoch(), 12);
  // and 255 is ahead of 254: past it, wrapping to 0.
  SwarmState w(follower(2, 5));
  w.on_reshape_command(command(254, can::Phase::Reshape), follower(2, 5));
  w.on_rival_reshape(command(255, can::Phase::TurnBack));
  w.elect(set_of({2, 3, 4, 5}), set_of({}), 5, 2);
  w.take_over();
  EXPECT_EQ(w.epoch(), 0);
}

TEST(LeaderElection, TheNewLeadersSlotTableTakesItInSlotOne) {
  SwarmState s(follower(2, 4));
  s.elect(set_of({2, 3, 4}), set_of({}), 4, 2);
  std::array<std::uint8_t, kMaxAgents + 1> slot_of{};
  slot_of[1] = 4;
  slot_of[2] = 1;
  slot_of[3] = 2;
  slot_of[4] = 3;
  EXPECT_TRUE(s.apply_assignment(slot_of, 4));
  EXPECT_EQ(s.slots().slot_of(2), 1);
}

// A successor that yields goes back to the table it followed, not to the one it made as
// leader (itself in slot 1): the leader it yields to announces a table only when it takes
// over, which it does only for a rival it heard (fault_bus_errors: agent 2 led for a tick).
TEST(LeaderElection, AYieldingSuccessorGoesBackToTheTableItFollowed) {
  const AgentConfig c = follower(2, 3);
  SwarmState s(c);
  EXPECT_EQ(s.elect(set_of({2, 3}), set_of({}), 3, 2), SwarmState::LeaderChange::Elected);
  ASSERT_TRUE(s.take_over_due());
  s.take_over();
  std::array<std::uint8_t, kMaxAgents + 1> table{};
  table[1] = 3;  // the successor's registration: itself in slot 1
  table[2] = 1;
  table[3] = 2;
  ASSERT_TRUE(s.apply_assignment(table, 3));
  EXPECT_EQ(s.slots().slot_of(2), 1);
  for (int k = 1; k < c.state_stale_after_ticks; ++k) s.elect(set_of({1, 2, 3}), set_of({1}), 3, 2);
  EXPECT_EQ(s.elect(set_of({1, 2, 3}), set_of({1}), 3, 2), SwarmState::LeaderChange::Yielded);
  EXPECT_EQ(s.leader(), 1);
  EXPECT_EQ(s.slots().slot_of(1), 1);
  EXPECT_EQ(s.slots().slot_of(2), 2);
  EXPECT_EQ(s.slots().slot_of(3), 3);
  EXPECT_EQ(s.queue_slots().slot_of(2), 2);
}

// TShape is worked out when read (Navigation::tshape()): against the brute-force form it
// replaces, every slot's point worked out on every pass without an obstacle from the table of
// that pass, over random passes, obstacles, unknown leaders, tables and reads.
namespace {

Shape eager_tshape(const SwarmPose& leader, const SlotTable& slots, const AgentConfig& cfg) {
  Shape t;
  if (!leader.known) return t;
  const BodyToWorld to_world(leader.leader_heading_rad);
  for (std::uint8_t id = 1; id <= cfg.agent_count; ++id) {
    const Point p = to_world.at(leader.leader_position, slot_offset(slots.slot_of(id), cfg.v));
    t.set(id, p.x, p.y);
  }
  return t;
}

void expect_same_points(const Shape& got, const Shape& want, std::uint8_t n, int pass) {
  for (std::uint8_t i = 0; i < n; ++i) {
    ASSERT_EQ(got.known[i], want.known[i]) << "pass " << pass << " agent " << i + 1;
    if (!want.known[i]) continue;
    ASSERT_EQ(got.points(0, i), want.points(0, i)) << "pass " << pass << " agent " << i + 1;
    ASSERT_EQ(got.points(1, i), want.points(1, i)) << "pass " << pass << " agent " << i + 1;
  }
}

}  // namespace

TEST(SwarmState, TShapeWorkedOutWhenReadIsTheShapeOfTheLastPassWithoutAnObstacle) {
  for (const std::uint8_t n : {std::uint8_t{5}, std::uint8_t{kMaxAgents}}) {
    AgentConfig cfg = follower(1, n);
    cfg.v = VShape{7.5f, 0.55f};
    SwarmState s(cfg);
    SlotTable table;  // the oracle's copy of the table in force
    table.reset(n);
    Shape want;  // nothing known before the first pass
    std::mt19937 rng(20261217u + n);
    std::uniform_real_distribution<float> coord(-500.0f, 500.0f);
    std::uniform_real_distribution<float> heading(-3.1f, 3.1f);
    std::uniform_int_distribution<int> percent(0, 99);
    for (int pass = 0; pass < 3000; ++pass) {
      if (percent(rng) < 10) {
        // Another table, now and then no permutation (refused: the table stays).
        std::array<std::uint8_t, kMaxAgents + 1> slot_of{};
        std::iota(slot_of.begin() + 1, slot_of.begin() + 1 + n, std::uint8_t{1});
        std::shuffle(slot_of.begin() + 2, slot_of.begin() + 1 + n, rng);
        if (percent(rng) < 20) slot_of[n] = slot_of[n - 1];
        s.apply_assignment(slot_of, n);
        table.assign(slot_of, n, 1);
        ASSERT_EQ(s.slots().slot_of(n), table.slot_of(n));
      }
      Detection d;
      d.obs_flag = percent(rng) < 30;  // a pass that keeps the TShape of an earlier one
      const SwarmPose leader{{coord(rng), coord(rng)}, heading(rng), percent(rng) < 90};
      s.navigate(d, 0.0f, leader, Shape{}, cfg, false, false);
      if (!d.obs_flag) want = eager_tshape(leader, table, cfg);
      if (percent(rng) < 25) expect_same_points(s.tshape(), want, n, pass);
    }
    expect_same_points(s.tshape(), want, n, -1);
  }
}

// The same across the election's change of table: a leader that yields goes back to the table
// it followed after the pass, whose TShape is still the table of the pass.
TEST(LeaderElection, TheTShapeOfAPassBeforeAYieldIsOnTheTableOfThatPass) {
  const AgentConfig c = follower(2, 3);
  SwarmState s(c);
  s.elect(set_of({2, 3}), set_of({}), 3, 2);
  s.take_over();
  std::array<std::uint8_t, kMaxAgents + 1> table{};
  table[1] = 3;
  table[2] = 1;
  table[3] = 2;
  ASSERT_TRUE(s.apply_assignment(table, 3));
  const SlotTable before = s.slots();
  const SwarmPose leader{{40.0f, -12.0f}, 0.7f, true};
  s.navigate(Detection{}, 0.0f, leader, Shape{}, c, false, false);
  for (int k = 0; k < c.state_stale_after_ticks; ++k) s.elect(set_of({1, 2, 3}), set_of({1}), 3, 2);
  ASSERT_EQ(s.leader(), 1);
  ASSERT_NE(s.slots().slot_of(2), before.slot_of(2));
  expect_same_points(s.tshape(), eager_tshape(leader, before, c), 3, 0);
}
