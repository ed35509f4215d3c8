// avoid_obstacles against its own form before issue 13's speed work (5419a80, copied below
// unchanged but for its names): the returns it skips, the points it no longer clears and the
// scan searched eight beams at a time must change no bit of the result or the state, on
// random scans, velocities, states and neighbours (NaN and negative ranges too).
#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cstdint>
#include <limits>
#include <random>

#include "firmware/avoidance.hpp"
#include "firmware/capacities.hpp"
#include "firmware/fmath.hpp"

namespace swarm::fw {
namespace {

// Every beam's return and every neighbour: room for both at once (a full scan inside a
// crowded passage has both).
struct ReferenceReturns {
  std::array<Point, hal::kRangeBeams + kMaxAgents> p{};  // world-frame offsets from the agent
  std::size_t n = 0;
};

// The first `n_obstacle` points are the scan's returns, looked at `obstacle_length` ahead; the
// rest (neighbours) `length` ahead.
bool reference_corridor_free(const ReferenceReturns& r, std::size_t n_obstacle, float dir_x,
                             float dir_y, float length, float obstacle_length, float half_width) {
  for (std::size_t i = 0; i < r.n; ++i) {
    const float along = r.p[i].x * dir_x + r.p[i].y * dir_y;
    const float reach = i < n_obstacle ? obstacle_length : length;
    if (along <= 0.0f || along > reach) continue;  // behind or beside us: the push handles it
    const float lateral = fm::abs(r.p[i].x * dir_y - r.p[i].y * dir_x);
    if (lateral < half_width) return false;
  }
  return true;
}

AvoidResult reference_avoid(const hal::RangeScan& scan, float heading_rad, Point desired,
                            const AvoidParams& p, AvoidState& state, const Point* others,
                            std::size_t n_others, Point here) {
  AvoidResult out;
  out.velocity = desired;
  if (!scan.valid) return out;
  const float hit_limit = scan.max_range_m * 0.999f;
  ReferenceReturns r;
  for (std::size_t i = 0; i < hal::kRangeBeams; ++i) {
    const float range = scan.range_m[i];
    if (!(range < hit_limit)) continue;
    const float b = heading_rad + (hal::kFirstBeamDeg + static_cast<float>(i) * hal::kBeamStepDeg) *
                                      fm::kRadPerDeg;
    r.p[r.n++] = {range * fm::cos(b), range * fm::sin(b)};
  }
  const std::size_t obstacle_points = r.n;
  for (std::size_t i = 0; i < n_others && i < kMaxAgents; ++i) r.p[r.n++] = others[i];
  if (r.n == 0) {
    state = AvoidState{};
    return out;
  }

  // Push away from returns inside the corridor half-width, whatever the direction of flight.
  Point push{0.0f, 0.0f};
  for (std::size_t i = 0; i < obstacle_points; ++i) {  // agents push through separation
    const float d = fm::hypot(r.p[i].x, r.p[i].y);
    if (d >= p.corridor_half_width_m || d <= 1.0e-3f) continue;
    const float k = p.push_gain_per_s * (p.corridor_half_width_m - d) / d;
    push.x -= r.p[i].x * k;
    push.y -= r.p[i].y * k;
  }

  const float speed = fm::hypot(desired.x, desired.y);
  if (speed < 1.0e-3f) {
    out.velocity = {desired.x + push.x, desired.y + push.y};
    out.active = push.x != 0.0f || push.y != 0.0f;
    return out;
  }
  const float length = fm::max(p.min_lookahead_m, speed * p.lookahead_s);
  // A dead end met: the scan's returns are looked at as far as the point where the way was
  // blocked (the dead end's far part stays in view while within range).
  float obstacle_length = length;
  if (state.dead_end) {
    const float to_end = fm::hypot(state.dead_end_at.x - here.x, state.dead_end_at.y - here.y);
    if (to_end > scan.max_range_m) {
      state.dead_end = false;
    } else {
      obstacle_length =
          fm::max(length, fm::min(to_end + p.corridor_half_width_m, scan.max_range_m));
    }
  }
  const float base = fm::atan2(desired.y, desired.x);
  if (reference_corridor_free(r, obstacle_points, desired.x / speed, desired.y / speed, length,
                              obstacle_length, p.corridor_half_width_m)) {
    state = AvoidState{};
    out.velocity = {desired.x + push.x, desired.y + push.y};
    out.active = push.x != 0.0f || push.y != 0.0f;
    return out;
  }
  out.active = true;
  const int steps = static_cast<int>(p.max_deviation_rad / p.step_rad);
  auto try_direction = [&](float sign, int k) {
    const float a = base + sign * static_cast<float>(k) * p.step_rad;
    const float dx = fm::cos(a), dy = fm::sin(a);
    if (!reference_corridor_free(r, obstacle_points, dx, dy, length, obstacle_length,
                                 p.corridor_half_width_m)) {
      return false;
    }
    state.side = static_cast<std::int8_t>(sign > 0.0f ? 1 : -1);
    out.velocity = {dx * speed + push.x, dy * speed + push.y};
    return true;
  };
  // No free direction within max_deviation: a dead end. The leader may go on searching to the
  // way back; the point where the desired way was blocked is then remembered (above).
  const int back_steps = static_cast<int>(fm::kPi / p.step_rad + 0.5f);
  auto turn_back = [&]() {
    if (!p.may_turn_back) return false;
    const float side = state.side != 0 ? static_cast<float>(state.side) : 1.0f;
    for (int k = steps + 1; k <= back_steps; ++k) {
      if (try_direction(side, k) || try_direction(-side, k)) {
        if (!state.dead_end) {
          state.dead_end = true;
          state.dead_end_at = {here.x + desired.x / speed * length,
                               here.y + desired.y / speed * length};
        }
        return true;
      }
    }
    return false;
  };
  if (state.side == 0) {
    // Starting a manoeuvre: the nearer free direction on either side; on a tie (a face square
    // to the way), the side on which the returns around the way end sooner (the obstacle's
    // nearer visible end: the shorter way round what is seen), left when that ties too.
    const float first = fm::wrap_pi(base - heading_rad) * fm::kDegPerRad - hal::kFirstBeamDeg;
    const int j0 = static_cast<int>(first / hal::kBeamStepDeg + 0.5f);
    const int n = static_cast<int>(hal::kRangeBeams);
    auto returns_towards = [&](int dir) {
      int k = 0;
      while (k < n / 2 &&
             scan.range_m[static_cast<std::size_t>(((j0 + dir * k) % n + n) % n)] < hit_limit) {
        ++k;
      }
      return k;
    };
    const float first_side = returns_towards(-1) < returns_towards(1) ? -1.0f : 1.0f;
    for (int k = 1; k <= steps; ++k) {
      if (try_direction(first_side, k) || try_direction(-first_side, k)) return out;
    }
    if (turn_back()) return out;
  } else {
    // Keep going round the way we started; the other way only if that side is closed.
    const float side = static_cast<float>(state.side);
    for (int k = 1; k <= steps; ++k) {
      if (try_direction(side, k)) return out;
    }
    for (int k = 1; k <= steps; ++k) {
      if (try_direction(-side, k)) return out;
    }
    if (turn_back()) return out;
  }
  out.blocked = true;
  out.velocity = push;
  return out;
}

std::uint32_t bits(float x) {
  return std::bit_cast<std::uint32_t>(x);
}

TEST(AvoidanceReference, SameBitsAsBeforeTheSpeedWork) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  auto uniform = [&](float lo, float hi) { return lo + (hi - lo) * unit(rng); };
  int avoiding = 0;
  int blocked = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    hal::RangeScan scan;
    scan.valid = trial % 50 != 0;
    scan.max_range_m = trial % 3 == 0 ? 30.0f : 12.0f;
    scan.range_m.fill(scan.max_range_m);
    const int blocks = static_cast<int>(rng() % 6);
    for (int b = 0; b < blocks; ++b) {
      const std::size_t first = rng() % hal::kRangeBeams;
      const std::size_t width = 1 + rng() % 120;
      const float base = uniform(0.3f, scan.max_range_m * 1.1f);
      for (std::size_t k = 0; k < width; ++k) {
        float r = base + uniform(-0.5f, 0.5f);
        const unsigned odd = rng() % 200;
        if (odd == 0) r = std::numeric_limits<float>::quiet_NaN();
        if (odd == 1) r = -r;
        if (odd == 2) r = scan.max_range_m * 0.999f;
        scan.range_m[(first + k) % hal::kRangeBeams] = r;
      }
    }
    const float heading = trial % 7 == 0 ? uniform(-40.0f, 40.0f) : uniform(-fm::kPi, fm::kPi);
    const float speed = trial % 11 == 0 ? uniform(0.0f, 2.0e-3f) : uniform(0.0f, 5.0f);
    const float dir = uniform(-fm::kPi, fm::kPi);
    const Point desired{speed * fm::cos(dir), speed * fm::sin(dir)};
    AvoidParams p;
    p.may_turn_back = rng() % 2 == 0;
    if (trial % 13 == 0) p.corridor_half_width_m = uniform(0.5f, 6.0f);
    AvoidState state;
    state.side = static_cast<std::int8_t>(static_cast<int>(rng() % 3) - 1);
    state.dead_end = rng() % 4 == 0;
    state.dead_end_at = {uniform(-40.0f, 40.0f), uniform(-40.0f, 40.0f)};
    std::array<Point, kMaxAgents> others{};
    const std::size_t n_others = rng() % 4 == 0 ? rng() % 12 : 0;
    for (std::size_t i = 0; i < n_others; ++i)
      others[i] = {uniform(-8.0f, 8.0f), uniform(-8.0f, 8.0f)};
    const Point here{uniform(-20.0f, 20.0f), uniform(-20.0f, 20.0f)};

