#include "sim_host/firmware_parameters.hpp"

#include <array>
#include <cstdint>

namespace swarm::sim {
namespace {

// A real-valued field of AgentConfig, as a scenario's [firmware] key.
#define SWARM_REAL(name, lo, lo_incl, hi)                                           \
  FirmwareParameter {                                                               \
#name, false, lo, lo_incl, hi,                                                    \
        [](const Scenario& s) { return static_cast<double>(s.firmware.name); },       \
        [](Scenario& s, double v) { s.firmware.name = static_cast<float>(v); } \
  }
// An integer field of AgentConfig.
#define SWARM_COUNT(name, lo, hi)                                                   \
  FirmwareParameter {                                                               \
#name, true, lo, true, hi,                                                        \
        [](const Scenario& s) { return static_cast<double>(s.firmware.name); },       \
        [](Scenario& s, double v) {                                                   \
          s.firmware.name = static_cast<decltype(s.firmware.name)>(v);                \
        } \
  }
// A rate period, in milliseconds of the scenario (agent_config() turns it into ticks).
#define SWARM_PERIOD(name)                                                          \
  FirmwareParameter {                                                               \
#name, true, 1, true, 65535,                                                      \
        [](const Scenario& s) { return static_cast<double>(s.name); },                \
        [](Scenario& s, double v) { s.name = static_cast<std::uint32_t>(v); } \
  }

const std::array kParameters = {
    SWARM_REAL(waypoint_radius_m, 0, false, 100),
    SWARM_REAL(slot_gain_per_s, 0, false, 100),
    SWARM_REAL(separation_gain_per_s, 0, false, 100),
    SWARM_REAL(avoid_half_width_m, 0, false, 100),
    SWARM_REAL(gap_lookahead_m, 0, false, 100),
    SWARM_REAL(exit_margin_m, 0, true, 100),
    SWARM_REAL(detection_range_m, 0, true, 200),
    SWARM_REAL(obstacle_split_m, 0, false, 100),
    SWARM_REAL(same_gap_lateral_m, 0, false, 100),
    SWARM_REAL(same_gap_along_m, 0, false, 1000),
    SWARM_REAL(neighbour_reach_m, 0, false, 200),
    SWARM_REAL(queue_arrived_m, 0, false, 100),
    SWARM_REAL(link_loss_hold_s, 0, true, 60),
    SWARM_COUNT(registration_work_per_step, 1, 10000000),
    SWARM_COUNT(slot_frames_per_tick, 1, 16),
    SWARM_COUNT(slot_repeats, 1, 255),
    SWARM_PERIOD(state_period_ms),
    SWARM_PERIOD(heartbeat_period_ms),
    SWARM_PERIOD(offline_after_ms),
    SWARM_PERIOD(state_stale_after_ms),
};

#undef SWARM_REAL
#undef SWARM_COUNT
#undef SWARM_PERIOD

}  // namespace

std::span<const FirmwareParameter> firmware_parameters() {
  return kParameters;
}

}  // namespace swarm::sim
