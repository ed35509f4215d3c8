#include "sim_host/world.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>

namespace swarm::sim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

Scenario base_scenario(std::uint32_t agents = 5) {
  Scenario s;
  s.name = "test";
  s.agents = agents;
  s.spacing_m = 10.0;
  s.v_angle_deg = 35.0;
  s.cruise_speed_mps = 2.0;
  s.max_speed_mps = 4.0;
  s.max_accel_mps2 = 2.0;
  s.max_turn_rate_dps = 90.0;
  s.sensor_range_m = 40.0;
  s.route = {{300.0, 0.0}};
  return s;
}

Obstacle square(double x0, double y0, double x1, double y1) {
  return {"square", {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}};
}

hal::MotionSetpoint setpoint(double vx, double vy, double heading) {
  hal::MotionSetpoint sp;
  sp.vx_mps = static_cast<float>(vx);
  sp.vy_mps = static_cast<float>(vy);
  sp.heading_rad = static_cast<float>(heading);
  return sp;
}

// --- initial placement ------------------------------------------------------------------

TEST(WorldPlacement, StartsInTheVAtCruiseSpeed) {
  const World w(base_scenario(5));
  ASSERT_EQ(w.agent_count(), 5u);
  const Vec2 leader = w.vehicle(0).position;
  EXPECT_EQ(leader, (Vec2{0.0, 0.0}));
  // Heading +x: behind is -x, left is +y.
  const Vec2 s2 = w.vehicle(1).position;  // slot 2: left leg
  const Vec2 s3 = w.vehicle(2).position;  // slot 3: right leg
  EXPECT_LT(s2.x, 0.0);
  EXPECT_GT(s2.y, 0.0);
  EXPECT_LT(s3.x, 0.0);
  EXPECT_LT(s3.y, 0.0);
  EXPECT_NEAR(distance(leader, s2), 10.0, 1e-5);
  EXPECT_NEAR(distance(leader, s3), 10.0, 1e-5);
  EXPECT_NEAR(std::atan2(s2.y, -s2.x), 35.0 * kDeg, 1e-6);
  EXPECT_NEAR(std::atan2(-s3.y, -s3.x), 35.0 * kDeg, 1e-6);
  // Slots 4 and 5 one spacing further along their legs.
  EXPECT_NEAR(distance(s2, w.vehicle(3).position), 10.0, 1e-5);
  EXPECT_NEAR(distance(s3, w.vehicle(4).position), 10.0, 1e-5);
  EXPECT_NEAR(distance(leader, w.vehicle(3).position), 20.0, 1e-5);
  for (std::size_t i = 0; i < w.agent_count(); ++i) {
    EXPECT_DOUBLE_EQ(w.vehicle(i).velocity.x, 2.0);
    EXPECT_DOUBLE_EQ(w.vehicle(i).velocity.y, 0.0);
    EXPECT_DOUBLE_EQ(w.vehicle(i).heading_rad, 0.0);
  }
}

TEST(WorldPlacement, UsesTheFirmwareSlotGeometry) {
  const Scenario s = base_scenario(7);
  const World w(s);
  const fw::VShape v = formation_shape(s);
  for (std::size_t i = 0; i < w.agent_count(); ++i) {
    const fw::Offset o = fw::slot_offset(static_cast<std::uint8_t>(i + 1), v);
    EXPECT_EQ(w.vehicle(i).position.x, static_cast<double>(o.forward_m)) << i;
    EXPECT_EQ(w.vehicle(i).position.y, static_cast<double>(o.left_m)) << i;
  }
}

