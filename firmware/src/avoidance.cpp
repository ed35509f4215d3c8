#include "firmware/avoidance.hpp"

#include <array>

#include "beam_geometry.hpp"
#include "firmware/capacities.hpp"
#include "firmware/fmath.hpp"

namespace swarm::fw {
namespace {

// Every beam's return and every neighbour: room for both at once (a full scan inside a
// crowded passage has both). Only the first n points are ever read, so the 3.4 KB are not
// cleared each step.
struct Returns {
  // World-frame offsets from the agent (plain floats: Point's initialisers would clear them).
  std::array<float, hal::kRangeBeams + kMaxAgents> x;
  std::array<float, hal::kRangeBeams + kMaxAgents> y;
  std::size_t n = 0;
  void add(Point q) {
    x[n] = q.x;
    y[n] = q.y;
    ++n;
  }
};

// The first `n_obstacle` points are the scan's returns, looked at `obstacle_length` ahead; the
// rest (neighbours) `length` ahead. Points [n_obstacle, skip_end) are not looked at (the
// neighbours that make way, when only the obstacles may close a side).
bool corridor_free(const Returns& r, std::size_t n_obstacle, std::size_t skip_end, float dir_x,
                   float dir_y, float length, float obstacle_length, float half_width) {
  for (std::size_t i = 0; i < r.n; ++i) {
    if (i >= n_obstacle && i < skip_end) continue;
    const float along = r.x[i] * dir_x + r.y[i] * dir_y;
    const float reach = i < n_obstacle ? obstacle_length : length;
    if (along <= 0.0f || along > reach) continue;  // behind or beside us: the push handles it
    const float lateral = fm::abs(r.x[i] * dir_y - r.y[i] * dir_x);
    if (lateral < half_width) return false;
  }
  return true;
}

}  // namespace

AvoidResult avoid_obstacles(const hal::RangeScan& scan, float heading_rad, Point desired,
                            const AvoidParams& p, AvoidState& state, const Point* others,
                            std::size_t n_others, Point here, std::size_t n_yielding) {
  AvoidResult out;
  out.velocity = desired;
  if (!scan.valid) return out;
  const float hit_limit = scan.max_range_m * 0.999f;
  // A return matters to the push within the half-width of us, and to a corridor only if it
  // can lie in one: along in (0, reach] and lateral under the half-width put it within
  // sqrt(reach^2 + half_width^2) of us, whatever the direction. The returns farther than
  // that by 1 % (far more than the rounding of a point's length, a few parts in 10^7) can
  // change nothing below, and their sine and cosine are not computed (most of a scan's
  // returns inside a passage). reach is at most the look-ahead, or the sensor's range after
  // a dead end (obstacle_length below).
  const float speed = fm::hypot(desired.x, desired.y);
  float reach = 0.0f;
  if (speed >= 1.0e-3f) {
    reach = fm::max(p.min_lookahead_m, speed * p.lookahead_s);
    if (state.dead_end) reach = fm::max(reach, scan.max_range_m);
  }
  const float hw = p.corridor_half_width_m;
  const float keep_within = 1.01f * fm::sqrt(reach * reach + hw * hw);
  Returns r;
  std::size_t returns = 0;  // all of them, the far ones too
  for (std::size_t i = beams::first_return(scan, 0, hit_limit); i < hal::kRangeBeams; ++i) {
    const float range = scan.range_m[i];
    if (!(range < hit_limit)) continue;
    ++returns;
    if (range > keep_within) continue;
    const float b = heading_rad + (hal::kFirstBeamDeg + static_cast<float>(i) * hal::kBeamStepDeg) *
                                      fm::kRadPerDeg;
    const fm::CosSin u = fm::cos_sin(b);
    r.add({range * u.cos, range * u.sin});
  }
  const std::size_t obstacle_points = r.n;
  for (std::size_t i = 0; i < n_others && i < kMaxAgents; ++i) r.add(others[i]);
  const std::size_t yielding_end =
      obstacle_points + (n_yielding < r.n - obstacle_points ? n_yielding : r.n - obstacle_points);
  if (returns == 0 && r.n == 0) {
    state = AvoidState{};
    return out;
  }

  // Push away from returns inside the corridor half-width, whatever the direction of flight.
  Point push{0.0f, 0.0f};
  for (std::size_t i = 0; i < obstacle_points; ++i) {  // agents push through separation
    const float d = fm::hypot(r.x[i], r.y[i]);
    if (d >= p.corridor_half_width_m || d <= 1.0e-3f) continue;
    const float k = p.push_gain_per_s * (p.corridor_half_width_m - d) / d;
    push.x -= r.x[i] * k;
    push.y -= r.y[i] * k;
  }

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
  if (corridor_free(r, obstacle_points, obstacle_points, desired.x / speed, desired.y / speed,
                    length, obstacle_length, p.corridor_half_width_m)) {
    state = AvoidState{};
    out.velocity = {desired.x + push.x, desired.y + push.y};
    out.active = push.x != 0.0f || push.y != 0.0f;
    return out;
  }
  out.active = true;
  const int steps = static_cast<int>(p.max_deviation_rad / p.step_rad);
  auto try_direction = [&](float sign, int k, bool past_yielding = false) {
    const float a = base + sign * static_cast<float>(k) * p.step_rad;
    const fm::CosSin u = fm::cos_sin(a);
    const float dx = u.cos, dy = u.sin;
    if (!corridor_free(r, obstacle_points, past_yielding ? yielding_end : obstacle_points, dx, dy,
                       length, obstacle_length, p.corridor_half_width_m)) {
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
    // Closed only by agents that make way (a follower flying to its slot along the face):
    // keep the side and the way round; the separation layer slows us to them.
    if (p.keep_side_past_agents && yielding_end > obstacle_points) {
      for (int k = 1; k <= steps; ++k) {
        if (try_direction(side, k, true)) return out;
      }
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

void add_obstacle_constraints(const hal::RangeScan& scan, float heading_rad, float stop_distance,
                              float brake, float reaction_s, float max_speed,
                              VelocityConstraints& out) {
  if (!scan.valid) return;
  const float hit_limit = scan.max_range_m * 0.999f;
  // No return at all (open air, most steps): no constraint, and none of the set-up below.
  const std::size_t first_hit = beams::first_return(scan, 0, hit_limit);
  if (first_hit == hal::kRangeBeams) return;
  const float step = hal::kBeamStepDeg * fm::kRadPerDeg;
  // A beam between two neighbouring constraint directions m_k, m_k+1 (an angle w apart) has
  // the direction alpha m_k + beta m_k+1 with alpha, beta >= 0 and alpha + beta =
  // cos(e - w/2) / cos(w/2) >= 1, e its angle from m_k; so u . m_k <= B and u . m_k+1 <= B
  // give u . m <= (alpha + beta) B, and B <= a cos(w/2) / cos(e - w/2) keeps that within the
  // beam's limit a. The factor depends only on e (in beams) and is the same for both sides.
  std::array<float, kBeamsPerSector> factor{};
  const float half = 0.5f * static_cast<float>(kBeamsPerSector) * step;
  const float cos_half = fm::cos(half);
  for (std::size_t e = 0; e < kBeamsPerSector; ++e) {
    factor[e] = cos_half / fm::cos(static_cast<float>(e) * step - half);
  }
  float weakest = 1.0f;
  for (const float f : factor) weakest = fm::min(weakest, f);
  // Returns beyond `reach` cannot bind: their bound exceeds what any velocity in the disc
  // closes at.
  const float fastest = max_speed / weakest;
  const float reach = stop_distance + fastest * reaction_s + fastest * fastest / (2.0f * brake);
  std::array<float, kObstacleSectors> bound;
  bound.fill(max_speed);
  bool any = false;
  for (std::size_t i = first_hit; i < hal::kRangeBeams; ++i) {
    const float range = scan.range_m[i];
    if (!(range < hit_limit) || range >= reach) continue;
    const std::size_t k = i / kBeamsPerSector, e = i % kBeamsPerSector;
    const float b = closing_speed_limit(range - stop_distance, brake, reaction_s) * factor[e];
    bound[k] = fm::min(bound[k], b);
    if (e != 0) {
      const std::size_t next = k + 1 == kObstacleSectors ? 0 : k + 1;
      bound[next] = fm::min(bound[next], b);
    }
    any = true;
  }
  if (!any) return;
  // Constraint k points along beam k * kBeamsPerSector; each from the previous one by a
  // rotation of one sector (no sine and cosine per constraint).
  const float first = hal::kFirstBeamDeg * fm::kRadPerDeg + heading_rad;
  float nx = fm::cos(first), ny = fm::sin(first);
  const float sector = static_cast<float>(kBeamsPerSector) * step;
  const float cs = fm::cos(sector), ss = fm::sin(sector);
  for (std::size_t k = 0; k < kObstacleSectors; ++k) {
    if (bound[k] < max_speed) out.add_hard({nx, ny}, bound[k]);  // else no velocity breaks it
    const float tx = nx * cs - ny * ss;
    ny = nx * ss + ny * cs;
    nx = tx;
  }
}

}  // namespace swarm::fw
