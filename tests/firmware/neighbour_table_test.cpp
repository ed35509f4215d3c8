#include "firmware/neighbour_table.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#include "firmware/fmath.hpp"
#include "firmware/shape.hpp"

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

// locate() and describe(), the two halves of state() that the CShape and the safety filter
// call (the filter describes only the neighbours within its reach), against the formula of
// state() written out here, bit for bit, over random tables: pose and motion present or not,
// stale or fresh, IDs out of range.
TEST(NeighbourTable, LocateAndDescribeAreStateBitForBit) {
  std::mt19937 rng(1301);
  std::uniform_real_distribution<float> coord(-500.0f, 500.0f);
  std::uniform_real_distribution<float> speed(-12.0f, 12.0f);
  std::uniform_real_distribution<float> heading(-180.0f, 180.0f);
  std::uniform_int_distribution<int> tick(0, 400);
  std::uniform_int_distribution<int> coin(0, 3);
  const auto same = [](float a, float b) {
    std::uint32_t x = 0, y = 0;
    std::memcpy(&x, &a, sizeof x);
    std::memcpy(&y, &b, sizeof y);
    return x == y;
  };
  int located = 0, refused = 0;
  for (int table = 0; table < 20; ++table) {
    NeighbourTable t;
    struct Sent {
      can::AgentPose pose;
      can::AgentMotion motion;
      hal::Tick pose_tick = 0, motion_tick = 0;
      bool has_pose = false, has_motion = false;
    };
    std::array<Sent, kMaxAgents + 1> sent{};
    for (std::size_t id = 1; id <= kMaxAgents; ++id) {
      Sent& e = sent[id];
      const auto nid = static_cast<can::NodeId>(id);
      if (coin(rng) != 0) {
        e.pose = {coord(rng), coord(rng), heading(rng)};
        e.pose_tick = static_cast<hal::Tick>(tick(rng));
        e.has_pose = true;
        t.on_pose(nid, e.pose, e.pose_tick);
      }
      if (coin(rng) != 0) {
        e.motion = {speed(rng),
                    speed(rng),
                    static_cast<can::Mode>(coin(rng)),
                    can::Role::Follower,
                    static_cast<can::NodeId>(1 + coin(rng)),
                    static_cast<std::uint8_t>(id)};
        e.motion_tick = static_cast<hal::Tick>(tick(rng));
        e.has_motion = true;
        t.on_motion(nid, e.motion, e.motion_tick);
      }
    }
    const hal::Tick now = 400u + static_cast<hal::Tick>(tick(rng));
    const auto stale_after = static_cast<std::uint16_t>(50 + tick(rng));
    const float dt_s = 0.02f;
    for (int raw = 0; raw <= static_cast<int>(kMaxAgents) + 1; ++raw) {
      const auto id = static_cast<can::NodeId>(raw);
      NeighbourState full, half;
      const bool by_state = t.state(id, now, stale_after, dt_s, full);
      const bool by_locate = t.locate(id, now, stale_after, dt_s, half);
      ASSERT_EQ(by_state, by_locate) << "id " << raw;
      const bool in_range = raw >= 1 && raw <= static_cast<int>(kMaxAgents);
      const Sent* e = in_range ? &sent[static_cast<std::size_t>(raw)] : nullptr;
      const bool fresh = e != nullptr && e->has_pose && e->has_motion &&
                         now - e->pose_tick <= stale_after && now - e->motion_tick <= stale_after;
      ASSERT_EQ(by_locate, fresh) << "id " << raw;
      if (!fresh) {
        ++refused;
        continue;
      }
      ++located;
      const float age = static_cast<float>(now - e->pose_tick + 1u) * dt_s;
      const float px = e->pose.x_m + e->motion.vx_mps * age;
      const float py = e->pose.y_m + e->motion.vy_mps * age;
      EXPECT_TRUE(same(half.age_s, age) && same(half.position.x, px) && same(half.position.y, py));
      t.describe(id, half);
      for (const NeighbourState* s : {&full, &half}) {
        EXPECT_TRUE(same(s->age_s, age) && same(s->position.x, px) && same(s->position.y, py))
            << "id " << raw;
        EXPECT_TRUE(same(s->velocity.x, e->motion.vx_mps) && same(s->velocity.y, e->motion.vy_mps));
        EXPECT_TRUE(same(s->heading_rad, e->pose.heading_deg * fm::kRadPerDeg));
        EXPECT_EQ(s->mode, e->motion.mode);
        EXPECT_EQ(s->leader, e->motion.leader);
        EXPECT_EQ(s->slot, e->motion.slot);
      }
    }
  }
  EXPECT_GT(located, 100);  // both kinds well represented
  EXPECT_GT(refused, 100);
}

// AgentBits (the claimants' set) against the plain AgentSet: the same members, walked in
// ascending order, over random sets of every density, IDs 0 and kMaxAgents at the edges.
TEST(AgentBits, WalksTheSameIdsAsTheAgentSet) {
  std::mt19937 rng(5);
  for (int run = 0; run < 500; ++run) {
    AgentBits bits;
    AgentSet set{};
    const unsigned density = 1u + rng() % 64u;
    for (int k = 0; k < 200; ++k) {
      const auto id = static_cast<can::NodeId>(1u + rng() % kMaxAgents);
      const bool on = rng() % 64u < density;
      bits.set(id, on);
      set[id] = on;
    }
    std::vector<int> want;
    for (std::size_t id = 1; id <= kMaxAgents; ++id) {
      if (set[id]) want.push_back(static_cast<int>(id));
      ASSERT_EQ(bits.test(static_cast<can::NodeId>(id)), set[id]) << id;
    }
    std::vector<int> got;
    for (can::NodeId id = bits.first(); id != 0; id = bits.after(id)) got.push_back(id);
    ASSERT_EQ(got, want) << "run " << run;
  }
  AgentBits edge;
  EXPECT_EQ(edge.first(), 0);
  edge.set(static_cast<can::NodeId>(kMaxAgents), true);
  EXPECT_EQ(edge.first(), kMaxAgents);
  EXPECT_EQ(edge.after(static_cast<can::NodeId>(kMaxAgents)), 0);
  edge.set(static_cast<can::NodeId>(kMaxAgents + 1u), true);  // beyond: not stored
  EXPECT_FALSE(edge.test(static_cast<can::NodeId>(kMaxAgents + 1u)));
}

// The table's claimants are the IDs whose last AgentMotion claimed the lead.
TEST(NeighbourTable, ClaimantsFollowTheLastAgentMotionsRole) {
  NeighbourTable t;
  can::AgentMotion lead{};
  lead.role = can::Role::Leader;
  can::AgentMotion follow{};
  t.on_motion(7, lead, 1);
  t.on_motion(3, lead, 1);
  t.on_motion(9, follow, 1);
  for (can::NodeId id = 1; id <= kMaxAgents; ++id) {
    EXPECT_EQ(t.claimants().test(id), t.claims_lead(id)) << int(id);
  }
  EXPECT_EQ(t.claimants().first(), 3);
  t.on_motion(3, follow, 2);
  EXPECT_EQ(t.claimants().first(), 7);
  EXPECT_EQ(t.claimants().after(7), 0);
}
