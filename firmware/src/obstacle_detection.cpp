#include "firmware/obstacle_detection.hpp"

#include "firmware/fmath.hpp"

namespace swarm::fw {
namespace {

float beam_bearing(std::size_t i) {
  return (hal::kFirstBeamDeg + static_cast<float>(i) * hal::kBeamStepDeg) * fm::kRadPerDeg;
}

Point beam_point(const hal::RangeScan& scan, std::size_t i) {
  const float b = beam_bearing(i);
  return {scan.range_m[i] * fm::cos(b), scan.range_m[i] * fm::sin(b)};
}

float distance(Point a, Point b) {
  return fm::hypot(a.x - b.x, a.y - b.y);
}

}  // namespace

bool walls_beside(const hal::RangeScan& scan, float reach) {
  if (!scan.valid) return false;
  for (std::size_t i = 0; i < hal::kRangeBeams; ++i) {
    const float b = fm::abs(hal::kFirstBeamDeg + static_cast<float>(i) * hal::kBeamStepDeg);
    if (b < 60.0f || b > 120.0f) continue;
    if (scan.range_m[i] < reach && scan.range_m[i] < scan.max_range_m * 0.999f) return true;
  }
  return false;
}

Detection detect_obstacles(const hal::RangeScan& scan, const DetectionParams& p) {
  Detection d;
  if (!scan.valid) return d;
  const float range = p.range_m > 0.0f ? fm::min(p.range_m, scan.max_range_m) : scan.max_range_m;
  const float hit_limit = range * 0.999f;  // a beam at max range has no return
  constexpr std::size_t n = hal::kRangeBeams;
  auto hit = [&](std::size_t i) { return scan.range_m[i] < hit_limit; };

  // Start the sweep at a beam without return so no obstacle straddles the start; a scan with
  // returns on every beam is one obstacle around us.
  std::size_t start = n;
  for (std::size_t i = 0; i < n; ++i) {
    if (!hit(i)) {
      start = i;
      break;
    }
  }
  std::uint8_t count = 0;
  bool touching = false;  // the segment being stored began right where the previous one ended
  auto store = [&](std::size_t first, std::size_t last, float nearest) {
    if (count == kMaxObstacles) {
      d.truncated = true;
      return;
    }
    DetectedObstacle& o = d.obstacles[count++];
    o.right_edge_rad = fm::wrap_pi(beam_bearing(first));
    o.left_edge_rad = fm::wrap_pi(beam_bearing(last));
    o.right_point = beam_point(scan, first);
    o.left_point = beam_point(scan, last);
    o.distance_m = nearest;
    o.touches_right = touching;
  };
  if (start == n) {
    float nearest = scan.range_m[0];
    for (std::size_t i = 1; i < n; ++i) nearest = fm::min(nearest, scan.range_m[i]);
    store(0, n - 1, nearest);
  } else {
    bool open = false;
    std::size_t first = 0;
    std::size_t prev = 0;
    float nearest = 0.0f;
    for (std::size_t k = 1; k <= n; ++k) {
      const std::size_t i = (start + k) % n;
      const bool h = k < n && hit(i);
      bool split = false;
      if (open && (!h || fm::abs(scan.range_m[i] - scan.range_m[prev]) > p.depth_jump_m)) {
        store(first, prev, nearest);
        open = false;
        split = h;  // a range jump, no free beam in between
      }
      if (h && !open) {
        touching = split;
        open = true;
        first = i;
        nearest = scan.range_m[i];
      }
      if (h) nearest = fm::min(nearest, scan.range_m[i]);
      prev = i;
    }
  }
  d.count = count;
  if (count == 0) return d;

  // Bearing order, right to left (the sweep already runs counter-clockwise from `start`,
  // which may sit anywhere): a small insertion sort on the right edges.
  for (std::uint8_t i = 1; i < count; ++i) {
    for (std::uint8_t j = i;
         j > 0 && d.obstacles[j].right_edge_rad < d.obstacles[j - 1].right_edge_rad; --j) {
      const DetectedObstacle t = d.obstacles[j];
      d.obstacles[j] = d.obstacles[j - 1];
      d.obstacles[j - 1] = t;
    }
  }
  std::uint8_t nearest_index = 0;
  for (std::uint8_t i = 0; i < count; ++i) {
    DetectedObstacle& o = d.obstacles[i];
    o.ahead = o.right_point.x > 0.0f || o.left_point.x > 0.0f ||
              (o.right_edge_rad <= 0.0f && o.left_edge_rad >= 0.0f);
    if (o.ahead) ++d.ahead;
    if (o.distance_m < d.obstacles[nearest_index].distance_m) nearest_index = i;
  }
  d.obs_flag = d.ahead > 0;
  d.nearest_m = d.obstacles[nearest_index].distance_m;
  const DetectedObstacle& near = d.obstacles[nearest_index];
  d.obs_ang_rad = fm::wrap_pi(0.5f * (near.right_edge_rad + near.left_edge_rad));

  // Gaps between neighbouring obstacles ahead: from the left edge of the one on the right to
  // the right edge of the one on the left. Prefer a gap wide enough, then the one closest to
  // the heading.
  for (std::uint8_t i = 0; i + 1 < count; ++i) {
    const DetectedObstacle& r = d.obstacles[i];
    const DetectedObstacle& l = d.obstacles[i + 1];
    if (!r.ahead || !l.ahead || l.touches_right) continue;  // no free space between them
    Gap g;
    g.right_point = r.left_point;
    g.left_point = l.right_point;
    g.width_m = distance(r.left_point, l.right_point);
    g.centre = {0.5f * (r.left_point.x + l.right_point.x),
                0.5f * (r.left_point.y + l.right_point.y)};
    if (g.centre.x <= 0.0f) continue;
    g.bearing_rad = fm::atan2(g.centre.y, g.centre.x);
    g.distance_m = fm::hypot(g.centre.x, g.centre.y);
    // Wide enough first; then the nearest (the next passage on the way); a tie within 2 m
    // goes to the one closest to the heading.
    const bool wide = g.width_m >= p.safe_dist_m;
    const bool best_wide = d.has_gap && d.gap.width_m >= p.safe_dist_m;
    bool better = !d.has_gap || (wide && !best_wide);
    if (!better && d.has_gap && wide == best_wide) {
      if (fm::abs(g.distance_m - d.gap.distance_m) > 2.0f) {
        better = g.distance_m < d.gap.distance_m;
      } else {
        better = fm::abs(g.bearing_rad) < fm::abs(d.gap.bearing_rad);
      }
    }
    if (better) {
      d.gap = g;
      d.has_gap = true;
    }
  }
  if (d.has_gap) d.obs_ang_rad = d.gap.bearing_rad;
  return d;
}

}  // namespace swarm::fw
