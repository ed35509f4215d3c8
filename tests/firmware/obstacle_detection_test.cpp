#include "firmware/obstacle_detection.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "firmware/navigation.hpp"

using namespace swarm;
using namespace swarm::fw;

namespace {

constexpr float kRange = 40.0f;

hal::RangeScan empty_scan() {
  hal::RangeScan s;
  s.range_m.fill(kRange);
  s.max_range_m = kRange;
  s.valid = true;
  return s;
}

std::size_t beam_of(int bearing_deg) {
  return static_cast<std::size_t>(bearing_deg - static_cast<int>(hal::kFirstBeamDeg));
}

// Returns on every beam from `from` to `to` degrees (inclusive) at distance r.
void block(hal::RangeScan& s, int from, int to, float r) {
  for (int b = from; b <= to; ++b) s.range_m[beam_of(b) % hal::kRangeBeams] = r;
}

Detection detect(const hal::RangeScan& s, float safe = 6.0f) {
  return detect_obstacles(s, DetectionParams{0.0f, 3.0f, safe});
}

}  // namespace

TEST(ObstacleDetection, NothingInRange) {
  const Detection d = detect(empty_scan());
  EXPECT_FALSE(d.obs_flag);
  EXPECT_EQ(d.count, 0);
  hal::RangeScan invalid = empty_scan();
  invalid.valid = false;
  block(invalid, -5, 5, 10.0f);
  EXPECT_FALSE(detect(invalid).obs_flag);
}

TEST(ObstacleDetection, OneObstacleEdgesAndDistance) {
  hal::RangeScan s = empty_scan();
  block(s, 10, 30, 20.0f);
  s.range_m[beam_of(20)] = 18.0f;
  const Detection d = detect(s);
  ASSERT_TRUE(d.obs_flag);
  EXPECT_EQ(d.count, 1);
  EXPECT_EQ(d.ahead, 1);
  EXPECT_FALSE(d.has_gap);
  EXPECT_NEAR(d.obstacles[0].right_edge_rad, 10.0f * 0.0174533f, 1e-5);
  EXPECT_NEAR(d.obstacles[0].left_edge_rad, 30.0f * 0.0174533f, 1e-5);
  EXPECT_FLOAT_EQ(d.nearest_m, 18.0f);
  EXPECT_NEAR(d.obs_ang_rad, 20.0f * 0.0174533f, 1e-5);
  EXPECT_EQ(reshape_and_avoidance(d, 0.0f, 6.0f).reshape_case, can::ReshapeCase::SingleObstacle);
}

TEST(ObstacleDetection, TwoObstaclesGapStraightAhead) {
  hal::RangeScan s = empty_scan();
  block(s, -40, -10, 20.0f);
  block(s, 10, 40, 20.0f);
  const Detection d = detect(s);
  ASSERT_EQ(d.count, 2);
  EXPECT_EQ(d.ahead, 2);
  ASSERT_TRUE(d.has_gap);
  EXPECT_NEAR(d.gap.width_m, 2.0 * 20.0 * std::sin(10.0 * M_PI / 180.0), 1e-3);
  EXPECT_NEAR(d.gap.bearing_rad, 0.0f, 1e-5);
  EXPECT_NEAR(d.obs_ang_rad, 0.0f, 1e-5);
  const ReshapeDecision r = reshape_and_avoidance(d, 0.5f, 6.0f);
  EXPECT_EQ(r.reshape_case, can::ReshapeCase::Gap);
  EXPECT_EQ(r.merge, can::Merge::LeftIntoRight);  // aligned: the paper's hard-coded priority
  EXPECT_NEAR(r.heading_rad, 0.5f, 1e-5);
  // The same gap is too narrow for a larger Safe_dist: treated as one obstacle.
  EXPECT_EQ(reshape_and_avoidance(detect(s, 8.0f), 0.0f, 8.0f).reshape_case,
            can::ReshapeCase::NarrowGap);
}

TEST(ObstacleDetection, GapSidesGiveObsAngSignAndMergeDirection) {
  hal::RangeScan right = empty_scan();  // gap centred at -15 degrees
  block(right, -60, -25, 20.0f);
  block(right, -5, 30, 20.0f);
  const Detection dr = detect(right);
  ASSERT_TRUE(dr.has_gap);
  EXPECT_LT(dr.obs_ang_rad, 0.0f);
  EXPECT_EQ(reshape_and_avoidance(dr, 0.0f, 6.0f).merge, can::Merge::LeftIntoRight);

  hal::RangeScan left = empty_scan();  // mirrored: gap at +15 degrees
  block(left, 25, 60, 20.0f);
  block(left, -30, 5, 20.0f);
  const Detection dl = detect(left);
  ASSERT_TRUE(dl.has_gap);
  EXPECT_GT(dl.obs_ang_rad, 0.0f);
  EXPECT_EQ(reshape_and_avoidance(dl, 0.0f, 6.0f).merge, can::Merge::RightIntoLeft);
}

TEST(ObstacleDetection, DepthJumpSplitsOverlappingObstacles) {
  hal::RangeScan s = empty_scan();
  block(s, -20, 0, 10.0f);
  block(s, 1, 20, 30.0f);
  EXPECT_EQ(detect(s).count, 2);
}

TEST(ObstacleDetection, ObstacleBehindWrapsAroundAndIsNotAhead) {
  hal::RangeScan s = empty_scan();
  block(s, 170, 179, 15.0f);
  block(s, -180, -170, 15.0f);
  const Detection d = detect(s);
  ASSERT_EQ(d.count, 1);
  EXPECT_EQ(d.ahead, 0);
  EXPECT_FALSE(d.obs_flag);  // behind us: no threat, no reshaping
  EXPECT_EQ(reshape_and_avoidance(d, 0.0f, 6.0f).reshape_case, can::ReshapeCase::None);
}

TEST(ObstacleDetection, SurroundedIsOneObstacle) {
  hal::RangeScan s = empty_scan();
  s.range_m.fill(5.0f);
  const Detection d = detect(s);
  EXPECT_EQ(d.count, 1);
  EXPECT_FLOAT_EQ(d.nearest_m, 5.0f);
}

TEST(ObstacleDetection, MoreSegmentsThanCapacityAreCountedAsTruncated) {
  hal::RangeScan s = empty_scan();
  for (int i = 0; i < 12; ++i) block(s, -170 + 20 * i, -165 + 20 * i, 10.0f);
  const Detection d = detect(s);
  EXPECT_EQ(d.count, kMaxObstacles);
  EXPECT_TRUE(d.truncated);
}
