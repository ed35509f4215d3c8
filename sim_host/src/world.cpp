#include "sim_host/world.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace swarm::sim {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::size_t kBeams = hal::kRangeBeams;
constexpr double kBeamStepRad = static_cast<double>(hal::kBeamStepDeg) * kDegToRad;
constexpr double kFirstBeamRad = static_cast<double>(hal::kFirstBeamDeg) * kDegToRad;

// scan() culls beams by angle modulo a full turn.
static_assert(static_cast<double>(kBeams) * static_cast<double>(hal::kBeamStepDeg) == 360.0,
              "the range sensor's beams must cover the full circle");

// Reduced to [-pi, pi].
double wrap_pi(double a) {
  return std::remainder(a, 2.0 * kPi);
}

// Reduced to [0, 2 pi).
double wrap_two_pi(double a) {
  const double r = std::fmod(a, 2.0 * kPi);
  return r < 0.0 ? r + 2.0 * kPi : r;
}

Vec2 limit_norm(Vec2 v, double max_norm) {
  const double n = norm(v);
  return n > max_norm ? (max_norm / n) * v : v;
}

// Slack on the segment parameter, so that a ray through a shared vertex cannot slip
// between the two edges by rounding.
constexpr double kEdgeSlack = 1e-12;

// One edge seen from one ray origin o: what the ray test needs of them that does not depend
// on the ray's direction, computed once for all the beams a scan tests against the edge.
struct EdgeFromOrigin {
  EdgeFromOrigin(Vec2 o, Vec2 a, Vec2 edge) : w(a - o), e(edge), we(cross(w, e)) {}
  // Distance along the ray o + t d (|d| = 1, t >= 0) to the segment a + u e (0 <= u <= 1),
  // +infinity when the ray misses it.
  double hit(Vec2 d) const {
    const double denom = cross(d, e);
    if (denom != 0.0) {
      const double t = we / denom;
      const double u = cross(w, d) / denom;
      if (t >= 0.0 && u >= -kEdgeSlack && u <= 1.0 + kEdgeSlack)
        return t > 0.0 ? t : 0.0;  // not -0
      return kInf;
    }
    // Parallel: a hit only when collinear, at the nearer end of the segment (0 if o is on it).
    if (cross(w, d) != 0.0) return kInf;
    const double ta = dot(w, d);
    const double tb = dot(w + e, d);
    if (std::max(ta, tb) < 0.0) return kInf;
    return std::max(std::min(ta, tb), 0.0);
  }
  Vec2 w;     // a - o
  Vec2 e;     // the edge's second vertex minus its first
  double we;  // cross(w, e)
};

// The part of segment w + u e (0 <= u <= 1, seen from the origin) within `reach` of the
// origin, as its two ends; the whole segment when it lies within reach or when rounding
// leaves the crossing of its line with the circle in doubt (testing more beams is safe).
struct ChordInReach {
  Vec2 a, b;
};
ChordInReach chord_in_reach(Vec2 w, Vec2 e, double reach) {
  const Vec2 end = w + e;
  const double r2 = reach * reach;
  if (dot(w, w) <= r2 && dot(end, end) <= r2) return {w, end};
  // |w + u e|^2 = reach^2: ee u^2 + 2 we u + (ww - reach^2) = 0.
  const double ee = dot(e, e);
  const double we = dot(w, e);
  const double disc = we * we - ee * (dot(w, w) - r2);
  if (!(ee > 0.0) || !(disc > 0.0)) return {w, end};
  const double root = std::sqrt(disc);
  const double lo = std::max((-we - root) / ee, 0.0);
  const double hi = std::min((-we + root) / ee, 1.0);
  if (!(lo < hi)) return {w, end};
  return {w + lo * e, w + hi * e};
}

double ray_hit(Vec2 o, Vec2 d, Vec2 a, Vec2 e) {
  return EdgeFromOrigin(o, a, e).hit(d);
}

}  // namespace

fw::VShape formation_shape(const Scenario& s) {
  fw::VShape v;
  v.spacing_m = static_cast<float>(s.spacing_m);
  // Converted in double, rounded to float once.
  v.v_angle_rad = static_cast<float>(s.v_angle_deg * kDegToRad);
  v.reference = s.slot_reference;
  return v;
}

