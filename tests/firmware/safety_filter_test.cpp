// The separation layer and a neighbour's age (firmware/safety_filter.cpp, issue 11): the
// older the state, the further it predicts the neighbour along its last velocity and the
// wider the margin (its possible acceleration since: a t^2 / 2 of position, a t of velocity),
// bounded by state_stale_after (older states are not used: the neighbour is then held at its
// last position, at rest).
#include "firmware/safety_filter.hpp"
#include "firmware/obstacle_detection.hpp"
#include "firmware/safe_velocity.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

using namespace swarm;
using namespace swarm::fw;

namespace {

constexpr float kDt = 0.02f;

// Agent 1 at the origin flying `own` and wanting `want`; agent 2 `gap_m` ahead on +x moving
// at `their_vx` along x in `mode`, its pose and motion heard at tick 100, the filter asked at
// tick 100 + age_ticks. Returns the setpoint's velocity.
Point fly(Point own, Point want, float gap_m, float their_vx, can::Mode mode, hal::Tick age_ticks) {
  AgentConfig cfg;
  cfg.id = 1;
  cfg.agent_count = 2;
  cfg.algorithm = Algorithm::SenseAvoid;
  NeighbourTable table;
  can::AgentMotion motion;
  motion.vx_mps = their_vx;
  motion.mode = mode;
  table.on_pose(2, can::AgentPose{gap_m, 0.0f, 0.0f}, 100);
  table.on_motion(2, motion, 100);
  const NeighbourView view{table, 100 + age_ticks, cfg.state_stale_after_ticks, kDt};
  hal::LocalizationFix fix;
  fix.vx_mps = own.x;
  fix.vy_mps = own.y;
  fix.valid = true;
  hal::RangeScan scan;
  scan.max_range_m = 30.0f;
  for (float& r : scan.range_m) r = 30.0f;
  scan.valid = true;
  const Detection detection{};
  SafetyFilter f;
  const SafeCommand c =
      f.filter(VelocityRequest{want, 0.0f, false}, fix, scan, detection, view, 1, cfg);
  return {c.setpoint.vx_mps, c.setpoint.vy_mps};
}

// Flying +x at 4 m/s towards agent 2, which hovers (or moves) ahead.
float allowed_speed(float gap_m, float their_vx, hal::Tick age_ticks) {
  return fly({4.0f, 0.0f}, {4.0f, 0.0f}, gap_m, their_vx, can::Mode::Formation, age_ticks).x;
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
  return fly({own_vx, 0.0f}, {4.0f, 0.0f}, gap_m, 0.0f, can::Mode::Formation, 0).x;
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

// Behind a neighbour that moves away (firmware/safety_filter.cpp, the following-distance
// rule): its velocity buys only its braking distance. Agent 2 `gap_m` ahead in formation,
// moving away at `their_vx`; we fly +x at `own_vx` and want 4 m/s. `mode` Standby makes it a
// neighbour that does not react.
namespace {

float commanded_behind(float gap_m, float their_vx, float own_vx, can::Mode mode) {
  return fly({own_vx, 0.0f}, {4.0f, 0.0f}, gap_m, their_vx, mode, 0).x;
}

// The oracle: both fly on for one tick (our command takes effect from the next one), then
// the neighbour brakes at the vehicle's full acceleration to a stop while we brake at the
// half we plan with, integrated in small steps. Returns the smallest gap.
float smallest_gap_if_it_stops(float gap_m, float their_v, float our_v) {
  const AgentConfig cfg;
  const double dt = 1.0e-4;
  double gap = gap_m, theirs = their_v, ours = our_v, smallest = gap;
  for (double t = 0.0; t < 30.0 && (ours > 0.0 || theirs > 0.0); t += dt) {
    if (t >= kDt) {
      theirs = std::max(0.0, theirs - cfg.max_accel_mps2 * dt);
      ours = std::max(0.0, ours - 0.5 * cfg.max_accel_mps2 * dt);
    }
    gap += (theirs - ours) * dt;
    smallest = std::min(smallest, gap);
  }
  return static_cast<float>(smallest);
}

}  // namespace

TEST(SafetyFilterFollowing, ANeighbourMovingAwayBuysOnlyItsBrakingDistance) {
  // 7 m behind one moving away at 2 m/s, flying 4 m/s: on e310276 its velocity was credited
  // whole (2 m/s plus the allowed closing) and we kept 4 m/s; had it stopped at a wall we
  // would have come to 0.7 m of it (the fault campaign's scenes 586, 703, 577 ...).
  const AgentConfig cfg;
  const float v = commanded_behind(7.0f, 2.0f, 4.0f, can::Mode::Formation);
  EXPECT_LT(v, 3.0f) << v;
  EXPECT_LT(smallest_gap_if_it_stops(7.0f, 2.0f, 4.0f), cfg.separation_m);  // the oracle sees it
  // Flying what it commands, we stop short of the separation plus the margin.
  EXPECT_GE(smallest_gap_if_it_stops(7.0f, 2.0f, v), cfg.separation_m + 1.0f - 0.05f) << v;
  // Over a range of gaps and speeds, the command keeps the separation should it stop.
  for (float gap = 5.0f; gap <= 20.0f; gap += 1.5f) {
    for (float theirs = 0.5f; theirs <= 4.0f; theirs += 0.5f) {
      const float c = commanded_behind(gap, theirs, 4.0f, can::Mode::Formation);
      EXPECT_GE(smallest_gap_if_it_stops(gap, theirs, c), cfg.separation_m)
          << "gap " << gap << " theirs " << theirs << " commanded " << c;
    }
  }
  // Far behind, it costs nothing: 25 m back we still fly the 4 m/s we want.
  EXPECT_NEAR(commanded_behind(25.0f, 2.0f, 4.0f, can::Mode::Formation), 4.0f, 1e-3f);
}

TEST(SafetyFilterFollowing, OneThatDoesNotReactIsKeptAtTheMargin) {
  // 3.5 m from a neighbour hovering in standby (or a crashed one held where it stopped),
  // at rest: inside the 1 m margin we move back out to it (e310276 held still, anywhere
  // between 3 and 4 m: scene 569's 3.17 m held was 2.61 m real). Two that both run the
  // layer may still hold there.
  const AgentConfig cfg;
  const float back = commanded_behind(3.5f, 0.0f, 0.0f, can::Mode::Standby);
  EXPECT_LT(back, -0.5f * cfg.separation_gain_per_s * 0.5f) << back;
  EXPECT_GT(commanded_behind(3.5f, 0.0f, 0.0f, can::Mode::Formation), -0.1f);
}

// Braking first (firmware/safety_filter.cpp): when the velocity flown breaks a neighbour's
// constraint, the command's change across the neighbour's direction leaves the braking
// towards it at least the half acceleration it was planned with. Agent 2 at rest 5 m ahead
// (+x); we fly `own` and want `want`, sideways.
namespace {

Point command_with(Point own, Point want) {
  return fly(own, want, 5.0f, 0.0f, can::Mode::Formation, 0);
}

// One step of the vehicle (the simulator's plant, sim_host World::integrate): the velocity
// moves towards the setpoint by at most a dt.
Point plant_step(Point v, Point setpoint, float accel) {
  const float dx = setpoint.x - v.x, dy = setpoint.y - v.y;
  const float len = std::sqrt(dx * dx + dy * dy);
  const float k = len > accel * kDt ? accel * kDt / len : 1.0f;
  return {v.x + k * dx, v.y + k * dy};
}

}  // namespace

TEST(SafetyFilterBraking, ASidewaysCommandStillBrakesTowardsTheNeighbour) {
  // 2 m/s towards it at 5 m (1 m of room: about 1.2 m/s allowed), asked to go 4 m/s sideways.
  // On e310276 the command was the sideways velocity itself; the vehicle's change went mostly
  // sideways and the braking towards it was 0.67 m/s^2 where 0.75 was planned (scene 791:
  // commanded 0.6 to 0.9 m/s slower towards agent 4 for 1.4 s, flown 0.05 m/s slower).
  const AgentConfig cfg;
  for (const Point own : {Point{2.0f, 0.0f}, Point{2.0f, -1.0f}, Point{1.6f, 1.0f}}) {
    const Point want{0.0f, 4.0f};
    const Point sp = command_with(own, want);
    const Point next = plant_step(own, sp, cfg.max_accel_mps2);
    const float braked = (own.x - next.x) / kDt;  // towards +x, m/s^2
    EXPECT_GE(braked, 0.5f * cfg.max_accel_mps2 * 0.999f)
        << "own " << own.x << "," << own.y << " setpoint " << sp.x << "," << sp.y;
    EXPECT_GT(sp.y, own.y) << "it still turns towards the way it wants";
  }
  // Within the constraint, nothing changes: the sideways command is flown as asked.
  const Point free = command_with(Point{0.5f, 0.0f}, Point{0.0f, 4.0f});
  EXPECT_NEAR(free.y, 4.0f, 1e-3f);
}

// --- open air: the obstacle constraints skipped when the detection found no return ---------

namespace {

struct Filtered {
  Detection detection;
  SafeCommand with_detection;  // as the controller calls it
  SafeCommand sweeping;        // with a detection that never lets it skip
};

Filtered filter_both(const hal::RangeScan& scan, const DetectionParams& p, Point own, Point want,
                     Algorithm algorithm) {
  AgentConfig cfg;
  cfg.id = 1;
  cfg.agent_count = 2;
  cfg.algorithm = algorithm;
  NeighbourTable table;
  const NeighbourView view{table, 100, cfg.state_stale_after_ticks, kDt};
  hal::LocalizationFix fix;
  fix.vx_mps = own.x;
  fix.vy_mps = own.y;
  fix.valid = true;
  Filtered out;
  out.detection = detect_obstacles(scan, p);
  const Detection& detection = out.detection;
  // The oracle: the same detection without the open-air mark, so the filter sweeps.
  Detection unknown = detection;
  unknown.open_air = false;
  const VelocityRequest request{want, 0.0f, false};
  hal::RangeScan a = scan, b = scan;
  SafetyFilter fa, fb;
  out.with_detection = fa.filter(request, fix, a, detection, view, 1, cfg);
  out.sweeping = fb.filter(request, fix, b, unknown, view, 1, cfg);
  return out;
}

}  // namespace

// Random scans, open air or with a few returns (a wall ahead, returns beyond a shorter
// detection range, a rounding either side of the no-return limit, NaN), under several
// detection ranges: skipping add_obstacle_constraints() gives what calling it gives, bit for
// bit. The oracle is the filter that cannot skip. With the open-air mark set on a count of 0
// alone (the detection range ignored) 255 of these checks fail.
TEST(SafetyFilterOpenAir, SkippingTheObstacleConstraintsChangesNothing) {
  std::uint32_t state = 12345u;
  const auto uniform = [&state] {
    state = state * 1664525u + 1013904223u;
    return static_cast<float>(state >> 8) / 16777216.0f;
  };
  const float max_range = 22.0f;
  const float limit = max_range * 0.999f;
  int open_air = 0, must_sweep = 0;
  for (int trial = 0; trial < 600; ++trial) {
    hal::RangeScan scan;
    scan.max_range_m = max_range;
    scan.valid = true;
    for (float& r : scan.range_m) r = max_range;
    const int kind = trial % 6;
    const float speed = 3.0f * uniform();
    const float a = 6.2832f * uniform() - 3.1416f;
    // Returns on a few beams 40 to 70 degrees off the way it wants to fly (heading 0: beam 180
    // is straight ahead), most of them near.
    const int returns = kind == 0 ? 0 : 1 + static_cast<int>(uniform() * 8);
    const auto ahead = static_cast<long>(std::lround((a + 0.5f) * 57.2958f)) + 180;
    for (int k = 0; k < returns; ++k) {
      const long side = 40 + static_cast<long>(uniform() * 30.0f);
      const long offset = k % 2 == 0 ? side : -side;
      const auto beam = static_cast<std::size_t>(((ahead + offset) % 360 + 360) % 360);
      float r = 2.3f + uniform() * (k % 3 == 0 ? 19.0f : 1.2f);
      if (kind == 1) r = std::nextafter(limit, 0.0f);  // just a return
      if (kind == 2) r = limit;                        // just not one
      if (kind == 3 && k == 0) r = std::nanf("");
      scan.range_m[beam] = r;
    }
    if (kind == 4) {  // a wall across the way, 2.4 to 2.6 m ahead
      for (long b = -35; b <= 35; ++b) {
        scan.range_m[static_cast<std::size_t>(((ahead + b) % 360 + 360) % 360)] =
            2.4f + 0.2f * uniform();
      }
    }
    const float ranges[] = {0.0f, max_range, 0.5f * max_range, 0.1f * max_range, 40.0f};
    const DetectionParams p{ranges[trial % 5], 3.0f, 6.0f};
    const Point own{speed * std::cos(a), speed * std::sin(a)};
    const Point want{3.0f * std::cos(a + 0.5f), 3.0f * std::sin(a + 0.5f)};
    const Algorithm algorithm = trial % 2 == 0 ? Algorithm::Dfrpsr : Algorithm::SenseAvoid;
    const Filtered f = filter_both(scan, p, own, want, algorithm);
    const auto bits = [](float x) { return std::bit_cast<std::uint32_t>(x); };
    EXPECT_EQ(bits(f.with_detection.setpoint.vx_mps), bits(f.sweeping.setpoint.vx_mps)) << trial;
    EXPECT_EQ(bits(f.with_detection.setpoint.vy_mps), bits(f.sweeping.setpoint.vy_mps)) << trial;
    EXPECT_EQ(bits(f.with_detection.setpoint.heading_rad), bits(f.sweeping.setpoint.heading_rad))
        << trial;
    EXPECT_EQ(f.with_detection.avoiding, f.sweeping.avoiding) << trial;
    EXPECT_EQ(f.with_detection.infeasible, f.sweeping.infeasible) << trial;
    // Both sides of the skip are reached: open air, and no return detected within a shorter
    // detection range while the scan has returns (the constraints must then be added).
    bool any_return = false;
    for (const float r : scan.range_m) any_return = any_return || r < limit;
    if (f.detection.count == 0) ++(any_return ? must_sweep : open_air);
    if (f.detection.open_air) {
      EXPECT_FALSE(any_return) << trial;
    }
  }
  EXPECT_GT(open_air, 100);
  EXPECT_GT(must_sweep, 50);
}