TEST(WorldPlacement, RotatesWithTheStartHeading) {
  Scenario s = base_scenario(3);
  s.start = {100.0, 50.0};
  s.heading_deg = 90.0;  // flying +y: behind is -y, left is -x
  const World w(s);
  EXPECT_EQ(w.vehicle(0).position, (Vec2{100.0, 50.0}));
  const Vec2 s2 = w.vehicle(1).position - s.start;
  const Vec2 s3 = w.vehicle(2).position - s.start;
  EXPECT_LT(s2.x, 0.0);
  EXPECT_LT(s2.y, 0.0);
  EXPECT_GT(s3.x, 0.0);
  EXPECT_LT(s3.y, 0.0);
  EXPECT_NEAR(norm(s2), 10.0, 1e-5);
  EXPECT_NEAR(s2.y, -10.0 * std::cos(35.0 * kDeg), 1e-5);
  EXPECT_NEAR(w.vehicle(0).velocity.x, 0.0, 1e-12);
  EXPECT_NEAR(w.vehicle(0).velocity.y, 2.0, 1e-12);
  EXPECT_NEAR(w.vehicle(0).heading_rad, kPi / 2, 1e-12);
}

// --- kinematics -------------------------------------------------------------------------

TEST(WorldKinematics, AccelerationIsLimited) {
  World w(base_scenario(1));
  // From (2, 0) towards (-4, 0): 0.2 m/s per 0.1 s step at 2 m/s^2.
  w.integrate(0, setpoint(-4.0, 0.0, 0.0), 0.1);
  EXPECT_NEAR(w.vehicle(0).velocity.x, 1.8, 1e-12);
  EXPECT_NEAR(w.vehicle(0).position.x, 0.18, 1e-12);  // uses the new velocity
  for (int k = 0; k < 9; ++k) w.integrate(0, setpoint(-4.0, 0.0, 0.0), 0.1);
  EXPECT_NEAR(w.vehicle(0).velocity.x, 0.0, 1e-12);
}

TEST(WorldKinematics, AccelerationLimitIsAVectorLimit) {
  World w(base_scenario(1));
  // Change asked: (0.9, 1.2) m/s; allowed 0.2 m/s along it.
  w.integrate(0, setpoint(2.9, 1.2, 0.0), 0.1);
  const Vec2 dv = w.vehicle(0).velocity - Vec2{2.0, 0.0};
  EXPECT_NEAR(norm(dv), 0.2, 1e-9);
  EXPECT_NEAR(dv.x / dv.y, 0.75, 1e-6);
}

TEST(WorldKinematics, SmallChangesAreReachedExactly) {
  World w(base_scenario(1));
  w.integrate(0, setpoint(2.1, 0.05, 0.0), 0.1);
  EXPECT_NEAR(w.vehicle(0).velocity.x, 2.1, 1e-6);
  EXPECT_NEAR(w.vehicle(0).velocity.y, 0.05, 1e-6);
}

TEST(WorldKinematics, SpeedIsLimited) {
  World w(base_scenario(1));
  for (int k = 0; k < 200; ++k) w.integrate(0, setpoint(30.0, 40.0, 0.0), 0.02);
  const Vec2 v = w.vehicle(0).velocity;
  EXPECT_NEAR(norm(v), 4.0, 1e-9);
  EXPECT_NEAR(v.x / v.y, 0.75, 1e-6);  // towards the setpoint direction
}

TEST(WorldKinematics, TurnRateIsLimited) {
  World w(base_scenario(1));
  w.integrate(0, setpoint(2.0, 0.0, 1.0), 0.1);  // 90 deg/s * 0.1 s = 9 deg
  EXPECT_NEAR(w.vehicle(0).heading_rad, 9.0 * kDeg, 1e-12);
  w.integrate(0, setpoint(2.0, 0.0, -1.0), 0.1);
  EXPECT_NEAR(w.vehicle(0).heading_rad, 0.0, 1e-12);
  // Reaches the setpoint without overshoot.
  for (int k = 0; k < 20; ++k) w.integrate(0, setpoint(2.0, 0.0, 0.3), 0.1);
  EXPECT_NEAR(w.vehicle(0).heading_rad, 0.3, 1e-6);
}

