#include "firmware/obstacle_detection.hpp"

#include "firmware/fmath.hpp"

namespace swarm::fw {
namespace {

constexpr std::size_t kBeams = hal::kRangeBeams;

float beam_bearing(std::size_t i) {
  return (hal::kFirstBeamDeg + static_cast<float>(i) * hal::kBeamStepDeg) * fm::kRadPerDeg;
}

Point beam_point(const hal::RangeScan& scan, std::size_t i) {
  const float b = beam_bearing(i);
  return {scan.range_m[i] * fm::cos(b), scan.range_m[i] * fm::sin(b)};
}

float cross(Point a, Point b) {
  return a.x * b.y - a.y * b.x;
}

float dot(Point a, Point b) {
  return a.x * b.x + a.y * b.y;
}

Point minus(Point a, Point b) {
  return {a.x - b.x, a.y - b.y};
}

// Beams counter-clockwise from `first`, `count` of them (all with returns): one side of a gap.
struct Side {
  std::size_t first = 0;
  std::size_t count = 0;
  std::size_t at(std::size_t k) const { return (first + k) % kBeams; }
};

Side side_of(const DetectedObstacle& o) {
  return {o.first_beam, (o.last_beam + kBeams - o.first_beam) % kBeams + 1u};
}

// Every beam's unit direction, body frame: a rotation by one beam step from the previous one,
// seeded with exact trigonometry every 30 beams, so rounding never builds up over more.
struct BeamFrame {
  const hal::RangeScan& scan;
  std::array<Point, kBeams> u{};

