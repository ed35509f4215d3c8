#include "firmware/avoidance.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "firmware/capacities.hpp"

namespace {

using swarm::fw::avoid_obstacles;
using swarm::fw::AvoidParams;
using swarm::fw::AvoidResult;
using swarm::fw::AvoidState;
using swarm::fw::kMaxAgents;
using swarm::fw::limit_obstacle_closing;
using swarm::fw::Point;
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

TEST(Avoidance, NeighbourInTheWayIsAvoidedLikeAReturn) {
  AvoidState st;
  const Point other{4.0f, 0.0f};
  const AvoidResult r =
      avoid_obstacles(empty_scan(), 0.0f, {3.0f, 0.0f}, AvoidParams{}, st, &other, 1);
  EXPECT_TRUE(r.active);
  EXPECT_GT(std::abs(bearing_deg(r.velocity)), 10.0f);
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

// The last layer of every velocity: towards a return, no faster than the agent can still stop
// (braking with `brake`) `stop` metres short of it; away from it and along it, unchanged.
TEST(Avoidance, ObstacleClosingIsLimitedToWhatTheAgentCanStopFrom) {
  constexpr float kStop = 2.0f, kBrake = 0.75f;
  RangeScan s = empty_scan();
  hit(s, 0.0f, 0.0f, 4.0f);  // one return 4 m ahead
  // Flying at it at 3 m/s: at most sqrt(2 * 0.75 * (4 - 2)) = 1.73 m/s towards it.
  Point v = limit_obstacle_closing(s, 0.0f, {3.0f, 0.0f}, kStop, kBrake);
  EXPECT_NEAR(v.x, std::sqrt(2.0f * kBrake * 2.0f), 1e-4f);
  EXPECT_NEAR(v.y, 0.0f, 1e-5f);
  // Sideways and away: untouched.
  v = limit_obstacle_closing(s, 0.0f, {0.0f, 3.0f}, kStop, kBrake);
  EXPECT_NEAR(v.x, 0.0f, 1e-6f);
  EXPECT_EQ(v.y, 3.0f);
  v = limit_obstacle_closing(s, 0.0f, {-3.0f, 1.0f}, kStop, kBrake);
  EXPECT_EQ(v.x, -3.0f);
  EXPECT_EQ(v.y, 1.0f);
  // Inside the stop distance: no closing at all, the sideways part stays.
  RangeScan near = empty_scan();
  hit(near, 0.0f, 0.0f, 1.5f);
  v = limit_obstacle_closing(near, 0.0f, {2.0f, 1.0f}, kStop, kBrake);
  EXPECT_LE(v.x, 1e-5f);
  EXPECT_NEAR(v.y, 1.0f, 1e-4f);
  // The scan is in the body frame: heading 90 deg puts beam 0 deg on the world's +y.
  v = limit_obstacle_closing(s, 1.5707963f, {0.0f, 3.0f}, kStop, kBrake);
  EXPECT_NEAR(v.y, std::sqrt(2.0f * kBrake * 2.0f), 1e-3f);
  // A whole wall ahead (many returns) still leaves no more than the allowed closing speed
  // towards any of them; an invalid scan changes nothing.
  RangeScan wall = empty_scan();
  for (std::size_t i = 0; i < kRangeBeams; ++i) {
    const float b = (kFirstBeamDeg + static_cast<float>(i) * kBeamStepDeg) / 57.2957795f;
    if (std::cos(b) > 0.3f) wall.range_m[i] = 5.0f / std::cos(b);
  }
  v = limit_obstacle_closing(wall, 0.0f, {3.0f, -1.0f}, kStop, kBrake);
  EXPECT_LE(v.x, std::sqrt(2.0f * kBrake * 3.0f) + 1e-3f);  // the nearest return, 5 m ahead
  EXPECT_GT(v.x, 0.5f);                                     // still closing, just slower
  for (std::size_t i = 0; i < kRangeBeams; ++i) {
    if (wall.range_m[i] >= kMaxRange) continue;
    const float b = (kFirstBeamDeg + static_cast<float>(i) * kBeamStepDeg) / 57.2957795f;
    const float closing = v.x * std::cos(b) + v.y * std::sin(b);
    EXPECT_LE(closing, std::sqrt(2.0f * kBrake * (wall.range_m[i] - kStop)) + 0.02f) << i;
  }
  RangeScan off = wall;
  off.valid = false;
  v = limit_obstacle_closing(off, 0.0f, {2.0f, -2.0f}, kStop, kBrake);
  EXPECT_EQ(v.x, 2.0f);
}

}  // namespace