TEST(WorldKinematics, TurnsTheShortWayAcrossPi) {
  Scenario s = base_scenario(1);
  s.heading_deg = 170.0;
  World w(s);
  const float target = static_cast<float>(-170.0 * kDeg);  // 20 deg counter-clockwise away
  w.integrate(0, setpoint(0.0, 0.0, target), 0.1);
  EXPECT_NEAR(w.vehicle(0).heading_rad, 179.0 * kDeg, 1e-9);
  w.integrate(0, setpoint(0.0, 0.0, target), 0.1);
  EXPECT_NEAR(w.vehicle(0).heading_rad, -172.0 * kDeg, 1e-9);  // 188 deg, wrapped
  w.integrate(0, setpoint(0.0, 0.0, target), 0.1);
  EXPECT_NEAR(w.vehicle(0).heading_rad, static_cast<double>(target), 1e-9);
  // And clockwise the other way round.
  Scenario s2 = base_scenario(1);
  s2.heading_deg = -175.0;
  World w2(s2);
  w2.integrate(0, setpoint(0.0, 0.0, static_cast<float>(175.0 * kDeg)), 0.1);
  EXPECT_NEAR(w2.vehicle(0).heading_rad, 176.0 * kDeg, 1e-6);
}

TEST(WorldKinematics, NonFiniteSetpointIsIgnoredAndZeroDtDoesNothing) {
  World w(base_scenario(1));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  w.integrate(0, setpoint(nan, 0.0, nan), 0.1);
  EXPECT_EQ(w.vehicle(0).velocity, (Vec2{2.0, 0.0}));
  EXPECT_EQ(w.vehicle(0).heading_rad, 0.0);
  EXPECT_NEAR(w.vehicle(0).position.x, 0.2, 1e-12);
  const VehicleState before = w.vehicle(0);
  w.integrate(0, setpoint(-4.0, 0.0, 1.0), 0.0);
  EXPECT_EQ(w.vehicle(0).position, before.position);
  EXPECT_EQ(w.vehicle(0).velocity, before.velocity);
}

// --- ray casting and clearance -----------------------------------------------------------

Scenario with_square() {
  Scenario s = base_scenario(1);
  s.obstacles = {square(10.0, -1.0, 12.0, 1.0)};
  return s;
}

TEST(WorldRays, HitsASquareAtKnownDistances) {
  const World w(with_square());
  EXPECT_NEAR(w.cast_ray({0.0, 0.0}, 0.0, 40.0), 10.0, 1e-12);
  EXPECT_NEAR(w.cast_ray({0.0, 0.5}, 0.0, 40.0), 10.0, 1e-12);
  EXPECT_NEAR(w.cast_ray({20.0, 0.0}, kPi, 40.0), 8.0, 1e-12);
  EXPECT_NEAR(w.cast_ray({11.0, -5.0}, kPi / 2, 40.0), 4.0, 1e-12);
  EXPECT_NEAR(w.cast_ray({11.0, 5.0}, -kPi / 2, 40.0), 4.0, 1e-12);
  // At an angle: to the near face x = 10 at y = 0.5.
  EXPECT_NEAR(w.cast_ray({0.0, 0.0}, std::atan2(0.5, 10.0), 40.0), std::hypot(10.0, 0.5), 1e-9);
  // Exactly through the corner (10, 1).
  EXPECT_NEAR(w.cast_ray({0.0, 0.0}, std::atan2(1.0, 10.0), 40.0), std::hypot(10.0, 1.0), 1e-9);
  // Along the top face's line: grazes the corner, reads the corner distance.
  EXPECT_NEAR(w.cast_ray({0.0, 1.0}, 0.0, 40.0), 10.0, 1e-12);
  // Beyond max range reads max range.
  EXPECT_EQ(w.cast_ray({0.0, 0.0}, 0.0, 5.0), 5.0);
}

TEST(WorldRays, MissReadsMaxRange) {
  const World w(with_square());
  EXPECT_EQ(w.cast_ray({0.0, 0.0}, kPi, 40.0), 40.0);
  EXPECT_EQ(w.cast_ray({0.0, 0.0}, kPi / 2, 40.0), 40.0);
  EXPECT_EQ(w.cast_ray({0.0, 0.0}, std::atan2(1.2, 10.0), 40.0), 40.0);  // just above it
  const World empty(base_scenario(1));
  EXPECT_EQ(empty.cast_ray({0.0, 0.0}, 0.3, 25.0), 25.0);
}

