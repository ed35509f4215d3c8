#include "firmware/avoidance.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "firmware/capacities.hpp"

namespace {

using swarm::fw::add_obstacle_constraints;
using swarm::fw::avoid_obstacles;
using swarm::fw::AvoidParams;
using swarm::fw::AvoidResult;
using swarm::fw::AvoidState;
using swarm::fw::closing_speed_limit;
using swarm::fw::kMaxAgents;
using swarm::fw::Point;
using swarm::fw::VelocityConstraints;
using swarm::hal::kBeamStepDeg;
using swarm::hal::kFirstBeamDeg;
using swarm::hal::kRangeBeams;
using swarm::hal::RangeScan;

constexpr float kMaxRange = 30.0f;

RangeScan empty_scan() {
  RangeScan s;
  s.valid = true;
  s.max_range_m = kMaxRange;
  s.range_m.fill(kMaxRange);
  return s;
}

// Beams within `half_deg` of bearing `deg` (body frame) see a return at `range`.
void hit(RangeScan& s, float deg, float half_deg, float range) {
  for (std::size_t i = 0; i < kRangeBeams; ++i) {
    const float b = kFirstBeamDeg + static_cast<float>(i) * kBeamStepDeg;
    if (std::abs(b - deg) <= half_deg) s.range_m[i] = range;
  }
}

float bearing_deg(Point v) {
  return std::atan2(v.y, v.x) * 57.2957795f;
}

TEST(Avoidance, FreeCorridorKeepsTheDesiredVelocity) {
  AvoidState st;
  const AvoidResult r = avoid_obstacles(empty_scan(), 0.0f, {3.0f, 0.0f}, AvoidParams{}, st);
  EXPECT_FALSE(r.active);
  EXPECT_FALSE(r.blocked);
  EXPECT_EQ(r.velocity.x, 3.0f);
  EXPECT_EQ(r.velocity.y, 0.0f);
  EXPECT_EQ(st.side, 0);
}

TEST(Avoidance, InvalidScanChangesNothing) {
  RangeScan s = empty_scan();
  hit(s, 0.0f, 10.0f, 3.0f);
  s.valid = false;
  AvoidState st;
  const AvoidResult r = avoid_obstacles(s, 0.0f, {3.0f, 0.0f}, AvoidParams{}, st);
  EXPECT_FALSE(r.active);
  EXPECT_EQ(r.velocity.x, 3.0f);
}

TEST(Avoidance, WallAheadTurnsToTheNearerFreeSideAndKeepsIt) {
  RangeScan s = empty_scan();
  hit(s, 0.0f, 20.0f, 5.0f);  // a wall ahead, wider to neither side
  AvoidState st;
  const AvoidResult r = avoid_obstacles(s, 0.0f, {3.0f, 0.0f}, AvoidParams{}, st);
  EXPECT_TRUE(r.active);
  EXPECT_FALSE(r.blocked);
  EXPECT_EQ(st.side, 1);  // left first on a tie
  EXPECT_GT(bearing_deg(r.velocity), 20.0f);
  EXPECT_NEAR(std::hypot(r.velocity.x, r.velocity.y), 3.0f, 1e-4f);  // no push: far enough

  // The same wall reaching further left: the latched side still wins while it is open.
  hit(s, 30.0f, 15.0f, 5.0f);
  const AvoidResult r2 = avoid_obstacles(s, 0.0f, {3.0f, 0.0f}, AvoidParams{}, st);
  EXPECT_EQ(st.side, 1);
  EXPECT_GT(bearing_deg(r2.velocity), 45.0f);
}

// A face square to the way, 5 m ahead, ending 70 degrees to the right (13.7 m off the way) and
// reaching beyond the sensor's range to the left: both sides open at the same deviation, and
// the manoeuvre starts towards the end in view (tools/safety_sweep.py --gap -18: "left first"
// flew 70 m along the block, away from the gap beside its right end).
TEST(Avoidance, TieGoesTowardsTheObstaclesNearerVisibleEnd) {
  RangeScan s = empty_scan();
  for (std::size_t i = 0; i < kRangeBeams; ++i) {
    const float b = kFirstBeamDeg + static_cast<float>(i) * kBeamStepDeg;
    const float r = 5.0f / std::cos(b * 0.0174532925f);
    if (b >= -70.0f && b < 90.0f && r < kMaxRange) s.range_m[i] = r;
  }
  AvoidState st;
  const AvoidResult r = avoid_obstacles(s, 0.0f, {3.0f, 0.0f}, AvoidParams{}, st);
  EXPECT_TRUE(r.active);
  EXPECT_FALSE(r.blocked);
  EXPECT_EQ(st.side, -1);
  EXPECT_LT(bearing_deg(r.velocity), -20.0f);
  // Mirrored, the other way.
  RangeScan m = empty_scan();
  for (std::size_t i = 0; i < kRangeBeams; ++i)
    m.range_m[i] = s.range_m[(kRangeBeams - i) % kRangeBeams];
  AvoidState st2;
  const AvoidResult r2 = avoid_obstacles(m, 0.0f, {3.0f, 0.0f}, AvoidParams{}, st2);
  EXPECT_EQ(st2.side, 1);
  EXPECT_GT(bearing_deg(r2.velocity), 20.0f);
}

TEST(Avoidance, NeighbourInTheWayIsAvoidedLikeAReturn) {
  AvoidState st;
  const Point other{4.0f, 0.0f};
  const AvoidResult r =
      avoid_obstacles(empty_scan(), 0.0f, {3.0f, 0.0f}, AvoidParams{}, st, &other, 1);
  EXPECT_TRUE(r.active);
  EXPECT_GT(std::abs(bearing_deg(r.velocity)), 10.0f);
}

// The leader going round a long face on its right (side -1, campaign scene 475 at 68 s): the face
// 2.3 m ahead, square to the way, and two followers flying to their slots just ahead of it
// along the face. Nothing but the followers closes the right side: the leader keeps going
// right (the separation layer slows it to them). Before, it turned back along the face, and it
// swept the face to and fro for minutes. A vehicle that does not make way (held: not among the
// first n_yielding) still closes the side, as the obstacles do.
TEST(Avoidance, FollowersAlongTheFaceDoNotTurnTheLeaderBack) {
  RangeScan s = empty_scan();
  for (std::size_t i = 0; i < kRangeBeams; ++i) {
    const float b = kFirstBeamDeg + static_cast<float>(i) * kBeamStepDeg;
    const float r = 2.3f / std::cos(b * 0.0174532925f);
    if (std::abs(b) < 90.0f && r < kMaxRange) s.range_m[i] = r;
  }
  const Point followers[2] = {{-1.0f, -4.5f}, {-4.0f, -2.5f}};
  const Point desired{1.6f, 0.0f};
  AvoidParams leader;
  leader.may_turn_back = true;
  leader.keep_side_past_agents = true;
  AvoidState st;
  st.side = -1;
  const AvoidResult r = avoid_obstacles(s, 0.0f, desired, leader, st, followers, 2, {}, 2);
  EXPECT_TRUE(r.active);
  EXPECT_FALSE(r.blocked);
  EXPECT_EQ(st.side, -1);
  EXPECT_LT(r.velocity.y, -1.0f) << "on along the face, the way it started";
  EXPECT_LT(r.velocity.x, 0.5f) << "not into the face";

  // What it did before the rule (and what a follower still does): the right side is closed,
  // the left is taken, back along the face.
  AvoidState old_rule;
  old_rule.side = -1;
  AvoidParams follower;
  const AvoidResult back = avoid_obstacles(s, 0.0f, desired, follower, old_rule, followers, 2);
  EXPECT_EQ(old_rule.side, 1);
  EXPECT_GT(back.velocity.y, 1.0f);

  // Vehicles that do not make way close the side like an obstacle.
  AvoidState held;
  held.side = -1;
  const AvoidResult round = avoid_obstacles(s, 0.0f, desired, leader, held, followers, 2, {}, 0);
  EXPECT_EQ(held.side, 1);
  EXPECT_GT(round.velocity.y, 1.0f);

  // Only the side already being gone round is kept: a fresh manoeuvre still starts on the side
  // that is free, followers or not.
  AvoidState fresh;
  const AvoidResult start = avoid_obstacles(s, 0.0f, desired, leader, fresh, followers, 2, {}, 2);
  EXPECT_EQ(fresh.side, 1);
  EXPECT_GT(start.velocity.y, 1.0f);
}

TEST(Avoidance, CloseReturnPushesAway) {
  RangeScan s = empty_scan();
  hit(s, 90.0f, 0.0f, 1.0f);  // one return 1 m to the left
  AvoidState st;
  const AvoidResult r = avoid_obstacles(s, 0.0f, {0.0f, 0.0f}, AvoidParams{}, st);
  EXPECT_TRUE(r.active);
  EXPECT_LT(r.velocity.y, 0.0f);  // pushed right
}

TEST(Avoidance, SurroundedAgentHoversBlocked) {
  RangeScan s = empty_scan();
  hit(s, 0.0f, 180.0f, 4.0f);
  AvoidState st;
  const AvoidResult r = avoid_obstacles(s, 0.0f, {3.0f, 0.0f}, AvoidParams{}, st);
  EXPECT_TRUE(r.blocked);
  EXPECT_TRUE(std::isfinite(r.velocity.x) && std::isfinite(r.velocity.y));
}

// Every beam returns and every possible neighbour is reported: the returns buffer holds them
// all (this overflowed once, in a 64-agent queue through a gap; ASan checks it here).
TEST(Avoidance, FullScanPlusEveryNeighbourFits) {
  RangeScan s = empty_scan();
  hit(s, 0.0f, 180.0f, 10.0f);
  std::vector<Point> others(kMaxAgents + 5);  // more than the capacity: the rest are ignored
  for (std::size_t i = 0; i < others.size(); ++i) {
    others[i] = {8.0f * std::cos(0.1f * static_cast<float>(i)),
                 8.0f * std::sin(0.1f * static_cast<float>(i))};
  }
  AvoidState st;
  const AvoidResult r =
      avoid_obstacles(s, 0.0f, {3.0f, 0.0f}, AvoidParams{}, st, others.data(), others.size());
  EXPECT_TRUE(r.blocked);
  EXPECT_TRUE(std::isfinite(r.velocity.x) && std::isfinite(r.velocity.y));
}

// The obstacles' constraints of the safety layer: towards a return, no faster than the agent
// can still stop (reacting after one tick, braking with `brake`) `stop` metres short of it;
// away from it and along it, unchanged. Checked beam by beam against the exact limit.
constexpr float kStop = 2.0f, kBrake = 0.75f, kReaction = 0.02f, kVmax = 3.0f;

Point constrained(const RangeScan& s, float heading, Point v) {
  VelocityConstraints c;
  add_obstacle_constraints(s, heading, kStop, kBrake, kReaction, kVmax, c);
  return c.solve(v, kVmax).velocity;
}

// Worst excess over the exact per-beam limit, and the largest limit-to-closing gap of the
// tightest beam (how conservative the sector is).
float worst_excess(const RangeScan& s, float heading, Point v) {
  float worst = -1e9f;
  for (std::size_t i = 0; i < kRangeBeams; ++i) {
    if (s.range_m[i] >= s.max_range_m) continue;
    const float b = heading + (kFirstBeamDeg + static_cast<float>(i) * kBeamStepDeg) / 57.2957795f;
    const float closing = v.x * std::cos(b) + v.y * std::sin(b);
    worst = std::max(worst, closing - closing_speed_limit(s.range_m[i] - kStop, kBrake, kReaction));
  }
  return worst;
}

TEST(Avoidance, ObstacleClosingIsLimitedToWhatTheAgentCanStopFrom) {
  RangeScan s = empty_scan();
  hit(s, 0.0f, 0.0f, 4.0f);  // one return 4 m ahead
  const float limit = closing_speed_limit(2.0f, kBrake, kReaction);
  // Flying at it at 3 m/s: the beam's limit (it is a constraint direction itself).
  Point v = constrained(s, 0.0f, {3.0f, 0.0f});
  EXPECT_NEAR(v.x, limit, 1e-4f);
  EXPECT_NEAR(v.y, 0.0f, 1e-5f);
  EXPECT_LE(worst_excess(s, 0.0f, v), 1e-4f);
  // Sideways and away: untouched.
  v = constrained(s, 0.0f, {0.0f, 3.0f});
  EXPECT_NEAR(v.x, 0.0f, 1e-6f);
  EXPECT_EQ(v.y, 3.0f);
  v = constrained(s, 0.0f, {-2.0f, 1.0f});
  EXPECT_EQ(v.x, -2.0f);
  EXPECT_EQ(v.y, 1.0f);
  // Inside the stop distance: no closing at all, the sideways part stays.
  RangeScan near = empty_scan();
  hit(near, 0.0f, 0.0f, 1.5f);
  v = constrained(near, 0.0f, {2.0f, 1.0f});
  EXPECT_LE(v.x, 1e-5f);
  EXPECT_NEAR(v.y, 1.0f, 1e-4f);
  // The scan is in the body frame: heading 90 deg puts beam 0 deg on the world's +y.
  v = constrained(s, 1.5707963f, {0.0f, 3.0f});
  EXPECT_NEAR(v.y, limit, 1e-3f);
  // A return between two constraint directions: its own limit holds, within 0.1 % of it.
  RangeScan odd = empty_scan();
  hit(odd, 2.0f, 0.0f, 4.0f);
  const float c2 = std::cos(2.0f / 57.2957795f), s2 = std::sin(2.0f / 57.2957795f);
  v = constrained(odd, 0.0f, {3.0f * c2, 3.0f * s2});
  EXPECT_LE(v.x * c2 + v.y * s2, limit + 1e-4f);
  EXPECT_GE(v.x * c2 + v.y * s2, 0.999f * limit - 1e-4f);
  // Far returns bind nothing and add no constraint; an invalid scan adds none either.
  RangeScan far = empty_scan();
  hit(far, 0.0f, 30.0f, 12.0f);
  VelocityConstraints c;
  add_obstacle_constraints(far, 0.0f, kStop, kBrake, kReaction, kVmax, c);
  EXPECT_EQ(c.hard_count(), 0u);
  far.valid = false;
  hit(far, 0.0f, 30.0f, 3.0f);
  add_obstacle_constraints(far, 0.0f, kStop, kBrake, kReaction, kVmax, c);
  EXPECT_EQ(c.hard_count(), 0u);
}

// A whole wall ahead, and a corridor of two walls, at every heading and many velocities: no
// beam's exact limit is exceeded (removing the part towards an oblique return must not add
// closing towards another), and the agent still moves along.
TEST(Avoidance, NoBeamOfAWallOrCorridorIsExceeded) {
  RangeScan wall = empty_scan();
  RangeScan corridor = empty_scan();
  for (std::size_t i = 0; i < kRangeBeams; ++i) {
    const float b = (kFirstBeamDeg + static_cast<float>(i) * kBeamStepDeg) / 57.2957795f;
    if (std::cos(b) > 0.3f) wall.range_m[i] = 5.0f / std::cos(b);
    // Walls 1.6 m to the right and 6.4 m to the left (an agent near one side of an 8 m gap).
    if (std::sin(b) < -0.05f) corridor.range_m[i] = std::min(kMaxRange, -1.6f / std::sin(b));
    if (std::sin(b) > 0.05f) corridor.range_m[i] = std::min(kMaxRange, 6.4f / std::sin(b));
  }
  Point v = constrained(wall, 0.0f, {3.0f, -1.0f});
  EXPECT_LE(v.x, closing_speed_limit(3.0f, kBrake, kReaction) + 1e-3f);  // nearest, 5 m ahead
  EXPECT_GT(v.x, 0.5f);  // still closing, just slower
  for (int k = 0; k < 72; ++k) {
    const float heading = static_cast<float>(k) * 5.0f / 57.2957795f;
    for (int m = 0; m < 16; ++m) {
      const float a = static_cast<float>(m) * 22.5f / 57.2957795f;
      const Point want{3.0f * std::cos(a), 3.0f * std::sin(a)};
      // The walls are fixed in the body frame here: rotate the wanted velocity with it.
      const Point w{want.x * std::cos(heading) - want.y * std::sin(heading),
                    want.x * std::sin(heading) + want.y * std::cos(heading)};
      EXPECT_LE(worst_excess(wall, heading, constrained(wall, heading, w)), 2e-4f) << k << " " << m;
      EXPECT_LE(worst_excess(corridor, heading, constrained(corridor, heading, w)), 2e-4f)
          << k << " " << m;
    }
  }
  // Along the corridor (body +x) the agent keeps flying, slower: the wall's returns ahead and
  // to the right are points it closes in on (it could not stop short of those 40 deg off at
  // full speed).
  v = constrained(corridor, 0.0f, {3.0f, 0.0f});
  EXPECT_GT(v.x, 1.5f);
}

}  // namespace
