#include "firmware/obstacle_detection.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "firmware/avoidance.hpp"
#include "firmware/gap_passage.hpp"
#include "firmware/navigation.hpp"
#include "sim_host/world.hpp"

using namespace swarm;
using namespace swarm::fw;

namespace {

constexpr float kRange = 40.0f;

hal::RangeScan empty_scan() {
  hal::RangeScan s;
  s.range_m.fill(kRange);
  s.max_range_m = kRange;
  s.valid = true;
  return s;
}

std::size_t beam_of(int bearing_deg) {
  return static_cast<std::size_t>(bearing_deg - static_cast<int>(hal::kFirstBeamDeg));
}

// Returns on every beam from `from` to `to` degrees (inclusive) at distance r.
void block(hal::RangeScan& s, int from, int to, float r) {
  for (int b = from; b <= to; ++b) s.range_m[beam_of(b) % hal::kRangeBeams] = r;
}

Detection detect(const hal::RangeScan& s, float safe = 6.0f) {
  return detect_obstacles(s, DetectionParams{0.0f, 3.0f, safe});
}

}  // namespace

TEST(ObstacleDetection, NothingInRange) {
  const Detection d = detect(empty_scan());
  EXPECT_FALSE(d.obs_flag);
  EXPECT_EQ(d.count, 0);
  hal::RangeScan invalid = empty_scan();
  invalid.valid = false;
  block(invalid, -5, 5, 10.0f);
  EXPECT_FALSE(detect(invalid).obs_flag);
}

// The sweep starts at the first beam without a return; the returns before it (beams 0 to
// start - 1, just right of straight behind) are an obstacle too, even with nothing after it
// (found by h/fast4: the open-air check looked only after the first free beam).
TEST(ObstacleDetection, AnObstacleOnlyOnTheFirstBeamsIsSeen) {
  hal::RangeScan s = empty_scan();
  block(s, -180, -176, 8.0f);  // beams 0..4
  const Detection d = detect(s);
  ASSERT_EQ(d.count, 1);
  EXPECT_EQ(d.ahead, 0);  // behind: no threat, ObsFlag stays down
  EXPECT_FALSE(d.obs_flag);
  EXPECT_EQ(d.obstacles[0].first_beam, 0);
  EXPECT_EQ(d.obstacles[0].last_beam, 4);
  EXPECT_FLOAT_EQ(d.obstacles[0].distance_m, 8.0f);
}

TEST(ObstacleDetection, OneObstacleEdgesAndDistance) {
  hal::RangeScan s = empty_scan();
  block(s, 10, 30, 20.0f);
  s.range_m[beam_of(20)] = 18.0f;
  const Detection d = detect(s);
  ASSERT_TRUE(d.obs_flag);
  EXPECT_EQ(d.count, 1);
  EXPECT_EQ(d.ahead, 1);
  EXPECT_FALSE(d.has_gap);
  EXPECT_NEAR(d.obstacles[0].right_edge_rad, 10.0f * 0.0174533f, 1e-5);
  EXPECT_NEAR(d.obstacles[0].left_edge_rad, 30.0f * 0.0174533f, 1e-5);
  EXPECT_FLOAT_EQ(d.nearest_m, 18.0f);
  EXPECT_NEAR(d.obs_ang_rad, 20.0f * 0.0174533f, 1e-5);
  EXPECT_EQ(reshape_and_avoidance(d, 0.0f, 6.0f).reshape_case, can::ReshapeCase::SingleObstacle);
}

TEST(ObstacleDetection, TwoObstaclesGapStraightAhead) {
  hal::RangeScan s = empty_scan();
  block(s, -40, -10, 20.0f);
  block(s, 10, 40, 20.0f);
  const Detection d = detect(s);
  ASSERT_EQ(d.count, 2);
  EXPECT_EQ(d.ahead, 2);
  ASSERT_TRUE(d.has_gap);
  EXPECT_NEAR(d.gap.width_m, 2.0 * 20.0 * std::sin(10.0 * M_PI / 180.0), 1e-3);
  EXPECT_NEAR(d.gap.bearing_rad, 0.0f, 1e-5);
  EXPECT_NEAR(d.obs_ang_rad, 0.0f, 1e-5);
  const ReshapeDecision r = reshape_and_avoidance(d, 0.5f, 6.0f);
  EXPECT_EQ(r.reshape_case, can::ReshapeCase::Gap);
  EXPECT_EQ(r.merge, can::Merge::LeftIntoRight);  // aligned: the paper's hard-coded priority
  EXPECT_NEAR(r.heading_rad, 0.5f, 1e-5);
  // The same gap is too narrow for a larger Safe_dist: treated as one obstacle.
  EXPECT_EQ(reshape_and_avoidance(detect(s, 8.0f), 0.0f, 8.0f).reshape_case,
            can::ReshapeCase::NarrowGap);
}

