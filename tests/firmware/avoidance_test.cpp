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

}  // namespace