TEST(WorldRays, FromInsideSeesTheBoundary) {
  const World w(with_square());
  EXPECT_NEAR(w.cast_ray({11.0, 0.0}, 0.0, 40.0), 1.0, 1e-12);
  EXPECT_NEAR(w.cast_ray({11.0, 0.0}, kPi, 40.0), 1.0, 1e-12);
  EXPECT_NEAR(w.cast_ray({11.0, 0.5}, kPi / 2, 40.0), 0.5, 1e-12);
  EXPECT_NEAR(w.cast_ray({10.0, 0.0}, kPi, 40.0), 0.0, 1e-12);  // on an edge
}

TEST(WorldRays, NearestOfSeveralObstacles) {
  Scenario s = with_square();
  s.obstacles.push_back(square(5.0, -0.5, 6.0, 0.5));
  s.obstacles.push_back({"triangle", {{-10.0, -3.0}, {-7.0, 0.0}, {-10.0, 3.0}}});
  const World w(s);
  EXPECT_NEAR(w.cast_ray({0.0, 0.0}, 0.0, 40.0), 5.0, 1e-12);
  EXPECT_NEAR(w.cast_ray({0.0, 0.0}, kPi, 40.0), 7.0, 1e-12);
  EXPECT_NEAR(w.cast_ray({0.0, 0.8}, 0.0, 40.0), 10.0, 1e-12);
}

TEST(WorldClearance, SignAndDistance) {
  const World w(with_square());
  EXPECT_NEAR(w.clearance({0.0, 0.0}), 10.0, 1e-12);
  EXPECT_NEAR(w.clearance({13.0, 2.0}), std::sqrt(2.0), 1e-12);  // nearest is a corner
  EXPECT_NEAR(w.clearance({11.0, 3.0}), 2.0, 1e-12);
  EXPECT_NEAR(w.clearance({11.0, 0.5}), -0.5, 1e-12);
  EXPECT_NEAR(w.clearance({10.25, 0.0}), -0.25, 1e-12);
  EXPECT_EQ(World(base_scenario(1)).clearance({0.0, 0.0}), std::numeric_limits<double>::infinity());
}

// The brute force World::clearance() culls: every edge, then every obstacle's inside test.
double clearance_brute_force(const Scenario& s, Vec2 p) {
  double d = std::numeric_limits<double>::infinity();
  for (const Obstacle& ob : s.obstacles) {
    const std::size_t n = ob.vertices.size();
    for (std::size_t k = 0; k < n; ++k) {
      const Vec2 a = ob.vertices[k];
      const Vec2 e = ob.vertices[(k + 1) % n] - a;
      d = std::min(d, distance_to_segment(p, a, a + e));
    }
  }
  for (const Obstacle& ob : s.obstacles) {
    if (ob.vertices.size() >= 3 && inside_polygon(p, ob.vertices)) return -d;
  }
  return d;
}