TEST(ObstacleDetection, GapSidesGiveObsAngSignAndMergeDirection) {
  hal::RangeScan right = empty_scan();  // gap centred at -15 degrees
  block(right, -60, -25, 20.0f);
  block(right, -5, 30, 20.0f);
  const Detection dr = detect(right);
  ASSERT_TRUE(dr.has_gap);
  EXPECT_LT(dr.obs_ang_rad, 0.0f);
  EXPECT_EQ(reshape_and_avoidance(dr, 0.0f, 6.0f).merge, can::Merge::LeftIntoRight);

  hal::RangeScan left = empty_scan();  // mirrored: gap at +15 degrees
  block(left, 25, 60, 20.0f);
  block(left, -30, 5, 20.0f);
  const Detection dl = detect(left);
  ASSERT_TRUE(dl.has_gap);
  EXPECT_GT(dl.obs_ang_rad, 0.0f);
  EXPECT_EQ(reshape_and_avoidance(dl, 0.0f, 6.0f).merge, can::Merge::RightIntoLeft);
}

TEST(ObstacleDetection, DepthJumpSplitsOverlappingObstacles) {
  hal::RangeScan s = empty_scan();
  block(s, -20, 0, 10.0f);
  block(s, 1, 20, 30.0f);
  EXPECT_EQ(detect(s).count, 2);
}

TEST(ObstacleDetection, ObstacleBehindWrapsAroundAndIsNotAhead) {
  hal::RangeScan s = empty_scan();
  block(s, 170, 179, 15.0f);
  block(s, -180, -170, 15.0f);
  const Detection d = detect(s);
  ASSERT_EQ(d.count, 1);
  EXPECT_EQ(d.ahead, 0);
  EXPECT_FALSE(d.obs_flag);  // behind us: no threat, no reshaping
  EXPECT_EQ(reshape_and_avoidance(d, 0.0f, 6.0f).reshape_case, can::ReshapeCase::None);
}

TEST(ObstacleDetection, SurroundedIsOneObstacle) {
  hal::RangeScan s = empty_scan();
  s.range_m.fill(5.0f);
  const Detection d = detect(s);
  EXPECT_EQ(d.count, 1);
  EXPECT_FLOAT_EQ(d.nearest_m, 5.0f);
}

TEST(ObstacleDetection, MoreSegmentsThanCapacityAreCountedAsTruncated) {
  hal::RangeScan s = empty_scan();
  for (int i = 0; i < 12; ++i) block(s, -170 + 20 * i, -165 + 20 * i, 10.0f);
  const Detection d = detect(s);
  EXPECT_EQ(d.count, kMaxObstacles);
  EXPECT_TRUE(d.truncated);
}

// --- Gap width against an independent oracle ---------------------------------------------
//
// The scans are ray-cast by the simulator's world (sim_host: exact ray/segment intersection in
// double precision) from obstacle polygons; the true gap is the exact distance between the two
// polygons (every vertex against every edge), computed here from the polygons alone. The bound
// checked is the one derived in docs/ALGORITHM.md ("Gap width"): the measured width is never
// below the true one by more than twice the fit tolerance (1 cm on noise-free returns), and
// above it by at most e(c_R) + e(c_L) (plus the same tolerance), where for each side's nearest
// point c at range rho, on a face (or at the end of one) seen at incidence alpha (the angle
// between the beam and the face's normal):
//
//     e(c) = rho * sin(dtheta) / cos(alpha + dtheta),   dtheta = the beam spacing (1 degree).
//
// The tests use only Detection::gap and the obstacles' edges, so they also run against the
// detection before the width was measured this way (where they fail: errors of metres).