    AvoidState s_ref = state;
    AvoidState s_now = state;
    const AvoidResult ref =
        reference_avoid(scan, heading, desired, p, s_ref, others.data(), n_others, here);
    const AvoidResult now =
        avoid_obstacles(scan, heading, desired, p, s_now, others.data(), n_others, here);
    ASSERT_EQ(bits(now.velocity.x), bits(ref.velocity.x)) << "trial " << trial;
    ASSERT_EQ(bits(now.velocity.y), bits(ref.velocity.y)) << "trial " << trial;
    ASSERT_EQ(now.active, ref.active) << "trial " << trial;
    ASSERT_EQ(now.blocked, ref.blocked) << "trial " << trial;
    ASSERT_EQ(s_now.side, s_ref.side) << "trial " << trial;
    ASSERT_EQ(s_now.dead_end, s_ref.dead_end) << "trial " << trial;
    ASSERT_EQ(bits(s_now.dead_end_at.x), bits(s_ref.dead_end_at.x)) << "trial " << trial;
    ASSERT_EQ(bits(s_now.dead_end_at.y), bits(s_ref.dead_end_at.y)) << "trial " << trial;
    avoiding += ref.active ? 1 : 0;
    blocked += ref.blocked ? 1 : 0;
  }
  // The trials reach every branch: free corridors, dodges and dead ends.
  EXPECT_GT(avoiding, 2000);
  EXPECT_GT(blocked, 100);
}

}  // namespace
}  // namespace swarm::fw