// Random star-shaped (often not convex) obstacles, far and near, probed at random points,
// at vertices, on edges and just off them: the culled clearance is the brute force's, bit
// for bit.
TEST(WorldClearance, CullGivesTheBruteForceBitForBit) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int inside = 0, near_an_edge = 0;
  for (int world = 0; world < 40; ++world) {
    Scenario s = base_scenario(1);
    const int obstacles = 1 + static_cast<int>(u(rng) * 8);
    for (int o = 0; o < obstacles; ++o) {
      const Vec2 c{200.0 * u(rng) - 100.0, 200.0 * u(rng) - 100.0};
      const double size = 0.5 + 15.0 * u(rng);
      const int n = 3 + static_cast<int>(u(rng) * 7);
      Obstacle ob{"star", {}};
      for (int k = 0; k < n; ++k) {
        const double a = 2.0 * kPi * (k + 0.8 * u(rng)) / n;
        const double r = size * (0.3 + 0.7 * u(rng));
        ob.vertices.push_back({c.x + r * std::cos(a), c.y + r * std::sin(a)});
      }
      s.obstacles.push_back(ob);
    }
    const World w(s);
    for (int probe = 0; probe < 400; ++probe) {
      Vec2 p{240.0 * u(rng) - 120.0, 240.0 * u(rng) - 120.0};
      if (probe % 4 != 0) {  // near a random edge: on it, at its vertex, or just off it
        const Obstacle& ob = s.obstacles[static_cast<std::size_t>(u(rng) * obstacles)];
        const std::size_t k = static_cast<std::size_t>(u(rng) * ob.vertices.size());
        const Vec2 a = ob.vertices[k];
        const Vec2 b = ob.vertices[(k + 1) % ob.vertices.size()];
        const double t = probe % 4 == 1 ? 0.0 : u(rng);
        const double off = probe % 4 == 3 ? 1e-9 * (u(rng) - 0.5) : 0.1 * (u(rng) - 0.5);
        p = a + t * (b - a) + Vec2{off, -off};
      }
      const double brute = clearance_brute_force(s, p);
      const double culled = w.clearance(p);
      EXPECT_EQ(std::bit_cast<std::uint64_t>(culled), std::bit_cast<std::uint64_t>(brute))
          << "world " << world << " probe " << probe << ": " << culled << " vs " << brute;
      if (brute < 0.0) ++inside;
      if (std::abs(brute) < 1.0) ++near_an_edge;
    }
  }
  // The probes reach both cases the cull must not change: inside an obstacle, and close to
  // one with others farther away.
  EXPECT_GT(inside, 500);
  EXPECT_GT(near_an_edge, 2000);
}

// --- range scan -------------------------------------------------------------------------

constexpr std::size_t kAhead = 180;  // beam at bearing 0: kFirstBeamDeg = -180, 1 deg apart
constexpr std::size_t kLeft = 270;   // +90 deg, counter-clockwise
constexpr std::size_t kRight = 90;   // -90 deg
constexpr std::size_t kBehind = 0;   // -180 deg

TEST(WorldScan, BeamDirections) {
  ASSERT_EQ(hal::kFirstBeamDeg + static_cast<float>(kAhead) * hal::kBeamStepDeg, 0.0f);
  Scenario s = base_scenario(1);
  s.obstacles = {square(10.0, -1.0, 12.0, 1.0), square(-1.0, 20.0, 1.0, 22.0)};
  World w(s);
  hal::RangeScan scan;
  w.scan(0, scan);
  EXPECT_TRUE(scan.valid);
  EXPECT_EQ(scan.max_range_m, 40.0f);
  EXPECT_FLOAT_EQ(scan.range_m[kAhead], 10.0f);
  EXPECT_FLOAT_EQ(scan.range_m[kLeft], 20.0f);
  EXPECT_EQ(scan.range_m[kRight], 40.0f);
  EXPECT_EQ(scan.range_m[kBehind], 40.0f);
  // Beams 1 degree apart: 10 m ahead, the 1 m half-width spans atan(1/10) = 5.7 deg.
  for (std::size_t j = kAhead - 5; j <= kAhead + 5; ++j) EXPECT_LT(scan.range_m[j], 10.1f) << j;
  EXPECT_EQ(scan.range_m[kAhead + 6], 40.0f);
  EXPECT_EQ(scan.range_m[kAhead - 6], 40.0f);
}

TEST(WorldScan, BeamsTurnWithTheHeading) {
  Scenario s = base_scenario(1);
  s.heading_deg = 90.0;  // now the square at +y is ahead and the one at +x on the right
  s.obstacles = {square(10.0, -1.0, 12.0, 1.0), square(-1.0, 20.0, 1.0, 22.0)};
  World w(s);
  hal::RangeScan scan;
  w.scan(0, scan);
  EXPECT_FLOAT_EQ(scan.range_m[kAhead], 20.0f);
  EXPECT_FLOAT_EQ(scan.range_m[kRight], 10.0f);
  EXPECT_EQ(scan.range_m[kLeft], 40.0f);
}