namespace {

using swarm::sim::Vec2;
using Polygon = std::vector<Vec2>;

constexpr double kDegToRad = M_PI / 180.0;
const double kBeamStep = static_cast<double>(hal::kBeamStepDeg) * kDegToRad;
constexpr double kFitSlack = 2.0 * 0.01 + 2e-3;  // twice the 1 cm fit tolerance, and rounding

Polygon rect(double x0, double y0, double x1, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

// The polygon turned by `deg` about `c`.
Polygon turned(const Polygon& p, Vec2 c, double deg) {
  const double cs = std::cos(deg * kDegToRad), sn = std::sin(deg * kDegToRad);
  Polygon out;
  for (const Vec2& v : p) {
    const Vec2 d = v - c;
    out.push_back(Vec2{c.x + cs * d.x - sn * d.y, c.y + sn * d.x + cs * d.y});
  }
  return out;
}

swarm::sim::Scenario world_of(const std::vector<Polygon>& polys, double range_m) {
  swarm::sim::Scenario s;
  s.agents = 1;
  s.sensor_range_m = range_m;
  for (const Polygon& p : polys) s.obstacles.push_back({"", p});
  return s;
}

struct SensedWorld {
  swarm::sim::World world;
  double range;
  SensedWorld(const std::vector<Polygon>& polys, double range_m)
      : world(world_of(polys, range_m)), range(range_m) {}
  // What a sensor at `at` with this heading reads (the world's own beam directions).
  hal::RangeScan scan(Vec2 at, double heading) const {
    hal::RangeScan s;
    for (std::size_t j = 0; j < hal::kRangeBeams; ++j) {
      s.range_m[j] = static_cast<float>(
          world.cast_ray(at, swarm::sim::World::beam_bearing_rad(heading, j), range));
    }
    s.max_range_m = static_cast<float>(range);
    s.valid = true;
    return s;
  }
};

Vec2 nearest_on_segment(Vec2 p, Vec2 a, Vec2 b) {
  const Vec2 e = b - a;
  const double len2 = swarm::sim::dot(e, e);
  const double t = len2 > 0.0 ? std::clamp(swarm::sim::dot(p - a, e) / len2, 0.0, 1.0) : 0.0;
  return a + t * e;
}

double distance_to_polygon(Vec2 p, const Polygon& poly) {
  double best = 1e300;
  for (std::size_t k = 0; k < poly.size(); ++k) {
    best = std::min(best, swarm::sim::distance_to_segment(p, poly[k], poly[(k + 1) % poly.size()]));
  }
  return swarm::sim::inside_polygon(p, poly) ? 0.0 : best;
}

// A nearest pair of two disjoint polygons: a vertex of one and its nearest point on an edge of
// the other (the distance between two disjoint polygons is always attained so).
struct NearPair {
  Vec2 on_right, on_left;
  double distance = 0.0;
};

// Every such pair within 1e-9 m of the distance between the polygons.
std::vector<NearPair> nearest_pairs(const Polygon& r, const Polygon& l) {
  std::vector<NearPair> all;
  auto scan_pairs = [&](const Polygon& vs, const Polygon& es, bool vs_is_right) {
    for (const Vec2& v : vs) {
      for (std::size_t k = 0; k < es.size(); ++k) {
        const Vec2 f = nearest_on_segment(v, es[k], es[(k + 1) % es.size()]);
        const double d = swarm::sim::distance(v, f);
        all.push_back(vs_is_right ? NearPair{v, f, d} : NearPair{f, v, d});
      }
    }
  };
  scan_pairs(r, l, true);
  scan_pairs(l, r, false);
  double best = 1e300;
  for (const NearPair& p : all) best = std::min(best, p.distance);
  std::vector<NearPair> out;
  for (const NearPair& p : all) {
    if (p.distance <= best + 1e-9) out.push_back(p);
  }
  return out;
}

// e(c) of the bound for the polygon point c seen from `o`, or a negative value where the
// derivation does not apply: c hidden or out of range, or every face at c seen at more than
// 75 degrees (grazing) or from behind.
double edge_bound(const SensedWorld& w, const Polygon& poly, Vec2 c, Vec2 o) {
  const Vec2 v = c - o;
  const double rho = swarm::sim::norm(v);
  if (rho >= 0.999 * w.range) return -1.0;
  if (w.world.cast_ray(o, std::atan2(v.y, v.x), w.range) < rho - 1e-6) return -1.0;  // hidden
  double best_alpha = 10.0;
  const double area = swarm::sim::twice_signed_area(poly);
  for (std::size_t k = 0; k < poly.size(); ++k) {
    const Vec2 a = poly[k], b = poly[(k + 1) % poly.size()];
    if (swarm::sim::distance_to_segment(c, a, b) > 1e-9) continue;
    const Vec2 e = b - a;
    const Vec2 n = area > 0.0 ? Vec2{e.y, -e.x} : Vec2{-e.y, e.x};  // outward
    const double facing = -swarm::sim::dot(n, v);                   // > 0: turned to the sensor
    if (facing <= 0.0) continue;
    best_alpha =
        std::min(best_alpha, std::acos(std::min(1.0, facing / (swarm::sim::norm(n) * rho))));
  }
  if (best_alpha + kBeamStep >= 75.0 * kDegToRad) return -1.0;
  return rho * std::sin(kBeamStep) / std::cos(best_alpha + kBeamStep);
}

// Two blocks `depth` deep and 30 m wide leaving a gap `w` wide at the origin, passage along
// +x; the left block `stagger` farther on; both turned by `turn_deg` about their gap-side
// front corner, opposite ways (a funnel for turn_deg > 0, a flare for < 0).
struct GapPair {
  Polygon right, left;
};
GapPair blocks(double w, double depth, double stagger, double turn_deg) {
  return {turned(rect(0.0, -w / 2 - 30.0, depth, -w / 2), {0.0, -w / 2}, turn_deg),
          turned(rect(stagger, w / 2, stagger + depth, w / 2 + 30.0), {stagger, w / 2}, -turn_deg)};
}

// The detected gap between the two polygons: its two points lie on or inside them (up to the
// fit tolerance).
const Gap* gap_between(const Detection& d, const GapPair& c, Vec2 o, double heading) {
  if (!d.has_gap) return nullptr;
  const double cs = std::cos(heading), sn = std::sin(heading);
  auto world = [&](Point p) {
    const double x = static_cast<double>(p.x), y = static_cast<double>(p.y);
    return Vec2{o.x + cs * x - sn * y, o.y + sn * x + cs * y};
  };
  const bool on = distance_to_polygon(world(d.gap.right_point), c.right) < kFitSlack &&
                  distance_to_polygon(world(d.gap.left_point), c.left) < kFitSlack;
  return on ? &d.gap : nullptr;
}

struct RangeStats {
  int covered = 0;
  double max_error = 0.0, max_bound = 0.0, max_ratio = 0.0;
  double max_error_near_axis = 0.0;  // approaching within 20 degrees of the gap's axis
  std::string worst;
};

struct SweepStats {
  std::map<int, RangeStats> by_distance;  // the same, per distance of the view
  int covered = 0;                        // scans whose gap the bound covers
  int lower_only = 0;      // nearest points hidden or grazing: "never narrower" checked only
  int undetected = 0;      // no gap between the two (not see-through from there, or behind)
  double max_error = 0.0;  // measured - true
  double max_ratio = 0.0;  // (measured - true) / bound
  double min_error = 0.0;  // most negative measured - true
  double max_bound = 0.0;
};

struct View {
  double distance, approach_deg, heading_offset_deg;
};

// One scan of `c` from `v` (distance from the gap's centre, angle of approach from its axis,
// heading off the bearing to the centre), checked against the oracle; a view from inside an
// obstacle is skipped.
void check_view(const GapPair& c, const View& v, bool see_through_head_on, SweepStats& st,
                const std::string& what) {
  for (const Vec2& p : c.right) {
    if (distance_to_polygon(p, c.left) == 0.0) return;  // a funnel closed at its far end
  }
  const SensedWorld w({c.right, c.left}, 40.0);
  const double a = (180.0 + v.approach_deg) * kDegToRad;
  const Vec2 o{v.distance * std::cos(a), v.distance * std::sin(a)};
  if (w.world.clearance(o) < 0.5) return;
  const double heading = std::atan2(-o.y, -o.x) + v.heading_offset_deg * kDegToRad;
  const Detection d = detect(w.scan(o, heading));
  const std::vector<NearPair> truth = nearest_pairs(c.right, c.left);
  const double true_w = truth.front().distance;
  const Gap* g = gap_between(d, c, o, heading);
  if (g == nullptr) {
    ++st.undetected;
    // Straight at it from in front, where one sees through it, the gap must be seen.
    EXPECT_FALSE(see_through_head_on && v.approach_deg == 0.0 && v.distance >= 8.0 &&
                 v.distance <= 30.0)
        << what << ": no gap seen";
    return;
  }
  const double measured = static_cast<double>(g->width_m);
  const double err = measured - true_w;
  st.min_error = std::min(st.min_error, err);
  EXPECT_GE(err, -kFitSlack) << what << ": measured " << measured << " below the true " << true_w;
  // Never a gap refused that is at least Safe_dist wide (up to the fit tolerance).
  EXPECT_EQ(reshape_and_avoidance(d, 0.0f, static_cast<float>(true_w - kFitSlack)).reshape_case,
            can::ReshapeCase::Gap)
      << what;
  double bound = -1.0;
  for (const NearPair& p : truth) {
    const double er = edge_bound(w, c.right, p.on_right, o);
    const double el = edge_bound(w, c.left, p.on_left, o);
    if (er >= 0.0 && el >= 0.0) bound = bound < 0.0 ? er + el : std::min(bound, er + el);
  }
  if (bound < 0.0) {
    ++st.lower_only;
    return;
  }
  ++st.covered;
  RangeStats& r = st.by_distance[static_cast<int>(v.distance)];
  ++r.covered;
  if (err > r.max_error) r.worst = what;
  r.max_error = std::max(r.max_error, err);
  r.max_bound = std::max(r.max_bound, bound);
  r.max_ratio = std::max(r.max_ratio, err / bound);
  if (std::abs(v.approach_deg) <= 20.0)
    r.max_error_near_axis = std::max(r.max_error_near_axis, err);
  st.max_error = std::max(st.max_error, err);
  st.max_ratio = std::max(st.max_ratio, err / bound);
  st.max_bound = std::max(st.max_bound, bound);
  EXPECT_LE(err, bound + kFitSlack)
      << what << ": measured " << measured << ", true " << true_w << ", bound " << bound;
  // Case 2 whenever the gap is narrower than Safe_dist by more than the bound.
  const auto safe = static_cast<float>(true_w + bound + kFitSlack + 1e-3);
  EXPECT_NE(reshape_and_avoidance(d, 0.0f, safe).reshape_case, can::ReshapeCase::Gap) << what;
}

std::string describe(const char* shape, double w, const View& v) {
  char b[160];
  std::snprintf(b, sizeof b, "%s %.1f m wide, seen from %.0f m at %.0f deg (heading %+.2f deg)",
                shape, w, v.distance, v.approach_deg, v.heading_offset_deg);
  return b;
}

}  // namespace

// Widths 2 to 20 m; blocks and walls, aligned, staggered, offset, narrowing and widening
// passages; from 4 to 38 m; approaching at -60 to 50 degrees off the axis; the beams' phase
// against the corners varied by a fraction of a beam.
TEST(GapWidth, WithinTheStatedBoundOfTheTrueWidthOverASweep) {
  SweepStats st;
  const double widths[] = {2.0, 2.5, 3.0, 4.0,  5.0,  5.5,  5.9,  6.0,  6.5,
                           7.0, 8.0, 9.0, 10.0, 12.0, 14.0, 16.0, 18.0, 20.0};
  struct Shape {
    const char* name;
    double depth, stagger, turn;
  };
  const Shape shapes[] = {{"blocks", 10.0, 0.0, 0.0},    {"walls", 1.0, 0.0, 0.0},
                          {"staggered", 10.0, 5.0, 0.0}, {"offset", 4.0, 12.0, 0.0},
                          {"funnel", 10.0, 0.0, 12.0},   {"flare", 10.0, 0.0, -12.0}};
  for (const Shape& sh : shapes) {
    for (double w : widths) {
      const GapPair c = blocks(w, sh.depth, sh.stagger, sh.turn);
      for (double dist : {4.0, 8.0, 12.0, 16.0, 22.0, 30.0, 38.0}) {
        for (double ang : {-60.0, -40.0, -20.0, 0.0, 10.0, 30.0, 50.0}) {
          for (double off : {0.0, 0.37, -0.71}) {
            const View v{dist, ang, off};
            check_view(c, v, sh.stagger == 0.0 && sh.turn <= 0.0, st, describe(sh.name, w, v));
          }
        }
      }
    }
  }
  std::printf(
      "gap width sweep: %d scans within the bound (largest bound %.3f m), %d checked for "
      "'never narrower' only, %d without the gap; max error %.3f m, max error/bound %.3f, "
      "min error %.4f m\n",
      st.covered, st.max_bound, st.lower_only, st.undetected, st.max_error, st.max_ratio,
      st.min_error);
  std::printf(
      "  from | scans | max error | within 20 deg of the axis | max bound | max error/bound | "
      "worst\n");
  for (const auto& [dist, r] : st.by_distance) {
    std::printf("  %2d m | %5d | %7.3f m | %7.3f m | %7.3f m | %5.3f | %s\n", dist, r.covered,
                r.max_error, r.max_error_near_axis, r.max_bound, r.max_ratio, r.worst.c_str());
  }
  EXPECT_GT(st.covered, 5000);
}

namespace {

// A wall across x = `x` (thickness 1 m, from y = -60 to 60) with an opening `w` wide at `yc`.
std::vector<Polygon> wall_with_opening(double x, double yc, double w) {
  return {rect(x, yc + w / 2, x + 1.0, 60.0), rect(x, -60.0, x + 1.0, yc - w / 2)};
}

Detection detect_from(const std::vector<Polygon>& polys, Vec2 at, double heading, float safe,
                      hal::RangeScan* out = nullptr) {
  const SensedWorld w(polys, 40.0);
  const hal::RangeScan s = w.scan(at, heading);
  if (out != nullptr) *out = s;
  return detect(s, safe);
}

}  // namespace

// Case 2 treats the two as one: after close_narrow_gaps no beam reaches into a gap narrower
// than Safe_dist (every beam towards it ends at the front of the two blocks), and avoidance
// no longer finds the straight way through; a gap wide enough is left as it is.
TEST(GapWidth, ANarrowGapIsClosedForAvoidanceAWideOneIsNot) {
  for (double w : {3.0, 5.0, 5.8}) {
    const GapPair c = blocks(w, 10.0, 0.0, 0.0);
    hal::RangeScan s;
    const double dist = 5.0;  // avoidance looks 6 m ahead
    const Detection d = detect_from({c.right, c.left}, {-dist, 0.0}, 0.0, 6.0f, &s);
    ASSERT_TRUE(d.has_gap) << w;
    EXPECT_NEAR(d.gap.width_m, w, 0.05) << w;
    EXPECT_EQ(reshape_and_avoidance(d, 0.0f, 6.0f).reshape_case, can::ReshapeCase::NarrowGap);
    AvoidState st;
    const AvoidResult open = avoid_obstacles(s, 0.0f, {1.5f, 0.0f}, AvoidParams{}, st);
    if (w >= 4.5) {
      EXPECT_FALSE(open.active) << w << ": the corridor fits through the gap itself";
    }
    close_narrow_gaps(s, d, 6.0f);
    for (std::size_t j = 0; j < hal::kRangeBeams; ++j) {
      const double b = swarm::sim::World::beam_bearing_rad(0.0, j);
      if (std::abs(b) > 60.0 * kDegToRad) continue;
      const double to_front = dist / std::cos(b);  // the blocks' front, x = 0
      if (std::abs(dist * std::tan(b)) < 30.0 + w / 2) {
        EXPECT_LE(s.range_m[j], to_front + 1e-3) << w << " m gap, beam at " << b / kDegToRad;
      }
    }
    AvoidState st2;
    const AvoidResult closed = avoid_obstacles(s, 0.0f, {1.5f, 0.0f}, AvoidParams{}, st2);
    EXPECT_TRUE(closed.active) << w << ": avoidance still goes straight into the gap";
  }
  const GapPair wide = blocks(8.0, 10.0, 0.0, 0.0);
  hal::RangeScan s;
  const Detection d = detect_from({wide.right, wide.left}, {-5.0, 0.0}, 0.0, 6.0f, &s);
  const hal::RangeScan before = s;
  close_narrow_gaps(s, d, 6.0f);
  EXPECT_EQ(s.range_m, before.range_m);
}

// An agent already inside a passage narrower than Safe_dist (however it came there: fault
// campaign scene 907's follower, in a 5.6 m passage in a 17 m deep wall, was shut in by the
// passage's far end closed before it and hovered there for 415 s) is not shut in: the gap whose
// two sides it stands between stays open, whatever its heading, and avoidance finds the way
// on along the passage. Seen from in front of its mouth the same gap is still closed.
TEST(GapWidth, APassageWeStandInsideIsLeftOpen) {
  for (double w : {4.6, 5.0, 5.8}) {
    const GapPair c = blocks(w, 17.0, 0.0, 0.0);
    int narrow_seen = 0;
    for (double heading : {0.0, 0.15, -0.3, 1.2, 2.6}) {
      hal::RangeScan s;
      const Detection d = detect_from({c.right, c.left}, {8.0, 0.2}, heading, 6.0f, &s);
      for (std::uint8_t k = 0; k < d.gap_count; ++k) narrow_seen += d.gaps[k].width_m < 6.0f;
      const hal::RangeScan before = s;
      close_narrow_gaps(s, d, 6.0f);
      EXPECT_EQ(s.range_m, before.range_m) << w << " m passage, heading " << heading;
      const float h = static_cast<float>(heading);
      const Point along{1.5f, 0.0f};  // the way on, world frame: out through the far end
      AvoidState st;
      const AvoidResult a = avoid_obstacles(s, h, along, AvoidParams{}, st);
      EXPECT_FALSE(a.blocked) << w << " m passage, heading " << heading;
      EXPECT_GT(a.velocity.x, 1.0f) << w << " m passage, heading " << heading;
    }
    EXPECT_GT(narrow_seen, 0) << w << ": no narrow gap seen from inside: the rule is not tried";
    hal::RangeScan s;
    const Detection d = detect_from({c.right, c.left}, {-2.5, 0.0}, 0.0, 6.0f, &s);
    ASSERT_TRUE(d.has_gap) << w;
    const hal::RangeScan before = s;
    close_narrow_gaps(s, d, 6.0f);
    EXPECT_NE(s.range_m, before.range_m) << w << ": 2.5 m before the mouth it is still closed";
  }
}

// The passage the leader is in (or reports to its queue) is committed: close_narrow_gaps leaves
// it open whatever this look reads; the narrow gaps beside it are still closed.
TEST(GapWidth, ACommittedGapIsLeftOpen) {
  const GapPair c = blocks(5.0, 10.0, 0.0, 0.0);
  hal::RangeScan s;
  Detection d = detect_from({c.right, c.left}, {-5.0, 0.0}, 0.0, 6.0f, &s);
  ASSERT_TRUE(d.has_gap);
  ASSERT_LT(d.gap.width_m, 6.0f);
  for (std::uint8_t k = 0; k < d.gap_count; ++k) d.gaps[k].committed = true;
  const hal::RangeScan before = s;
  close_narrow_gaps(s, d, 6.0f);
  EXPECT_EQ(s.range_m, before.range_m);
  for (std::uint8_t k = 0; k < d.gap_count; ++k) d.gaps[k].committed = false;
  close_narrow_gaps(s, d, 6.0f);
  EXPECT_NE(s.range_m, before.range_m);
}

// A follower marks as committed only the gap of its own scan that is the passage the leader
// reports (its centre beside that gap's axis, within same_gap_along_m along it), not a narrow
// slot 10 m beside it (narrow_beside_wide) nor a gap in a wall 40 m further on.
TEST(GapWidth, AFollowerCommitsOnlyToTheReportedPassage) {
  std::vector<Polygon> walls = {rect(0.0, 3.5, 1.0, 8.0), rect(0.0, -30.0, 1.0, -3.5),
                                rect(0.0, 13.5, 1.0, 40.0)};  // 7 m at y = 0, 5.5 m at 10.75
  const AgentConfig cfg;
  hal::LocalizationFix fix;
  fix.x_m = -12.0f;
  fix.valid = true;
  const Detection seen = detect_from(walls, {-12.0, 0.0}, 0.0, 6.0f);
  ASSERT_EQ(seen.gap_count, 2);
  auto committed = [&](Point reported) {
    Detection d = seen;
    mark_reported_passage(d, reported, fix, cfg);
    std::string out;
    for (std::uint8_t k = 0; k < d.gap_count; ++k) {
      out += d.gaps[k].width_m < 6.0f ? (d.gaps[k].committed ? "S" : "s")
                                      : (d.gaps[k].committed ? "W" : "w");
    }
    return out;
  };
  EXPECT_EQ(committed({0.5f, 0.0f}), "Ws");  // the wide way, seen from its middle
  EXPECT_EQ(committed({1.0f, 0.5f}), "Ws");  // the leader just through it
  EXPECT_EQ(committed({0.5f, 10.75f}), "wS");
  EXPECT_EQ(committed({45.0f, 0.0f}), "ws");  // another wall's gap further on
}

// Gaps in close succession are one episode, and the leader reports the next gap as soon as it
// has latched it. A follower still in the first passage (here its mouth, read 5 m: narrower
// than Safe_dist) keeps it committed: every passage reported in the episode is, not only the
// one named last (fault campaign scenes 46 and 498: the rear of the queue closed the first
// passage round itself and hovered in it to the end).
TEST(GapWidth, AFollowerKeepsEveryPassageOfTheEpisodeCommitted) {
  const GapPair c = blocks(5.0, 10.0, 0.0, 0.0);
  const AgentConfig cfg;
  hal::LocalizationFix fix;
  fix.x_m = -3.0f;
  fix.valid = true;
  hal::RangeScan scan;
  const Detection seen = detect_from({c.right, c.left}, {-3.0, 0.0}, 0.0, 6.0f, &scan);
  ASSERT_TRUE(seen.has_gap);
  ASSERT_LT(seen.gap.width_m, 6.0f);
  auto any_committed = [](const Detection& d) {
    for (std::uint8_t k = 0; k < d.gap_count; ++k) {
      if (d.gaps[k].committed) return true;
    }
    return false;
  };
  ReportedPassages reported;
  reported.note({5.0f, 0.0f}, cfg);  // the first passage, as the leader latched it
  reported.note({9.5f, 0.3f}, cfg);  // the same one, its centre moved as it looked closer
  EXPECT_EQ(reported.count, 1);
  reported.note({45.0f, 0.0f}, cfg);  // the next wall's gap, in the same episode
  EXPECT_EQ(reported.count, 2);

  Detection last_only = seen;
  mark_reported_passage(last_only, {45.0f, 0.0f}, fix, cfg);
  EXPECT_FALSE(any_committed(last_only)) << "the gap named last is not the one we are in";
  Detection d = seen;
  reported.mark(d, fix, cfg);
  EXPECT_TRUE(any_committed(d));
  hal::RangeScan kept = scan;
  close_narrow_gaps(kept, d, 6.0f);
  EXPECT_EQ(kept.range_m, scan.range_m) << "the passage we are in was closed round us";

  reported.clear();  // the episode is over
  Detection after = seen;
  reported.mark(after, fix, cfg);
  EXPECT_FALSE(any_committed(after));

  for (int i = 0; i < 5; ++i) reported.note({40.0f * static_cast<float>(i), 0.0f}, cfg);
  EXPECT_EQ(reported.count, ReportedPassages::kCapacity);
  EXPECT_EQ(reported.overwritten, 1u) << "the oldest goes, counted";
}

// A passage 8 m wide and 20 m deep (x = 0 to 20) with a 2 m block in it at x = 13 to 17 (a
// crashed vehicle's held disc, as the fault campaign's successors met it): two ways 3 m wide
// beside it, narrower than the avoidance corridor (4 m) and than Safe_dist.
std::vector<Polygon> blocked_passage() {
  return {rect(0.0, -35.0, 20.0, -4.0), rect(0.0, 4.0, 20.0, 35.0), rect(13.0, -1.0, 17.0, 1.0)};
}

// A dead end: the way on closed and the walls beside us, nothing free within 150 degrees.
// An agent that may turn back (the leader) leaves it the way it came; one that may not hovers.
// Out at the mouth the dead end is remembered: the way back in is not free although its
// first 6 m are, so the leader does not dither in and out of it; without the memory it is.
TEST(Avoidance, TheLeaderLeavesADeadEndTheWayItCameAndDoesNotGoBackIn) {
  hal::RangeScan inside;  // the ways beside the block (3 m) are narrower than the corridor
  detect_from(blocked_passage(), {9.0, 0.0}, 0.0, 6.0f, &inside);
  const Point forward{1.6f, 0.0f};
  AvoidState follower;
  EXPECT_TRUE(avoid_obstacles(inside, 0.0f, forward, AvoidParams{}, follower).blocked);
  AvoidParams leader;
  leader.may_turn_back = true;
  AvoidState st;
  const AvoidResult back =
      avoid_obstacles(inside, 0.0f, forward, leader, st, nullptr, 0, Point{9.0f, 0.0f});
  EXPECT_FALSE(back.blocked);
  EXPECT_LT(back.velocity.x, -1.5f);
  EXPECT_TRUE(st.dead_end);

  hal::RangeScan mouth;  // backed out to 3 m before the mouth
  detect_from(blocked_passage(), {-3.0, 0.0}, 0.0, 6.0f, &mouth);
  AvoidState fresh;
  const AvoidResult again =
      avoid_obstacles(mouth, 0.0f, forward, leader, fresh, nullptr, 0, Point{-3.0f, 0.0f});
  EXPECT_GT(again.velocity.x, 1.5f)
      << "the first 6 m ahead are free: without the memory it goes in";
  const AvoidResult out =
      avoid_obstacles(mouth, 0.0f, forward, leader, st, nullptr, 0, Point{-3.0f, 0.0f});
  EXPECT_TRUE(out.active);
  EXPECT_LT(out.velocity.x, 0.5f) << "back into the dead end";
  EXPECT_TRUE(st.dead_end);
}

// A farther wall seen through the opening of a nearer one does not hide the opening, and it
// does not narrow it either; a pillar just behind an opening leaves two ways too narrow.
TEST(GapWidth, WhatIsSeenThroughAGapBehindItsMouth) {
  std::vector<Polygon> two = wall_with_opening(0.0, 5.0, 8.0);
  for (const Polygon& p : wall_with_opening(30.0, -5.0, 8.0)) two.push_back(p);
  for (double x : {-25.0, -15.0, -8.0}) {
    const Detection d = detect_from(two, {x, 0.0}, 0.0, 6.0f);
    ASSERT_TRUE(d.has_gap) << x;
    EXPECT_NEAR(d.gap.width_m, 8.0, 0.5) << x;
    EXPECT_NEAR(d.gap.centre.y, 5.0f, 1.0f) << x;
    EXPECT_NEAR(d.gap.centre.x, static_cast<float>(-x), 2.0f) << x;
    EXPECT_EQ(reshape_and_avoidance(d, 0.0f, 6.0f).reshape_case, can::ReshapeCase::Gap) << x;
  }
  std::vector<Polygon> pillar = wall_with_opening(0.0, 0.0, 8.0);
  pillar.push_back(rect(3.0, -1.0, 5.0, 1.0));  // 3 m either side of it
  for (double x : {-25.0, -15.0, -8.0}) {
    const Detection d = detect_from(pillar, {x, 0.0}, 0.0, 6.0f);
    EXPECT_NE(reshape_and_avoidance(d, 0.0f, 6.0f).reshape_case, can::ReshapeCase::Gap) << x;
  }
}

// Range noise: the fit tolerance widens (doubling from 1 cm) so that a face stays a few runs,
// and the width stays within the bound plus twice the tolerance used.
TEST(GapWidth, NoisyReturnsWidenTheFitTolerance) {
  const GapPair c = blocks(8.0, 10.0, 0.0, 0.0);
  const SensedWorld w({c.right, c.left}, 40.0);
  std::mt19937 rng(7);
  for (double sigma : {0.0, 0.05, 0.1, 0.3}) {
    std::normal_distribution<float> noise(0.0f, static_cast<float>(sigma));
    float worst = 0.0f, largest_tol = 0.0f;
    for (int k = 0; k < 50; ++k) {
      hal::RangeScan s = w.scan({-15.0, 2.0}, 0.0);
      for (float& r : s.range_m) {
        if (r < s.max_range_m) r = std::clamp(r + noise(rng), 0.0f, s.max_range_m);
      }
      const Detection d = detect(s);
      ASSERT_TRUE(d.has_gap);
      EXPECT_TRUE(d.gap.exact);
      largest_tol = std::max(largest_tol, d.gap.fit_tolerance_m);
      worst = std::max(worst, std::abs(d.gap.width_m - 8.0f) - 2.0f * d.gap.fit_tolerance_m);
    }
    // Within twice the tolerance used (and a little more: 50 noisy scans, not a proof).
    EXPECT_LE(worst, 0.1f) << sigma;
    if (sigma == 0.0) {
      EXPECT_FLOAT_EQ(largest_tol, kGapFitTolerance);
    }
    if (sigma >= 0.1) {
      EXPECT_GT(largest_tol, kGapFitTolerance);
    }
    std::printf("range noise %.2f m: fit tolerance up to %.2f m, width error beyond it %.3f m\n",
                sigma, static_cast<double>(largest_tol), static_cast<double>(worst));
  }
}
