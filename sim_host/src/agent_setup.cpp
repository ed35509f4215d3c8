#include "sim_host/agent_setup.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "sim_host/world.hpp"

namespace swarm::sim {
namespace {
// 0.05 exactly as the old literal (AgentConfig's float default widened would differ in the
// 9th digit); checked against it below.
constexpr double kMinVelocitySigma = 0.05;
static_assert(static_cast<float>(kMinVelocitySigma) == fw::AgentConfig{}.fix_velocity_sigma_mps);
}  // namespace

std::uint16_t ticks_for_ms(const Scenario& s, std::uint32_t ms) {
  const std::uint32_t t = (ms + s.step_ms / 2) / s.step_ms;
  return static_cast<std::uint16_t>(t == 0 ? 1 : (t > 65535 ? 65535 : t));
}

fw::AgentConfig agent_config(const Scenario& s, std::size_t index) {
  if (s.agents > fw::kMaxAgents) {
    throw ScenarioError(s.path + ": swarm.agents: " + std::to_string(s.agents) +
                        " exceeds the firmware's capacity of " + std::to_string(fw::kMaxAgents));
  }
  if (s.route.size() > fw::kMaxWaypoints) {
    throw ScenarioError(s.path + ": mission.route: " + std::to_string(s.route.size()) +
                        " waypoints exceed the firmware's capacity of " +
                        std::to_string(fw::kMaxWaypoints));
  }
  fw::AgentConfig c = s.firmware;  // the [firmware] table; the rest from the other tables
  c.id = static_cast<can::NodeId>(index + 1);
  c.agent_count = static_cast<std::uint8_t>(s.agents);
  c.algorithm =
      s.algorithm == Algorithm::SenseAvoid ? fw::Algorithm::SenseAvoid : fw::Algorithm::Dfrpsr;
  c.v = formation_shape(s);
  c.cruise_speed_mps = static_cast<float>(s.cruise_speed_mps);
  c.max_speed_mps = static_cast<float>(s.max_speed_mps);
  c.max_accel_mps2 = static_cast<float>(s.max_accel_mps2);
  for (std::size_t i = 0; i < s.route.size(); ++i) {
    c.route[i] = {static_cast<float>(s.route[i].x), static_cast<float>(s.route[i].y)};
  }
  c.route_length = static_cast<std::uint8_t>(s.route.size());
  // The fix filter is told the localization's accuracy (the simulated sensor's truth, so not
  // a key of its own). It never takes the velocity for more accurate than AgentConfig's
  // default, 5 cm/s: an ideal velocity would make it stop listening to the fixes.
  c.fix_sigma_m = static_cast<float>(s.position_noise_m);
  c.fix_velocity_sigma_mps = static_cast<float>(std::max(s.velocity_noise_mps, kMinVelocitySigma));
  c.separation_m = static_cast<float>(s.separation_m);
  c.safe_dist_m = static_cast<float>(s.safe_dist_m);
  c.queue_spacing_m = static_cast<float>(s.queue_spacing_m);
  c.slot_tolerance_m = static_cast<float>(s.slot_tolerance_m);
  c.state_period_ticks = ticks_for_ms(s, s.state_period_ms);
  c.heartbeat_period_ticks = ticks_for_ms(s, s.heartbeat_period_ms);
  c.offline_after_ticks = ticks_for_ms(s, s.offline_after_ms);
  c.state_stale_after_ticks = ticks_for_ms(s, s.state_stale_after_ms);
  return c;
}

}  // namespace swarm::sim