Vec2 start_position(const Scenario& s, std::size_t i) {
  const auto slot = static_cast<std::uint8_t>(i + 1);
  const fw::Offset o = fw::slot_offset(slot, formation_shape(s));
  const double forward = static_cast<double>(o.forward_m);
  const double left = static_cast<double>(o.left_m);
  const double h = s.heading_deg * kDegToRad;
  const double c = std::cos(h);
  const double sn = std::sin(h);
  return s.start + Vec2{c * forward - sn * left, sn * forward + c * left};
}

World::World(const Scenario& s) : scenario_(s) {
  if (s.agents > 127) throw std::invalid_argument("World: more than 127 agents");
  const double h = s.heading_deg * kDegToRad;
  const Vec2 v0 = s.cruise_speed_mps * Vec2{std::cos(h), std::sin(h)};
  vehicles_.reserve(s.agents);
  localization_rng_.reserve(s.agents);
  range_rng_.reserve(s.agents);
  for (std::size_t i = 0; i < s.agents; ++i) {
    vehicles_.push_back({start_position(s, i), v0, wrap_pi(h)});
    localization_rng_.emplace_back(s.seed, 1000 + i);
    range_rng_.emplace_back(s.seed, 2000 + i);
  }
  beam_dirs_.resize(s.agents);

  for (const Obstacle& ob : scenario_.obstacles) {
    const std::size_t n = ob.vertices.size();
    if (n == 0) continue;
    ObstacleBounds b;
    b.first_edge = edges_.size();
    b.edge_count = n;
    Vec2 lo = ob.vertices[0];
    Vec2 hi = ob.vertices[0];
    for (std::size_t k = 0; k < n; ++k) {
      const Vec2 p = ob.vertices[k];
      const Vec2 q = ob.vertices[(k + 1) % n];
      edges_.push_back({p, q - p, 0.5 * (p + q), 0.5 * distance(p, q)});
      lo = {std::min(lo.x, p.x), std::min(lo.y, p.y)};
      hi = {std::max(hi.x, p.x), std::max(hi.y, p.y)};
    }
    b.centre = 0.5 * (lo + hi);
    for (const Vec2& p : ob.vertices) b.radius = std::max(b.radius, distance(p, b.centre));
    b.reach = std::abs(b.centre.x) + std::abs(b.centre.y) + b.radius;
    b.obstacle = static_cast<std::size_t>(&ob - scenario_.obstacles.data());
    bounds_.push_back(b);
  }
}

void World::integrate(std::size_t i, const hal::MotionSetpoint& sp, double dt_s) {
  if (!(dt_s > 0.0)) return;
  VehicleState& v = vehicles_[i];
  const double vmax = scenario_.max_speed_mps;

  Vec2 target{static_cast<double>(sp.vx_mps), static_cast<double>(sp.vy_mps)};
  if (!std::isfinite(target.x) || !std::isfinite(target.y)) target = v.velocity;
  target = limit_norm(target, vmax);
  const Vec2 dv = limit_norm(target - v.velocity, scenario_.max_accel_mps2 * dt_s);
  v.velocity = limit_norm(v.velocity + dv, vmax);
  v.position = v.position + dt_s * v.velocity;

  const double heading_sp = static_cast<double>(sp.heading_rad);
  if (std::isfinite(heading_sp)) {
    const double max_turn = scenario_.max_turn_rate_dps * kDegToRad * dt_s;
    const double err = wrap_pi(heading_sp - v.heading_rad);
    v.heading_rad = wrap_pi(v.heading_rad + std::clamp(err, -max_turn, max_turn));
  }
}