// The culled scan gives bit for bit what one cast_ray() per beam gives.
TEST(WorldScan, MatchesCastRayForEveryBeam) {
  Scenario s = base_scenario(5);
  s.obstacles = {square(10.0, -1.0, 12.0, 1.0),
                 {"triangle", {{-10.0, -3.0}, {-7.0, 0.0}, {-10.0, 3.0}}},
                 {"far", {{100.0, 100.0}, {110.0, 100.0}, {105.0, 110.0}}},
                 {"concave", {{0.0, 15.0}, {8.0, 15.0}, {8.0, 25.0}, {4.0, 18.0}, {0.0, 25.0}}},
                 square(-30.0, -30.0, 30.0, -28.0)};
  World w(s);
  for (int step = 0; step < 40; ++step) {
    for (std::size_t i = 0; i < w.agent_count(); ++i) {
      hal::RangeScan scan;
      w.scan(i, scan);
      const VehicleState& v = w.vehicle(i);
      for (std::size_t j = 0; j < hal::kRangeBeams; ++j) {
        const double expect =
            w.cast_ray(v.position, World::beam_bearing_rad(v.heading_rad, j), 40.0);
        ASSERT_EQ(scan.range_m[j], static_cast<float>(expect)) << "agent " << i << " beam " << j;
      }
      w.integrate(i, setpoint(1.0, 0.3 * static_cast<double>(i) - 0.6, 0.05 * step), 0.5);
    }
  }
  // From inside an obstacle and from on an edge.
  Scenario inside = with_square();
  inside.start = {10.0, 0.0};
  World wi(inside);
  hal::RangeScan scan;
  wi.scan(0, scan);
  for (std::size_t j = 0; j < hal::kRangeBeams; ++j) {
    const double expect = wi.cast_ray({10.0, 0.0}, World::beam_bearing_rad(0.0, j), 40.0);
    ASSERT_EQ(scan.range_m[j], static_cast<float>(expect)) << j;
  }
  EXPECT_EQ(scan.range_m[kAhead], 0.0f);
}

// Long faces reaching far out of range (the scan tests only the beams towards their part within
// range): every beam still bit for bit what cast_ray() gives, seen from all round them, from
// just inside and just outside max range of a face, and from inside an obstacle.
TEST(WorldScan, FacesPartlyInRangeMatchCastRayForEveryBeam) {
  Scenario s = base_scenario(1);
  s.sensor_range_m = 22.0;
  s.obstacles = {square(-60.0, 15.0, 60.0, 17.0),
                 {"diagonal", {{-40.0, -50.0}, {-38.0, -51.0}, {30.0, 30.0}}},
                 square(-25.0, -60.0, 25.0, -35.0),
                 {"concave", {{20.0, -20.0}, {60.0, -20.0}, {60.0, 20.0}, {24.0, -16.0}}}};
  std::size_t seen_in_part = 0;  // beams with a return from a face partly in range
  const auto check = [&](Vec2 at, double heading_deg) {
    s.start = at;
    s.heading_deg = heading_deg;
    World w(s);
    hal::RangeScan scan;
    w.scan(0, scan);
    const VehicleState& v = w.vehicle(0);
    for (std::size_t j = 0; j < hal::kRangeBeams; ++j) {
      const double expect =
          w.cast_ray(v.position, World::beam_bearing_rad(v.heading_rad, j), s.sensor_range_m);
      ASSERT_EQ(scan.range_m[j], static_cast<float>(expect))
          << "at (" << at.x << ", " << at.y << ") heading " << heading_deg << " beam " << j;
      if (expect < s.sensor_range_m) ++seen_in_part;
    }
  };
  for (double x = -45.0; x <= 45.0; x += 6.7) {
    for (double y = -40.0; y <= 40.0; y += 5.3) {
      check({x, y}, 13.0 * x + 7.0 * y);
      if (testing::Test::HasFatalFailure()) return;
    }
  }
  // Max range from the wall's face y = 15, just either side, and a face's end just in range.
  for (const double d : {21.999999, 22.0, 22.000001, 21.5, 0.0}) {
    check({3.0, 15.0 - d}, 90.0);
    check({60.0 + d * 0.6, 15.0 - d * 0.8}, 33.0);
    if (testing::Test::HasFatalFailure()) return;
  }
  check({0.0, 16.0}, 0.0);  // inside the wall
  EXPECT_GT(seen_in_part, 10000u);
}

