#pragma once
// The simulated plant: agents as 2-D vehicles with speed, acceleration and turn-rate limits,
// polygon obstacles, ray-cast range sensing and localization. All at one altitude.
#include <cstdint>
#include <vector>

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
  double heading_rad = 0.0;
};

class World {
 public:
  // Places agent i (0-based; agent ID i+1) in its V slot behind the leader's start,
  // moving at cruise speed along the start heading: a run starts in formation.
  explicit World(const Scenario& s);

  std::size_t agent_count() const { return vehicles_.size(); }
  const VehicleState& vehicle(std::size_t i) const { return vehicles_[i]; }

  // Advances agent i by dt seconds towards the setpoint: velocity change limited by
  // max_accel, speed by max_speed, heading change by max_turn_rate.
  void integrate(std::size_t i, const hal::MotionSetpoint& sp, double dt_s);

  // What agent i's sensors report now. Noise (when the scenario asks for it) comes from
  // agent i's own random stream, so the result does not depend on the order agents are read.
  hal::LocalizationFix localize(std::size_t i);
  void scan(std::size_t i, hal::RangeScan& out);

  // Distance from p to the nearest obstacle edge, negative when p is inside an obstacle.
  double clearance(Vec2 p) const;
  // Nearest hit along a ray from `origin` in direction `angle_rad`, or max_range if none.
  double cast_ray(Vec2 origin, double angle_rad, double max_range) const;

 private:
  Scenario scenario_;
  std::vector<VehicleState> vehicles_;
  std::vector<Rng> localization_rng_;
  std::vector<Rng> range_rng_;
};

}  // namespace swarm::sim