hal::LocalizationFix World::localize(std::size_t i) {
  const VehicleState& v = vehicles_[i];
  Vec2 p = v.position;
  const double sigma = scenario_.position_noise_m;
  if (sigma > 0.0) {
    Rng& rng = localization_rng_[i];
    const double nx = rng.normal();
    const double ny = rng.normal();
    p = p + Vec2{sigma * nx, sigma * ny};
  }
  Vec2 vel = v.velocity;
  const double sigma_v = scenario_.velocity_noise_mps;
  if (sigma_v > 0.0) {  // drawn after the position's, so position noise alone is unchanged
    Rng& rng = localization_rng_[i];
    const double nx = rng.normal();
    const double ny = rng.normal();
    vel = vel + Vec2{sigma_v * nx, sigma_v * ny};
  }
  hal::LocalizationFix fix;
  fix.x_m = static_cast<float>(p.x);
  fix.y_m = static_cast<float>(p.y);
  fix.vx_mps = static_cast<float>(vel.x);
  fix.vy_mps = static_cast<float>(vel.y);
  fix.heading_rad = static_cast<float>(v.heading_rad);
  fix.valid = true;
  return fix;
}

double World::beam_bearing_rad(double heading_rad, std::size_t beam) {
  const double deg = static_cast<double>(hal::kFirstBeamDeg) +
                     static_cast<double>(beam) * static_cast<double>(hal::kBeamStepDeg);
  return heading_rad + deg * kDegToRad;
}

double World::cast_ray(Vec2 origin, double angle_rad, double max_range) const {
  const Vec2 d{std::cos(angle_rad), std::sin(angle_rad)};
  double best = max_range;
  for (const ObstacleBounds& b : bounds_) {
    if (distance(origin, b.centre) - b.radius > best) continue;  // every hit would be farther
    for (std::size_t k = b.first_edge; k < b.first_edge + b.edge_count; ++k) {
      best = std::min(best, ray_hit(origin, d, edges_[k].a, edges_[k].e));
    }
  }
  return best;
}

