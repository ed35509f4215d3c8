#include "gap_width.hpp"

namespace swarm::fw::beams {
namespace {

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

}  // namespace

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

namespace {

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

}  // namespace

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

}  // namespace swarm::fw::beams