  explicit BeamFrame(const hal::RangeScan& s) : scan(s) {
    const float step = hal::kBeamStepDeg * fm::kRadPerDeg;
    const float cs = fm::cos(step), ss = fm::sin(step);
    for (std::size_t i = 0; i < kBeams; ++i) {
      if (i % 30 == 0) {
        const float b = beam_bearing(i);
        u[i] = {fm::cos(b), fm::sin(b)};
      } else {
        const Point p = u[i - 1];
        u[i] = {p.x * cs - p.y * ss, p.x * ss + p.y * cs};
      }
    }
  }
  Point point(std::size_t beam) const {
    return {scan.range_m[beam] * u[beam].x, scan.range_m[beam] * u[beam].y};
  }
};

// One side of a gap as a few straight runs: every return of the side, and every chord between
// two consecutive returns, lies within `tolerance` of one of the runs' segments. A face of an
// obstacle is one run, whatever the number of beams on it: the distance between two sides is
// then a few segment distances, not one per pair of returns.
struct Run {
  Point a, b;
};
struct SideFit {
  std::array<Run, kMaxGapRuns> runs{};
  std::uint8_t count = 0;
  float tolerance = 0.0f;
};

// Greedy: a run starts at a return (the anchor) and takes the next returns while one line
// through the anchor passes within `tol` of all of them: the directions allowed by each
// return form a cone around it (half-angle asin(tol / distance)), and the run ends where the
// intersection of the cones becomes empty. The next run starts at the last return of this one,
// so the chord between them is covered. False when more than kMaxGapRuns runs are needed.
bool fit_side(const BeamFrame& f, const Side& side, float tol, SideFit& out) {
  out.count = 0;
  out.tolerance = tol;
  std::size_t k = 0;
  while (true) {
    if (out.count == kMaxGapRuns) return false;
    const Point a = f.point(side.at(k));
    Point lo{}, hi{};
    bool cone = false;
    std::size_t m = k + 1;
    for (; m < side.count; ++m) {
      const Point v = minus(f.point(side.at(m)), a);
      const float d = fm::hypot(v.x, v.y);
      if (d <= tol) continue;  // any line through the anchor passes close enough
      const float sn = tol / d, cs = fm::sqrt(1.0f - sn * sn);
      const Point w{v.x / d, v.y / d};
      const Point plo{w.x * cs + w.y * sn, w.y * cs - w.x * sn};  // turned clockwise
      const Point phi{w.x * cs - w.y * sn, w.y * cs + w.x * sn};  // counter-clockwise
      if (!cone) {
        lo = plo;
        hi = phi;
        cone = true;
        continue;
      }
      const Point nlo = cross(lo, plo) > 0.0f ? plo : lo;
      const Point nhi = cross(hi, phi) < 0.0f ? phi : hi;
      if (cross(nlo, nhi) < 0.0f) break;  // no line fits this return too
      lo = nlo;
      hi = nhi;
    }
    const std::size_t last = m - 1;  // returns k..last form the run
    Run& r = out.runs[out.count++];
    if (!cone) {
      r = {a, f.point(side.at(last))};  // all within tol of the anchor
    } else {
      // The segment of the line through the anchor that holds the returns' projections.
      const Point mid{lo.x + hi.x, lo.y + hi.y};
      const float n = fm::hypot(mid.x, mid.y);
      const Point dir{mid.x / n, mid.y / n};
      float t0 = 0.0f, t1 = 0.0f;
      for (std::size_t c = k + 1; c <= last; ++c) {
        const float t = dot(minus(f.point(side.at(c)), a), dir);
        t0 = fm::min(t0, t);
        t1 = fm::max(t1, t);
      }
      r = {{a.x + t0 * dir.x, a.y + t0 * dir.y}, {a.x + t1 * dir.x, a.y + t1 * dir.y}};
    }
    if (last + 1 >= side.count) return true;
    k = last;
  }
}

// Nearest points of segments [a0, a1] and [b0, b1] (they never cross: two obstacles).
struct SegmentPair {
  float d2 = 0.0f;
  Point on_a, on_b;
};

Point foot(Point p, Point a, Point b) {
  const Point e = minus(b, a);
  const float ee = dot(e, e);
  if (ee <= 1.0e-12f) return a;
  const float t = fm::clamp(dot(minus(p, a), e) / ee, 0.0f, 1.0f);
  return {a.x + t * e.x, a.y + t * e.y};
}

// `ra` on the right side, `rb` on the left; ra.b and rb.a are their ends towards the mouth.
// Of pairs equally near (two parallel faces: up to rounding) the one nearest the mouth wins,
// for a passage seen from in front its far end, where the queue is out of it.
SegmentPair nearest_points(Run ra, Run rb) {
  SegmentPair best;
  best.d2 = 1.0e30f;
  auto consider = [&](Point pa, Point pb) {
    const Point d = minus(pa, pb);
    const float d2 = dot(d, d);
    const float w = fm::sqrt(d2) + 1.0e-3f;
    if (w * w < best.d2) best = {d2, pa, pb};
  };
  consider(ra.b, foot(ra.b, rb.a, rb.b));
  consider(foot(rb.a, ra.a, ra.b), rb.a);
  consider(ra.a, foot(ra.a, rb.a, rb.b));
  consider(foot(rb.b, ra.a, ra.b), rb.b);
  return best;
}

// Fits a side, doubling the tolerance (from 1 cm) until kMaxGapRuns runs are enough: noisy
// returns need a wider band than a flat face. False when even kMaxGapTolerance is not enough.
bool fit_side_adaptive(const BeamFrame& f, const Side& side, SideFit& out) {
  for (float tol = kGapFitTolerance; tol <= kMaxGapTolerance; tol *= 2.0f) {
    if (fit_side(f, side, tol, out)) return true;
  }
  return false;
}

// True when every return of obstacles (lo, hi) of `d` lies beyond the line through the mouth
// edges a and b, seen from the sensor: they are seen through the gap, not in it.
bool behind_mouth(const BeamFrame& s, const Detection& d, std::size_t lo, std::size_t hi, Point a,
                  Point b) {
  const Point m = minus(b, a);
  const float sensor_side = cross(m, Point{-a.x, -a.y});
  for (std::size_t k = lo + 1; k < hi; ++k) {
    const Side side = side_of(d.obstacles[k]);
    for (std::size_t c = 0; c < side.count; ++c) {
      const float here = cross(m, minus(s.point(side.at(c)), a));
      if (!(here * sensor_side < 0.0f)) return false;
    }
  }
  return true;
}

// The shortest distance between two sides (the right one clockwise of the left one) and its
// two points. Runs from the facing ends outward; a pair replaces the one kept only if closer
// by more than a millimetre, so that along two parallel walls (every pair equally close up to
// rounding) the nearest points stay at the first pair found, nearest the mouth. False when a
// side needs more than kMaxGapRuns runs even at the widest tolerance.
struct SideDistance {
  float width = 0.0f;
  Point on_right, on_left;
  float tolerance = 0.0f;
};

bool side_distance(const BeamFrame& f, const Side& right, const Side& left, SideDistance& out) {
  SideFit fr, fl;
  if (!fit_side_adaptive(f, right, fr) || !fit_side_adaptive(f, left, fl)) return false;
  SegmentPair best;
  best.d2 = 1.0e30f;
  float where = 1.0e30f;
  for (std::uint8_t a = 0; a < fr.count; ++a) {
    const Run ra = fr.runs[fr.count - 1u - a];
    const Point ca{0.5f * (ra.a.x + ra.b.x), 0.5f * (ra.a.y + ra.b.y)};
    const float ha = 0.5f * fm::hypot(ra.b.x - ra.a.x, ra.b.y - ra.a.y);
    for (std::uint8_t b = 0; b < fl.count; ++b) {
      const Run rb = fl.runs[b];
      const Point cb{0.5f * (rb.a.x + rb.b.x), 0.5f * (rb.a.y + rb.b.y)};
      const float hb = 0.5f * fm::hypot(rb.b.x - rb.a.x, rb.b.y - rb.a.y);
      const float lb = fm::hypot(ca.x - cb.x, ca.y - cb.y) - ha - hb;
      if (lb > 0.0f && lb * lb >= best.d2) continue;
      const SegmentPair sp = nearest_points(ra, rb);
      if (sp.d2 < best.d2) best.d2 = sp.d2;
      const float w = fm::sqrt(sp.d2) + 1.0e-3f;
      if (w * w < where) {
        where = sp.d2;
        out.on_right = sp.on_a;
        out.on_left = sp.on_b;
      }
    }
  }
  out.width = fm::sqrt(best.d2);
  out.tolerance = fm::max(fr.tolerance, fl.tolerance);
  return true;
}

// The gap between obstacle i (right) and obstacle j (left). Each side is the obstacle with
// everything that touches it on its far side (range jumps without a free beam between: one
// surface seen at a grazing angle, or a nearer obstacle in front of a farther one; either
// way no way through), as one polyline of returns, fitted by straight runs. Obstacles seen
// through the gap (between i and j, beyond its mouth) split the way on beyond it: the gap is
// then no wider than the widest space between two of them in a row (a pillar just behind an
// opening leaves two narrow ways, a far wall a wide one).
bool measure_gap(const BeamFrame& f, const Detection& d, std::uint8_t i, std::uint8_t j, Gap& g) {
  std::uint8_t r0 = i;
  while (r0 > 0 && d.obstacles[r0].touches_right) --r0;
  std::uint8_t l1 = j;
  while (l1 + 1u < d.count && d.obstacles[l1 + 1u].touches_right) ++l1;
  const DetectedObstacle& ri = d.obstacles[i];
  const DetectedObstacle& lj = d.obstacles[j];
  // The mouth: the two edge returns that face each other. A gap behind us is none.
  const Point mouth{0.5f * (ri.left_point.x + lj.right_point.x),
                    0.5f * (ri.left_point.y + lj.right_point.y)};
  if (mouth.x <= 0.0f) return false;
  const Side right{d.obstacles[r0].first_beam,
                   (ri.last_beam + kBeams - d.obstacles[r0].first_beam) % kBeams + 1u};
  const Side left{lj.first_beam,
                  (d.obstacles[l1].last_beam + kBeams - lj.first_beam) % kBeams + 1u};
  g.right = i;
  g.left = j;
  g.right_outer_beam = static_cast<std::uint16_t>(right.first);
  g.left_outer_beam = static_cast<std::uint16_t>(left.at(left.count - 1));
  SideDistance sd;
  g.exact = side_distance(f, right, left, sd);
  if (g.exact && j > i + 1) {
    float widest = 0.0f;
    for (std::uint8_t k = i; k < j && g.exact; ++k) {
      SideDistance between;
      g.exact = side_distance(f, side_of(d.obstacles[k]), side_of(d.obstacles[k + 1u]), between);
      widest = fm::max(widest, between.width);
      sd.tolerance = fm::max(sd.tolerance, between.tolerance);
    }
    sd.width = fm::min(sd.width, widest);
  }
  if (!g.exact) {
    // Beyond every bound we have (never seen on a real scan): the mouth, and a width that
    // cannot be wider than the gap.
    g.right_point = ri.left_point;
    g.left_point = lj.right_point;
    g.width_m = 0.0f;
    g.fit_tolerance_m = kMaxGapTolerance;
  } else {
    g.right_point = sd.on_right;
    g.left_point = sd.on_left;
    g.width_m = sd.width;
    g.fit_tolerance_m = sd.tolerance;
  }
  g.centre = {0.5f * (g.right_point.x + g.left_point.x), 0.5f * (g.right_point.y + g.left_point.y)};
  g.bearing_rad = fm::atan2(g.centre.y, g.centre.x);
  g.distance_m = fm::hypot(g.centre.x, g.centre.y);
  return true;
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
  // Nothing in range (open air, most steps of a flight): no obstacle, and no sweep.
  if (start < n) {
    bool any = false;
    for (std::size_t i = start + 1; i < n && !any; ++i) any = hit(i);
    if (!any) return d;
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
    const Point u{fm::cos(bearing), fm::sin(bearing)};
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
  for (std::uint8_t k = 0; k < d.gap_count; ++k) {
    const Gap& g = d.gaps[k];
    if (g.width_m >= safe_dist_m) continue;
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
