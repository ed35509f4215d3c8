#pragma once
// The simulated plant: agents as 2-D vehicles with speed, acceleration and turn-rate limits,
// polygon obstacles, ray-cast range sensing and localization. All at one altitude.
#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "firmware/formation.hpp"
#include "hal/localization.hpp"
#include "hal/motion.hpp"
#include "hal/range_sensor.hpp"
#include "sim_host/geometry.hpp"
#include "sim_host/rng.hpp"
#include "sim_host/scenario.hpp"

namespace swarm::sim {

struct VehicleState {
  Vec2 position;
  Vec2 velocity;
  double heading_rad = 0.0;  // kept in [-pi, pi]
};

// The scenario's V as the firmware's geometry sees it (float, radians).
fw::VShape formation_shape(const Scenario& s);
// Where agent i (0-based, slot i + 1) starts: the leader's start plus fw::slot_offset() of
// its slot, rotated to the start heading. Requires i < 127.
Vec2 start_position(const Scenario& s, std::size_t i);

class World {
 public:
  // Places agent i (0-based; agent ID i+1) in its V slot behind the leader's start,
  // moving at cruise speed along the start heading: a run starts in formation.
  // Expects a validated scenario; throws std::invalid_argument for more than 127 agents.
  explicit World(const Scenario& s);

  std::size_t agent_count() const { return vehicles_.size(); }
  const VehicleState& vehicle(std::size_t i) const { return vehicles_[i]; }

  // Advances agent i by dt seconds towards the setpoint: velocity change limited by
  // max_accel, speed by max_speed, heading change by max_turn_rate.
  // Order within a step: the setpoint velocity is clamped to max_speed, the velocity moves
  // towards it by at most max_accel * dt (as a vector), the result is clamped to max_speed,
  // then position += velocity * dt (semi-implicit Euler). The heading turns the shorter way
  // round towards the setpoint heading by at most max_turn_rate * dt; it is independent of
  // the velocity (a multirotor). A non-finite setpoint component is ignored (the velocity
  // resp. heading is held); dt <= 0 does nothing.
  void integrate(std::size_t i, const hal::MotionSetpoint& sp, double dt_s);

  // What agent i's sensors report now. Noise (when the scenario asks for it) comes from
  // agent i's own random stream, so the result does not depend on the order agents are read.
  // localize(): true position plus N(0, position_noise_m) on x and y (stream 1000 + i),
  // true velocity and heading, valid.
  hal::LocalizationFix localize(std::size_t i);
  // scan(): beam j at bearing beam_bearing_rad(heading, j) reads cast_ray(..., sensor_range_m);
  // a beam that hits gets N(0, range_noise_m) added (stream 2000 + i), clamped to
  // [0, sensor_range_m]; a beam without a hit reads exactly sensor_range_m.
  // The range sensor sees obstacles only, never other agents: inter-agent separation is the
  // firmware's business through the states the agents broadcast on the bus.
  // Touches only agent i's state: scans of different agents may run on different threads.
  void scan(std::size_t i, hal::RangeScan& out);

  // World-frame bearing of beam j for a vehicle with this heading (not wrapped).
  static double beam_bearing_rad(double heading_rad, std::size_t beam);

  // Distance from p to the nearest obstacle edge, negative when p is inside an obstacle;
  // +infinity when there are no obstacles.
  double clearance(Vec2 p) const;
  // Nearest hit along a ray from `origin` in direction `angle_rad`, or max_range if none.
  // Exact ray/segment intersection against every edge; an origin inside an obstacle sees
  // that obstacle's boundary from inside, an origin on an edge reads 0.
  double cast_ray(Vec2 origin, double angle_rad, double max_range) const;

 private:
  struct Edge {
    Vec2 a;    // first vertex
    Vec2 e;    // second vertex minus first
    Vec2 mid;  // the midpoint and half the length: a circle holding the edge (clearance())
    double half;
  };
  struct ObstacleBounds {
    Vec2 centre;  // of a circle holding every vertex
    double radius = 0.0;
    std::size_t first_edge = 0;
    std::size_t edge_count = 0;
    double reach = 0.0;        // |centre.x| + |centre.y| + radius: the scale of its rounding
    std::size_t obstacle = 0;  // its index in the scenario's obstacles
  };

  // One agent's beam directions for the heading it last scanned with (World::scan).
  struct BeamDirections {
    double heading_rad = std::numeric_limits<double>::quiet_NaN();
    std::array<Vec2, hal::kRangeBeams> dir{};
    std::array<bool, hal::kRangeBeams> have{};
  };

  Scenario scenario_;
  std::vector<VehicleState> vehicles_;
  std::vector<Rng> localization_rng_;
  std::vector<Rng> range_rng_;
  std::vector<Edge> edges_;  // every obstacle's edges, obstacle after obstacle
  std::vector<ObstacleBounds> bounds_;
  std::vector<BeamDirections> beam_dirs_;  // by agent: scan(i) touches entry i only
};

}  // namespace swarm::sim
