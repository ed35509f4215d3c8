#include "firmware/obstacle_detection.hpp"

#include "beam_geometry.hpp"
#include "firmware/fmath.hpp"
#include "gap_width.hpp"

namespace swarm::fw {
namespace {

using beams::beam_bearing;
using beams::beam_point;
using beams::BeamFrame;
using beams::behind_mouth;
using beams::cross;
using beams::kBeams;
using beams::measure_gap;
using beams::minus;
using beams::Side;
using beams::side_of;

// True when we stand between the two sides of a gap, closer to both together than `width`:
// a beam on the right side and the beam opposite it on the left side return within that much
// together, whatever our heading. Then we are inside the narrow passage already (how ever we
// got there), and closing it would close both ways out of it.
bool inside_passage(const hal::RangeScan& scan, const DetectedObstacle& right,
                    const DetectedObstacle& left, float width) {
  const Side r = side_of(right), l = side_of(left);
  for (std::size_t c = 0; c < r.count; ++c) {
    const std::size_t i = r.at(c);
    const std::size_t j = (i + kBeams / 2) % kBeams;
    if (l.holds(j) && scan.range_m[i] + scan.range_m[j] < width) return true;
  }
  return false;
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
  constexpr std::size_t n = kBeams;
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
  // Nothing in range (open air, most steps of a flight): no obstacle, and no sweep. The beams
  // before the first free one are returns (an obstacle just right of straight behind).
  if (start == 0 && beams::first_return(scan, 1, hit_limit) == n) {
    d.open_air = range == scan.max_range_m;  // then hit_limit is the sensor's limit, bit for bit
    return d;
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
    o.first_beam = static_cast<std::uint16_t>(first);
    o.last_beam = static_cast<std::uint16_t>(last);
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
    std::size_t i = start;
    for (std::size_t k = 1; k <= n; ++k) {
      i = i + 1 == n ? 0 : i + 1;  // (start + k) % n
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

  // Gaps between obstacles ahead: i on the right, j on the left, free space between them
  // (j = i + 1 not touching it), or only obstacles seen through the gap, beyond its mouth
  // (a farther wall seen through a gap in a nearer one).
  bool any_pair = false;
  for (std::uint8_t i = 0; i + 1 < count; ++i) {
    any_pair = any_pair || (d.obstacles[i].ahead && d.obstacles[i + 1].ahead);
  }
  if (any_pair) {
    const BeamFrame s(scan);
    for (std::uint8_t i = 0; i + 1 < count; ++i) {
      if (!d.obstacles[i].ahead) continue;
      for (std::uint8_t j = i + 1; j < count; ++j) {
        const DetectedObstacle& l = d.obstacles[j];
        if (j == i + 1 && l.touches_right) continue;  // no free space between them
        if (j > i + 1) {
          // Seen through the gap: both mouth edges are silhouettes against something farther
          // (the beam beside each edge reaches farther), and all between lies beyond the mouth.
          const DetectedObstacle& r = d.obstacles[i];
          const bool silhouettes =
              scan.range_m[d.obstacles[i + 1].first_beam] > scan.range_m[r.last_beam] &&
              scan.range_m[d.obstacles[j - 1].last_beam] > scan.range_m[l.first_beam];
          if (!silhouettes || !behind_mouth(s, d, i, j, r.left_point, l.right_point)) {
            break;  // something in the way: no gap here, nor to anything further left
          }
        }
        Gap g;
        if (l.ahead && measure_gap(s, d, i, j, g)) {
          // One gap per left mouth edge: a second way to the same edge (from an obstacle
          // seen through the gap, which touches the near side) is the same opening, and the
          // narrower of the two measurements stands.
          std::uint8_t k = 0;
          while (k < d.gap_count && d.gaps[k].left != j) ++k;
          if (k == d.gap_count) {
            d.gaps[d.gap_count++] = g;
          } else if (g.width_m < d.gaps[k].width_m) {
            d.gaps[k] = g;
          }
        }
        break;
      }
    }
  }
  choose_gap(d, p.safe_dist_m);
  return d;
}

void choose_gap(Detection& d, float safe_dist_m) {
  d.has_gap = false;
  d.gap = Gap{};
  for (std::uint8_t k = 0; k < d.gap_count; ++k) {
    const Gap& g = d.gaps[k];
    // Wide enough first; then the nearest (the next passage on the way); a tie within 2 m
    // goes to the one closest to the heading.
    const bool wide = g.width_m >= safe_dist_m;
    const bool best_wide = d.has_gap && d.gap.width_m >= safe_dist_m;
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
  if (d.has_gap) {
    d.obs_ang_rad = d.gap.bearing_rad;
  } else if (d.count > 0) {
    std::uint8_t nearest = 0;
    for (std::uint8_t i = 1; i < d.count; ++i) {
      if (d.obstacles[i].distance_m < d.obstacles[nearest].distance_m) nearest = i;
    }
    const DetectedObstacle& o = d.obstacles[nearest];
    d.obs_ang_rad = fm::wrap_pi(0.5f * (o.right_edge_rad + o.left_edge_rad));
  }
}

void close_narrow_gaps(hal::RangeScan& scan, const Detection& d, float safe_dist_m) {
  if (!scan.valid) return;
  // Distance along beam i to the chord [a, b], or a negative value when it does not cross it.
  auto along_beam = [](std::size_t i, Point a, Point b) {
    const float bearing = beam_bearing(i);
    const fm::CosSin cs = fm::cos_sin(bearing);
    const Point u{cs.cos, cs.sin};
    const Point m = minus(b, a);
    const float den = cross(u, m);  // the beam t * u meets a + s * m
    if (fm::abs(den) < 1.0e-9f) return -1.0f;
    const float t = cross(a, m) / den;
    const float sm = cross(a, u) / den;
    return sm >= 0.0f && sm <= 1.0f ? t : -1.0f;
  };
  auto clamp_beam = [&](std::size_t i, float t) {
    if (t > 0.0f && t < scan.range_m[i]) scan.range_m[i] = t;
  };
  // Which gaps stay open is decided on the scan as read, before any gap's beams change.
  std::array<bool, kMaxObstacles> open{};
  for (std::uint8_t k = 0; k < d.gap_count; ++k) {
    const Gap& g = d.gaps[k];
    open[k] = g.width_m >= safe_dist_m || g.committed ||
              inside_passage(scan, d.obstacles[g.right], d.obstacles[g.left], safe_dist_m);
  }
  for (std::uint8_t k = 0; k < d.gap_count; ++k) {
    const Gap& g = d.gaps[k];
    if (open[k]) continue;
    const DetectedObstacle& r = d.obstacles[g.right];
    const DetectedObstacle& l = d.obstacles[g.left];
    // Both chords' ends from the scan as it was (before this gap's beams change).
    const Point outer_r = beam_point(scan, g.right_outer_beam);
    const Point outer_l = beam_point(scan, g.left_outer_beam);
    const bool front = cross(outer_r, outer_l) > 0.0f;  // within a half-turn: a chord in front
    const Point mouth_r = r.left_point;
    const Point mouth_l = l.right_point;
    const std::size_t span = (g.left_outer_beam + kBeams - g.right_outer_beam) % kBeams;
    const std::size_t mouth_from = (r.last_beam + kBeams - g.right_outer_beam) % kBeams;
    const std::size_t mouth_to = (l.first_beam + kBeams - g.right_outer_beam) % kBeams;
    for (std::size_t c = 1; c < span; ++c) {
      const std::size_t i = (g.right_outer_beam + c) % kBeams;
      if (front) clamp_beam(i, along_beam(i, outer_r, outer_l));
      if (c > mouth_from && c < mouth_to) clamp_beam(i, along_beam(i, mouth_r, mouth_l));
    }
  }
}

}  // namespace swarm::fw
