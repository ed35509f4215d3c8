// The safety layer's linear program against an independent oracle: the optimum of
// "closest to the preferred velocity, within the speed disc and every half-plane" lies at the
// preferred velocity, on one boundary (a line or the circle) or where two boundaries meet, so
// enumerating every such candidate in double precision finds it exactly. For infeasible sets,
// the smallest achievable worst violation of the soft constraints is found by bisection on
// that same feasibility test.
#include "firmware/safe_velocity.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace {

using swarm::fw::closing_speed_limit;
using swarm::fw::HalfPlane;
using swarm::fw::Point;
using swarm::fw::VelocityConstraints;

struct P {
  double x, y;
};
struct Line {
  double nx, ny, b;
};

bool inside(const std::vector<Line>& lines, double radius, P u, double tol) {
  if (std::hypot(u.x, u.y) > radius + tol) return false;
  for (const Line& l : lines) {
    if (u.x * l.nx + u.y * l.ny - l.b > tol) return false;
  }
  return true;
}

// Every point where the optimum can be, feasible ones only; the nearest to `pref`.
bool brute_force(const std::vector<Line>& lines, double radius, P pref, P& best) {
  std::vector<P> cand;
  cand.push_back(pref);
  const double len = std::hypot(pref.x, pref.y);
  if (len > 0) cand.push_back({pref.x * radius / len, pref.y * radius / len});
  for (const Line& l : lines) {
    const double t = pref.x * l.nx + pref.y * l.ny - l.b;
    cand.push_back({pref.x - t * l.nx, pref.y - t * l.ny});  // projection onto the line
    const double h = radius * radius - l.b * l.b;            // the line meets the circle
    if (h >= 0) {
      const double s = std::sqrt(h);
      cand.push_back({l.nx * l.b - l.ny * s, l.ny * l.b + l.nx * s});
      cand.push_back({l.nx * l.b + l.ny * s, l.ny * l.b - l.nx * s});
    }
  }
  for (std::size_t i = 0; i < lines.size(); ++i) {
    for (std::size_t j = i + 1; j < lines.size(); ++j) {
      const Line& a = lines[i];
      const Line& c = lines[j];
      const double det = a.nx * c.ny - a.ny * c.nx;
      if (std::abs(det) < 1e-12) continue;
      cand.push_back({(a.b * c.ny - a.ny * c.b) / det, (a.nx * c.b - a.b * c.nx) / det});
    }
  }
  double best_d = std::numeric_limits<double>::infinity();
  bool any = false;
  for (const P& u : cand) {
    if (!inside(lines, radius, u, 1e-9)) continue;
    const double d = std::hypot(u.x - pref.x, u.y - pref.y);
    if (d < best_d) {
      best_d = d;
      best = u;
      any = true;
    }
  }
  return any;
}

// The least worst violation of the soft lines with the hard ones held: bisection on delta.
double least_violation(const std::vector<Line>& hard, const std::vector<Line>& soft,
                       double radius) {
  double lo = 0.0, hi = 4.0 * radius + 100.0;
  for (int k = 0; k < 60; ++k) {
    const double mid = 0.5 * (lo + hi);
    std::vector<Line> all = hard;
    for (Line l : soft) {
      l.b += mid;
      all.push_back(l);
    }
    P u{};
    (brute_force(all, radius, {0, 0}, u) ? hi : lo) = mid;
  }
  return hi;
}

Line random_line(std::mt19937& rng, double lo, double hi) {
  std::uniform_real_distribution<double> angle(-M_PI, M_PI), bound(lo, hi);
  const double a = angle(rng);
  return {std::cos(a), std::sin(a), bound(rng)};
}

Point to_f(P p) {
  return {static_cast<float>(p.x), static_cast<float>(p.y)};
}

void add(VelocityConstraints& c, const Line& l, bool hard) {
  const Point n{static_cast<float>(l.nx), static_cast<float>(l.ny)};
  if (hard) {
    c.add_hard(n, static_cast<float>(l.b));
  } else {
    c.add_soft(n, static_cast<float>(l.b));
  }
}

TEST(SafeVelocity, NoConstraintKeepsThePreferredVelocityWithinTheDisc) {
  VelocityConstraints c;
  VelocityConstraints::Result r = c.solve({1.0f, 2.0f}, 3.0f);
  EXPECT_EQ(r.velocity.x, 1.0f);
  EXPECT_EQ(r.velocity.y, 2.0f);
  EXPECT_TRUE(r.feasible);
  r = c.solve({30.0f, 40.0f}, 3.0f);
  EXPECT_NEAR(r.velocity.x, 1.8f, 1e-5f);
  EXPECT_NEAR(r.velocity.y, 2.4f, 1e-5f);
}

TEST(SafeVelocity, OneWallRemovesOnlyTheClosingPart) {
  VelocityConstraints c;
  c.add_hard({1.0f, 0.0f}, 0.5f);  // at most 0.5 m/s along +x
  const VelocityConstraints::Result r = c.solve({2.0f, 1.0f}, 3.0f);
  EXPECT_NEAR(r.velocity.x, 0.5f, 1e-6f);
  EXPECT_NEAR(r.velocity.y, 1.0f, 1e-6f);
}

