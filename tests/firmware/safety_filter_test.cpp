// The separation layer and a neighbour's age (firmware/safety_filter.cpp, issue 11): the
// older the state, the further it predicts the neighbour along its last velocity and the
// wider the margin (its possible acceleration since: a t^2 / 2 of position, a t of velocity),
// bounded by state_stale_after (older states are not used: the neighbour is then held at its
// last position, at rest).
#include "firmware/safety_filter.hpp"
#include "firmware/safe_velocity.hpp"

#include <gtest/gtest.h>

using namespace swarm;
using namespace swarm::fw;

namespace {

constexpr float kDt = 0.02f;

// Agent 1 at the origin flying +x at 4 m/s towards agent 2, which hovers (or moves) ahead;
// agent 2's pose and motion heard at tick 100, the filter asked at tick 100 + age_ticks.
float allowed_speed(float gap_m, float their_vx, hal::Tick age_ticks) {
  AgentConfig cfg;
  cfg.id = 1;
  cfg.agent_count = 2;
  cfg.algorithm = Algorithm::SenseAvoid;
  NeighbourTable table;
  can::AgentMotion motion;
  motion.vx_mps = their_vx;
  motion.mode = can::Mode::Formation;
  table.on_pose(2, can::AgentPose{gap_m, 0.0f, 0.0f}, 100);
  table.on_motion(2, motion, 100);
  const NeighbourView view{table, 100 + age_ticks, cfg.state_stale_after_ticks, kDt};
  hal::LocalizationFix fix;
  fix.vx_mps = 4.0f;
  fix.valid = true;
  hal::RangeScan scan;
  scan.max_range_m = 30.0f;
  for (float& r : scan.range_m) r = 30.0f;
  scan.valid = true;
  const Detection detection{};
  SafetyFilter f;
  const SafeCommand c =
      f.filter(VelocityRequest{Point{4.0f, 0.0f}, 0.0f, false}, fix, scan, detection, view, 1, cfg);
  return c.setpoint.vx_mps;
}

}  // namespace

TEST(SafetyFilterAge, AnOlderStateWidensTheMargin) {
  // 9 m ahead, at rest: a fresh state lets us close faster than one 0.4 s old.
  const float fresh = allowed_speed(9.0f, 0.0f, 0);
  const float old = allowed_speed(9.0f, 0.0f, 20);
  EXPECT_LT(old, fresh - 0.3f) << "fresh " << fresh << " old " << old;
  // Monotone in the age within state_stale_after.
  float last = fresh;
  for (hal::Tick age = 5; age <= 24; age += 5) {
    const float v = allowed_speed(9.0f, 0.0f, age);
    EXPECT_LE(v, last + 1e-4f) << "age " << age;
    last = v;
  }
}

TEST(SafetyFilterAge, TheNeighbourIsPredictedAlongItsLastVelocity) {
  // Moving away at 3 m/s: 0.4 s later it is predicted 1.2 m further, which outweighs the
  // wider margin at this range; heard at rest it would not be.
  const float away = allowed_speed(6.0f, 3.0f, 20);
  const float at_rest = allowed_speed(6.0f, 0.0f, 20);
  EXPECT_GT(away, at_rest + 0.5f) << "away " << away << " at rest " << at_rest;
}

TEST(SafetyFilterAge, TheMarginIsBoundedByTheStaleAge) {
  // Past state_stale_after the state is not used: the neighbour is held at its last position,
  // at rest, without an age margin; a state just younger than that gets the widest margin.
  const AgentConfig cfg;
  const float widest = allowed_speed(9.0f, 0.0f, cfg.state_stale_after_ticks - 1u);
  const float held = allowed_speed(9.0f, 0.0f, cfg.state_stale_after_ticks + 1u);
  EXPECT_GE(held, widest - 1e-4f) << "held " << held << " widest " << widest;
}

// The neighbours' share (firmware/safety_filter.cpp): a neighbour that runs the layer takes
// half of a correction, but only of the room left. Agent 2 at rest `gap_m` ahead in
// formation (so it runs the layer: reciprocal); we fly +x at `own_vx` and want 4 m/s.
namespace {

float commanded_speed(float gap_m, float own_vx) {
  AgentConfig cfg;
  cfg.id = 1;
  cfg.agent_count = 2;
  cfg.algorithm = Algorithm::SenseAvoid;
  NeighbourTable table;
  can::AgentMotion motion;
  motion.mode = can::Mode::Formation;
  table.on_pose(2, can::AgentPose{gap_m, 0.0f, 0.0f}, 100);
  table.on_motion(2, motion, 100);
  const NeighbourView view{table, 100, cfg.state_stale_after_ticks, kDt};
  hal::LocalizationFix fix;
  fix.vx_mps = own_vx;
  fix.valid = true;
  hal::RangeScan scan;
  scan.max_range_m = 30.0f;
  for (float& r : scan.range_m) r = 30.0f;
  scan.valid = true;
  const Detection detection{};
  SafetyFilter f;
  const SafeCommand c =
      f.filter(VelocityRequest{Point{4.0f, 0.0f}, 0.0f, false}, fix, scan, detection, view, 1, cfg);
  return c.setpoint.vx_mps;
}

float allowed_closing(float gap_m) {
  const AgentConfig cfg;
  return closing_speed_limit(gap_m - cfg.separation_m - 1.0f, 0.5f * cfg.max_accel_mps2, kDt);
}

}  // namespace

TEST(SafetyFilterShare, AnExcessOfClosingIsTakenWhole) {
  // 7 m ahead: 3 m of room, allowed about 2.4 m/s. Closing at 4 m/s, halving the excess
  // commanded 0.5 (4 + allowed), 3.2 m/s, and left the rest to a neighbour that may be
  // pinned against a wall (the fault campaign's scenes 30, 87, 132): now at most the allowed.
  const float allowed = allowed_closing(7.0f);
  ASSERT_GT(allowed, 1.0f);
  ASSERT_LT(allowed, 3.5f);
  EXPECT_LE(commanded_speed(7.0f, 4.0f), allowed + 1e-4f);
  // Inside the separation band (no room) the excess is taken whole too: no creeping.
  EXPECT_LE(commanded_speed(3.5f, 0.3f), 1e-4f);
}

TEST(SafetyFilterShare, RoomLeftIsStillShared) {
  // Closing slower than allowed: half of the room left is ours, as before (to the age
  // margin of a state heard this tick), well short of taking all of it.
  const float allowed = allowed_closing(9.0f);
  const float own = 1.0f;
  const float v = commanded_speed(9.0f, own);
  EXPECT_NEAR(v, 0.5f * (own + allowed), 0.05f);
  EXPECT_LT(v, allowed - 0.5f);
}