// Gives exactly what cast_ray() gives for each beam, faster: obstacles whose bounding circle
// is out of range are skipped, and each remaining edge is tested only against the beams
// inside the angle its part within range subtends (plus one beam either side), with the same
// ray test and the
// same beam directions as cast_ray(). A beam's direction is computed only when needed.
void World::scan(std::size_t i, hal::RangeScan& out) {
  const VehicleState& v = vehicles_[i];
  const Vec2 o = v.position;
  const double max_range = scenario_.sensor_range_m;

  std::array<double, kBeams> range;
  bool in_reach = false;  // an edge within range was seen, and `range` is filled
  // Beam directions depend on the heading alone: kept from the last scan while the heading is
  // bit for bit the same (a V flying straight), computed lazily and exactly as before.
  BeamDirections& cache = beam_dirs_[i];
  if (!(cache.heading_rad == v.heading_rad)) {  // NaN-safe: a NaN heading never matches
    cache.heading_rad = v.heading_rad;
    cache.have.fill(false);
  }
  const auto beam_dir = [&](std::size_t j) -> Vec2 {
    if (!cache.have[j]) {
      const double a = beam_bearing_rad(v.heading_rad, j);
      cache.dir[j] = {std::cos(a), std::sin(a)};
      cache.have[j] = true;
    }
    return cache.dir[j];
  };
  const auto test_beam = [&](std::size_t j, const EdgeFromOrigin& edge) {
    range[j] = std::min(range[j], edge.hit(beam_dir(j)));
  };

  const double beam0 = v.heading_rad + kFirstBeamRad;  // bearing of beam 0
  // The edge's part within this distance bounds the beams tested against it: a little beyond
  // max range, so that no rounding in where the part ends can drop a beam that hits within
  // range (and the beam either side of the part's angle is tested too, below).
  const double reach = max_range * (1.0 + 1e-6);
  const auto n_beams = static_cast<long>(kBeams);
  for (const ObstacleBounds& b : bounds_) {
    if (distance(o, b.centre) - b.radius > max_range) continue;
    for (std::size_t k = b.first_edge; k < b.first_edge + b.edge_count; ++k) {
      const Edge& edge = edges_[k];
      if (distance_to_segment(o, edge.a, edge.a + edge.e) > max_range) continue;
      if (!in_reach) {
        range.fill(max_range);
        in_reach = true;
      }
      const EdgeFromOrigin seen(o, edge.a, edge.e);
      // The beams to test are those towards the part of the edge within reach: the rest
      // would hit beyond max range (a long face seen from near its middle).
      const ChordInReach in_reach_part = chord_in_reach(seen.w, edge.e, reach);
      const Vec2 pa = in_reach_part.a;
      const Vec2 pb = in_reach_part.b;
      const double c = cross(pa, pb);
      // Nearly on the edge's line (or on a vertex): the subtended angle is ill-conditioned.
      if (std::abs(c) <= 1e-9 * norm(pa) * norm(pb)) {
        for (std::size_t j = 0; j < kBeams; ++j) test_beam(j, seen);
        continue;
      }
      // The edge subtends less than pi, counter-clockwise from `from` to `to`.
      const Vec2 from = c > 0.0 ? pa : pb;
      const Vec2 to = c > 0.0 ? pb : pa;
      const double start = std::atan2(from.y, from.x);
      const double span = wrap_two_pi(std::atan2(to.y, to.x) - start);
      const double rel = wrap_two_pi(start - beam0);
      // From the beam at or before the start to the one at or after the end: a beam a whole
      // step outside the angle cannot reach the edge (rounding is some 1e-15 rad).
      const auto j0 = static_cast<long>(std::floor(rel / kBeamStepRad));
      const auto j1 = static_cast<long>(std::ceil((rel + span) / kBeamStepRad));
      if (j1 - j0 + 1 >= n_beams) {
        for (std::size_t j = 0; j < kBeams; ++j) test_beam(j, seen);
        continue;
      }
      // Beams j0 .. j1 modulo a full turn, in that order, wrapped once instead of per beam.
      auto j = static_cast<std::size_t>(((j0 % n_beams) + n_beams) % n_beams);
      for (long beam = j0; beam <= j1; ++beam) {
        test_beam(j, seen);
        j = j + 1 == kBeams ? 0 : j + 1;
      }
    }
  }

  const double sigma = scenario_.range_noise_m;
  if (!in_reach) {
    // Every beam reads max range, and none has a return to add noise to.
    out.range_m.fill(static_cast<float>(max_range));
  } else if (sigma > 0.0) {
    for (std::size_t j = 0; j < kBeams; ++j) {
      double r = range[j];
      if (r < max_range) r = std::clamp(r + sigma * range_rng_[i].normal(), 0.0, max_range);
      out.range_m[j] = static_cast<float>(r);
    }
  } else {
    // Without noise a plain conversion, which the compiler vectorises.
    for (std::size_t j = 0; j < kBeams; ++j) out.range_m[j] = static_cast<float>(range[j]);
  }
  out.max_range_m = static_cast<float>(max_range);
  out.valid = true;
}

// The same value as the minimum over every edge followed by the inside tests, faster: an
// obstacle whose bounding circle is farther than the nearest edge found so far cannot hold a
// nearer edge, nor can a point outside the circle be inside the obstacle. `margin` keeps the
// cull far beyond any rounding of the distances it compares (some 1e-16 of the coordinates),
// so that a culled edge's distance is never below the minimum and the minimum is exact.
double World::clearance(Vec2 p) const {
  double d = kInf;
  bool inside = false;
  for (const ObstacleBounds& b : bounds_) {
    const double margin = 1e-9 * (std::abs(p.x) + std::abs(p.y) + b.reach);
    const double beyond = distance(p, b.centre) - b.radius - margin;  // > 0: outside the circle
    if (!inside && beyond <= 0.0) {
      const Obstacle& ob = scenario_.obstacles[b.obstacle];
      inside = ob.vertices.size() >= 3 && inside_polygon(p, ob.vertices);
    }
    if (beyond > d) continue;  // every edge is farther
    for (std::size_t k = b.first_edge; k < b.first_edge + b.edge_count; ++k) {
      const Edge& e = edges_[k];
      // The same cull for the edge's own circle (its midpoint, half its length), squared:
      // no square root or division for an edge farther than d (while d is infinite, none).
      const Vec2 q = p - e.mid;
      const double reach = d + e.half + margin;
      if (dot(q, q) > reach * reach) continue;
      d = std::min(d, distance_to_segment(p, e.a, e.a + e.e));
    }
  }
  if (inside) return -d;
  return d;
}

}  // namespace swarm::sim