// Agent B squeezed between a wall below and a neighbour above (the case the sequential layers
// got wrong): the result respects both.
TEST(SafeVelocity, WallAndNeighbourTogether) {
  VelocityConstraints c;
  const float s = std::sqrt(0.5f);
  c.add_soft({0.0f, 1.0f}, -0.2f);  // the neighbour above: must open up at 0.2 m/s
  c.add_hard({s, -s}, 0.0f);        // the wall's return ahead and below: no closing
  const VelocityConstraints::Result r = c.solve({3.0f, 0.5f}, 3.0f);
  EXPECT_TRUE(r.feasible);
  EXPECT_LE(r.velocity.y, -0.2f + 1e-5f);
  EXPECT_LE(r.velocity.x * s - r.velocity.y * s, 1e-5f);
  EXPECT_EQ(c.hard_count(), 1u);
  EXPECT_EQ(c.soft_count(), 1u);
  EXPECT_EQ(c.hard(0).normal.x, s);  // added after the soft one, still first in the program
}

TEST(SafeVelocity, MatchesTheBruteForceOptimumOnRandomFeasibleSets) {
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> pv(-6.0, 6.0);
  std::uniform_int_distribution<int> count(1, 24);
  int checked = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const double radius = 3.0;
    std::vector<Line> hard, soft;
    const int nh = count(rng) / 2, ns = count(rng) / 2;
    // Hard: they admit standing still (bound >= 0), as the obstacles' do.
    for (int i = 0; i < nh; ++i) hard.push_back(random_line(rng, 0.0, 3.5));
    for (int i = 0; i < ns; ++i) soft.push_back(random_line(rng, -1.0, 3.5));
    std::vector<Line> all = hard;
    all.insert(all.end(), soft.begin(), soft.end());
    const P pref{pv(rng), pv(rng)};
    P best{};
    VelocityConstraints c;
    for (const Line& l : soft) add(c, l, false);  // order of adding does not matter
    for (const Line& l : hard) add(c, l, true);
    const VelocityConstraints::Result r = c.solve(to_f(pref), static_cast<float>(radius));
    if (!brute_force(all, radius, pref, best)) {
      // Infeasible: hard held, the worst soft violation minimal.
      EXPECT_FALSE(r.feasible) << trial;
      const P u{r.velocity.x, r.velocity.y};
      EXPECT_TRUE(inside(hard, radius, u, 1e-4)) << trial;
      EXPECT_NEAR(r.soft_violation, least_violation(hard, soft, radius), 2e-3) << trial;
      continue;
    }
    ++checked;
    EXPECT_TRUE(r.feasible) << trial;
    EXPECT_NEAR(r.velocity.x, best.x, 2e-4) << trial;
    EXPECT_NEAR(r.velocity.y, best.y, 2e-4) << trial;
    EXPECT_LE(r.soft_violation, 1e-4f) << trial;
  }
  EXPECT_GT(checked, 1000);  // most sets are feasible: the comparison ran
}

TEST(SafeVelocity, FullSetsCountWhatTheyDrop) {
  VelocityConstraints c;
  for (std::size_t i = 0; i < VelocityConstraints::kMaxSoft; ++i) {
    EXPECT_TRUE(c.add_soft({1.0f, 0.0f}, 1.0f));
  }
  EXPECT_FALSE(c.add_soft({1.0f, 0.0f}, 1.0f));
  for (std::size_t i = 0; i < VelocityConstraints::kMaxHard; ++i) {
    EXPECT_TRUE(c.add_hard({0.0f, 1.0f}, 1.0f));
  }
  EXPECT_FALSE(c.add_hard({0.0f, 1.0f}, 1.0f));
  EXPECT_EQ(c.dropped(), 2u);
  const VelocityConstraints::Result r = c.solve({3.0f, 3.0f}, 3.0f);
  EXPECT_NEAR(r.velocity.x, 1.0f, 1e-5f);
  EXPECT_NEAR(r.velocity.y, 1.0f, 1e-5f);
}

// From the limit, reacting after t and braking with b, the vehicle stops exactly in the room.
TEST(SafeVelocity, ClosingSpeedLimitStopsWithinTheRoom) {
  for (const float room : {0.1f, 1.0f, 5.0f, 40.0f}) {
    for (const float t : {0.0f, 0.02f, 0.2f}) {
      const float b = 0.75f;
      const float c = closing_speed_limit(room, b, t);
      EXPECT_NEAR(c * t + c * c / (2.0f * b), room, 1e-4f * room + 1e-6f);
    }
  }
  EXPECT_EQ(closing_speed_limit(0.0f, 0.75f, 0.02f), 0.0f);
  EXPECT_EQ(closing_speed_limit(-1.0f, 0.75f, 0.02f), 0.0f);
  EXPECT_NEAR(closing_speed_limit(2.0f, 0.75f, 0.0f), std::sqrt(3.0f), 1e-6f);
}

}  // namespace
