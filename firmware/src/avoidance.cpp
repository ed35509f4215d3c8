#include "firmware/avoidance.hpp"

#include <array>

#include "firmware/capacities.hpp"
#include "firmware/fmath.hpp"

namespace swarm::fw {
namespace {

// Every beam's return and every neighbour: room for both at once (a full scan inside a
// crowded passage has both).
struct Returns {
  std::array<Point, hal::kRangeBeams + kMaxAgents> p{};  // world-frame offsets from the agent
  std::size_t n = 0;
};

bool corridor_free(const Returns& r, float dir_x, float dir_y, float length, float half_width) {
  for (std::size_t i = 0; i < r.n; ++i) {
    const float along = r.p[i].x * dir_x + r.p[i].y * dir_y;
    if (along <= 0.0f || along > length) continue;  // behind or beside us: the push handles it
    const float lateral = fm::abs(r.p[i].x * dir_y - r.p[i].y * dir_x);
    if (lateral < half_width) return false;
  }
  return true;
}

}  // namespace

AvoidResult avoid_obstacles(const hal::RangeScan& scan, float heading_rad, Point desired,
                            const AvoidParams& p, AvoidState& state, const Point* others,
                            std::size_t n_others) {
  AvoidResult out;
  out.velocity = desired;
  if (!scan.valid) return out;
  const float hit_limit = scan.max_range_m * 0.999f;
  Returns r;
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
    state.side = 0;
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
  const float base = fm::atan2(desired.y, desired.x);
  if (corridor_free(r, desired.x / speed, desired.y / speed, length, p.corridor_half_width_m)) {
    state.side = 0;
    out.velocity = {desired.x + push.x, desired.y + push.y};
    out.active = push.x != 0.0f || push.y != 0.0f;
    return out;
  }
  out.active = true;
  const int steps = static_cast<int>(p.max_deviation_rad / p.step_rad);
  auto try_direction = [&](float sign, int k) {
    const float a = base + sign * static_cast<float>(k) * p.step_rad;
    const float dx = fm::cos(a), dy = fm::sin(a);
    if (!corridor_free(r, dx, dy, length, p.corridor_half_width_m)) return false;
    state.side = static_cast<std::int8_t>(sign > 0.0f ? 1 : -1);
    out.velocity = {dx * speed + push.x, dy * speed + push.y};
    return true;
  };
  if (state.side == 0) {
    // Starting a manoeuvre: the nearer free direction on either side (left first on a tie).
    for (int k = 1; k <= steps; ++k) {
      if (try_direction(1.0f, k) || try_direction(-1.0f, k)) return out;
    }
  } else {
    // Keep going round the way we started; the other way only if that side is closed.
    const float side = static_cast<float>(state.side);
    for (int k = 1; k <= steps; ++k) {
      if (try_direction(side, k)) return out;
    }
    for (int k = 1; k <= steps; ++k) {
      if (try_direction(-side, k)) return out;
    }
  }
  out.blocked = true;
  out.velocity = push;
  return out;
}

Point limit_obstacle_closing(const hal::RangeScan& scan, float heading_rad, Point v,
                             float stop_distance, float brake) {
  if (!scan.valid) return v;
  const float hit_limit = scan.max_range_m * 0.999f;
  // In the body frame the beam directions do not depend on the heading: one rotation of the
  // velocity, then each beam's direction from the previous one by a rotation of one beam
  // step (four multiplications instead of a sine and a cosine per beam).
  const float ch = fm::cos(heading_rad), sh = fm::sin(heading_rad);
  float bx = v.x * ch + v.y * sh;
  float by = -v.x * sh + v.y * ch;
  const float step = hal::kBeamStepDeg * fm::kRadPerDeg;
  const float cs = fm::cos(step), ss = fm::sin(step);
  const float first = hal::kFirstBeamDeg * fm::kRadPerDeg;
  bool changed = false;
  // Two passes: removing the excess towards one return can add a little towards a neighbouring
  // one of the same wall. A pass that changed nothing would be repeated identically: stop.
  for (int pass = 0; pass < 2 && (pass == 0 || changed); ++pass) {
    float nx = fm::cos(first), ny = fm::sin(first);
    for (std::size_t i = 0; i < hal::kRangeBeams; ++i) {
      const float range = scan.range_m[i];
      if (range < hit_limit && range > 1.0e-3f) {
        const float closing = bx * nx + by * ny;
        const float allowed = fm::sqrt(2.0f * brake * fm::max(0.0f, range - stop_distance));
        if (closing > allowed) {
          bx -= (closing - allowed) * nx;
          by -= (closing - allowed) * ny;
          changed = true;
        }
      }
      const float tx = nx * cs - ny * ss;
      ny = nx * ss + ny * cs;
      nx = tx;
    }
  }
  if (!changed) return v;  // bit for bit: no rotation round trip when nothing was limited
  return {bx * ch - by * sh, bx * sh + by * ch};
}

}  // namespace swarm::fw