// --- noise ------------------------------------------------------------------------------

TEST(WorldNoise, IdealSensorsReportTheTruth) {
  World w(with_square());
  const hal::LocalizationFix fix = w.localize(0);
  EXPECT_TRUE(fix.valid);
  EXPECT_EQ(fix.x_m, 0.0f);
  EXPECT_EQ(fix.y_m, 0.0f);
  EXPECT_EQ(fix.vx_mps, 2.0f);
  EXPECT_EQ(fix.heading_rad, 0.0f);
}

TEST(WorldNoise, EachAgentHasItsOwnStream) {
  Scenario s = base_scenario(3);
  s.seed = 99;
  s.position_noise_m = 0.5;
  s.range_noise_m = 0.2;
  s.obstacles = {square(10.0, -30.0, 12.0, 30.0)};  // in view of every agent
  World a(s);
  World b(s);
  // Read in opposite orders: each agent's noise must not depend on the others.
  hal::LocalizationFix fa[3];
  hal::LocalizationFix fb[3];
  hal::RangeScan sa[3];
  hal::RangeScan sb[3];
  for (std::size_t i = 0; i < 3; ++i) {
    fa[i] = a.localize(i);
    a.scan(i, sa[i]);
  }
  for (std::size_t i = 3; i-- > 0;) {
    b.scan(i, sb[i]);
    fb[i] = b.localize(i);
  }
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(fa[i].x_m, fb[i].x_m) << i;
    EXPECT_EQ(fa[i].y_m, fb[i].y_m) << i;
    EXPECT_EQ(sa[i].range_m, sb[i].range_m) << i;
    EXPECT_NE(fa[i].x_m, static_cast<float>(a.vehicle(i).position.x)) << i;
  }
  // Different agents draw different noise.
  EXPECT_NE(fa[0].x_m - static_cast<float>(a.vehicle(0).position.x),
            fa[1].x_m - static_cast<float>(a.vehicle(1).position.x));
  // Another seed, other noise.
  s.seed = 100;
  World c(s);
  EXPECT_NE(c.localize(0).x_m, fa[0].x_m);
}

TEST(WorldNoise, PositionNoiseHasTheScenarioSigma) {
  Scenario s = base_scenario(1);
  s.position_noise_m = 0.5;
  World w(s);
  double sum = 0.0;
  double sum2 = 0.0;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    const double e = static_cast<double>(w.localize(0).y_m);
    sum += e;
    sum2 += e * e;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.02);
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.5, 0.02);
}

TEST(WorldNoise, RangeNoiseOnlyOnHitsAndClamped) {
  Scenario s = with_square();
  s.range_noise_m = 3.0;  // large, so the clamp at 0 gets exercised
  s.start = {9.0, 0.0};   // 1 m from the square
  World w(s);
  int changed = 0;
  for (int k = 0; k < 50; ++k) {
    hal::RangeScan scan;
    w.scan(0, scan);
    for (std::size_t j = 0; j < hal::kRangeBeams; ++j) {
      ASSERT_GE(scan.range_m[j], 0.0f);
      ASSERT_LE(scan.range_m[j], 40.0f);
    }
    EXPECT_EQ(scan.range_m[kBehind], 40.0f);  // no hit: exactly max range, no noise
    if (scan.range_m[kAhead] != 1.0f) ++changed;
  }
  EXPECT_GT(changed, 40);
}

}  // namespace
}  // namespace swarm::sim
