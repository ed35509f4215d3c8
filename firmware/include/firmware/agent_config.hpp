#pragma once
// Parameters of one agent, fixed before the mission (on a vehicle: from its parameter store;
// in the simulator: from the scenario file). The defaults below are the only ones: the
// simulator's scenario defaults are these (sim_host/scenario.hpp,
// sim_host/firmware_parameters.hpp), and every field can be set from a scenario file
// (scenarios/README.md).
#include <array>
#include <cstdint>

#include "can_protocol/identifier.hpp"
#include "firmware/capacities.hpp"
#include "firmware/formation.hpp"

namespace swarm::fw {

struct Point {
  float x = 0.0f;
  float y = 0.0f;
};

enum class Algorithm : std::uint8_t { Dfrpsr, SenseAvoid };

// The control step the default rate periods below are counted in (50 Hz). The simulator keeps
// their time at another step (state_period_ticks * 20 ms = 100 ms).
inline constexpr std::uint32_t kDefaultStepMs = 20;

// The swarm's leader at start (the paper's UAV 1, slot 1). Who leads is swarm state
// (swarm_state.hpp), which starts from this; nothing else names the leader's ID.
inline constexpr can::NodeId kFirstLeader = 1;

struct AgentConfig {
  can::NodeId id = 1;            // also the agent's initial slot; kFirstLeader leads
  std::uint8_t agent_count = 1;  // agents in the swarm (IDs 1..agent_count)
  Algorithm algorithm = Algorithm::Dfrpsr;

  VShape v{};                     // target V formation
  float cruise_speed_mps = 2.0f;  // leader's ground speed along the route
  float max_speed_mps = 4.0f;     // vehicle limit, never commanded beyond
  float max_accel_mps2 = 2.0f;    // vehicle limit: braking distances of the separation layer

  std::array<Point, kMaxWaypoints> route{};  // leader's waypoints
  std::uint8_t route_length = 0;
  float waypoint_radius_m = 2.0f;

  // Localization accuracy (FixFilter): standard deviation of a fix's x and y, and of its
  // velocity's components. A fix sigma of 0 is an ideal fix: used as it is.
  float fix_sigma_m = 0.0f;
  float fix_velocity_sigma_mps = 0.05f;

  float slot_gain_per_s = 0.6f;  // P gain on slot error (velocity per metre)
  float separation_m = 3.0f;     // always-on separation layer acts inside this distance
  float separation_gain_per_s = 1.5f;

  float avoid_half_width_m = 2.0f;  // obstacle avoidance corridor: clearance plus margin
  float gap_lookahead_m = 6.0f;     // leader's pursuit point along the gap axis
  float exit_margin_m = 3.0f;       // an agent this far past the exit line is out
  float safe_dist_m = 6.0f;         // Safe_dist of Algorithm 3
  float queue_spacing_m = 8.0f;
  float slot_tolerance_m = 1.0f;  // CShape == TShape when every agent is this close

  // Tuning: obstacle detection, the gap the leader tracks, separation reach, queue arrival.
  float detection_range_m = 0.0f;   // Detection_Range; 0 = the sensor's range
  float obstacle_split_m = 3.0f;    // a range step this large between beams splits obstacles
  float same_gap_lateral_m = 3.0f;  // a gap seen again: centre within max(this, half its width)
  float same_gap_along_m = 15.0f;   // ... across the axis, and within this along it
  float neighbour_reach_m = 30.0f;  // the separation layer considers neighbours this close
  float queue_arrived_m = 1.5f;     // a follower this close to its queue place is in Queue mode
  // How long a silent agent's vehicle may fly on its last velocity before it brakes
  // (held_vehicles.hpp): a state period or two of frames lost after its last pose, plus the
  // autopilot's link-loss hold (PX4's COM_OF_LOSS_T: 1 s by default; the simulator's crash
  // fault: 0.5 s). Set it to the autopilot's: shorter than the real hold, the survivors keep
  // clear of where the vehicle is not.
  float link_loss_hold_s = 1.0f;

  // Rates as periods in controller ticks (Crazyflie-style decimation of one tick counter).
  std::uint16_t state_period_ticks = 5;        // AgentPose + AgentMotion, 10 Hz at 50 Hz
  std::uint16_t heartbeat_period_ticks = 50;   // 1 Hz
  std::uint16_t offline_after_ticks = 150;     // no heartbeat for 3 s
  std::uint16_t state_stale_after_ticks = 25;  // a neighbour's state older than 0.5 s is not used
  // Turn-Back's registration spread over steps: work units per step (Registration::run).
  // Bounds the leader's share of a step whatever the swarm size (every piece of the work is
  // smaller): at most 135 920 Cortex-M4 instructions measured, so that the leader's whole step
  // stays within 10 % of the period at 64 agents (docs/MCU.md).
  std::uint32_t registration_work_per_step = 11000;
  std::uint8_t slot_frames_per_tick = 4;  // SlotAssignment frames sent per tick
  std::uint8_t slot_repeats = 3;          // each agent's frame is sent this often
};

}  // namespace swarm::fw
