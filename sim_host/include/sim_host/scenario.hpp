#pragma once
// A scenario file (TOML, scenarios/*.toml) as the simulator uses it. The file is the one
// source of every parameter of a run. Defaults of what the firmware is told are
// fw::AgentConfig's (firmware/agent_config.hpp), stated there only.
#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "firmware/agent_config.hpp"
#include "firmware/formation.hpp"
#include "sim_host/fault.hpp"
#include "sim_host/geometry.hpp"

namespace swarm::sim {

enum class Algorithm { Dfrpsr, SenseAvoid };
// What a follower's V slot is measured from: the swarm leader (ours) or the agent ahead on
// its leg (the paper's chained leader-follower V): the firmware's own type.
using SlotReference = fw::SlotReference;

struct Obstacle {
  std::string name;
  std::vector<Vec2> vertices;  // simple polygon, either winding
};

struct Scenario {
  std::string path;           // file it was read from
  std::string source_sha256;  // SHA-256 of the file's bytes (the run identity names it)
  std::string name;
  std::string description;

  // [run]
  double duration_s = 120.0;
  std::uint32_t step_ms = 20;  // controller and world step
  std::uint64_t seed = 1;
  Algorithm algorithm = Algorithm::Dfrpsr;

  // [swarm]: the V formation at the start, leader first
  std::uint32_t agents = 5;
  double spacing_m = fw::VShape{}.spacing_m;  // distance between neighbours along a leg
  double v_angle_deg = 35.0;  // angle between each leg and the line behind the leader
  Vec2 start{0.0, 0.0};       // leader's start position
  double heading_deg = 0.0;   // initial heading, counter-clockwise from +x
  SlotReference slot_reference = SlotReference::Leader;

  // [vehicle]
  double max_speed_mps = fw::AgentConfig{}.max_speed_mps;
  double max_accel_mps2 = fw::AgentConfig{}.max_accel_mps2;
  double max_turn_rate_dps = 90.0;

  // [mission]: the leader's route
  double cruise_speed_mps = fw::AgentConfig{}.cruise_speed_mps;
  std::vector<Vec2> route;  // waypoints after the start, at least one

  // [sensor]
  double sensor_range_m = 40.0;
  double range_noise_m = 0.0;  // standard deviation, 0 = ideal

  // [localization]
  double position_noise_m = 0.0;    // standard deviation, 0 = ideal (the paper's assumption)
  double velocity_noise_mps = 0.0;  // of the fix's velocity components, 0 = ideal

  // [bus]
  std::uint32_t bitrate_bps = 1000000;
  std::string interface = "vcan0";  // name written in the candump log

  // [dfrpsr]
  // Safe_dist of Algorithm 3: narrowest gap worth flying through
  double safe_dist_m = fw::AgentConfig{}.safe_dist_m;
  // spacing behind the temporary leader in the queue
  double queue_spacing_m = fw::AgentConfig{}.queue_spacing_m;
  // CShape matches TShape when every agent is this close
  double slot_tolerance_m = fw::AgentConfig{}.slot_tolerance_m;

  // [safety]: bounds the tests assert
  // minimum distance between two agents (also the firmware's separation layer distance)
  double separation_m = fw::AgentConfig{}.separation_m;
  double clearance_m = 1.0;  // minimum distance between an agent and an obstacle

  // [firmware] (sim_host/firmware_parameters.hpp): the controller's tuning. Only the fields of
  // that table are read from here; agent_config() sets the others from the tables above.
  fw::AgentConfig firmware{};
  // Rate periods in milliseconds, turned into ticks of step_ms by agent_config().
  std::uint32_t state_period_ms = fw::AgentConfig{}.state_period_ticks * fw::kDefaultStepMs;
  std::uint32_t heartbeat_period_ms = fw::AgentConfig{}.heartbeat_period_ticks * fw::kDefaultStepMs;
  std::uint32_t offline_after_ms = fw::AgentConfig{}.offline_after_ticks * fw::kDefaultStepMs;
  std::uint32_t state_stale_after_ms =
      fw::AgentConfig{}.state_stale_after_ticks * fw::kDefaultStepMs;

  // [security] (issue 12): the swarm key, from key_file (a path relative to the scenario
  // file). The bytes are never printed, logged or written to any output.
  std::string key_file;  // as written in the file, "" = no key given
  bool has_swarm_key = false;
  std::array<std::uint8_t, 16> swarm_key{};

  std::vector<Obstacle> obstacles;  // [[obstacle]]
  std::vector<Fault> faults;        // [[fault]] (sim_host/fault.hpp), in file order
};

// A scenario file that cannot be used. what() names the file, the line and the key:
// "scenarios/x.toml:12: swarm.agents: must be between 1 and 64".
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A value a command-line flag gives in place of a key of the file (swarm_sim --duration 20):
// it is checked exactly as the file's own value would be, so the file's limits are the
// flag's. The text is typed as the flag's value: an integer literal, else a number, else a
// string; an error names the flag and the key: "--duration nan: run.duration_s must be a
// finite number (got nan)".
struct ScenarioOverride {
  std::string flag;  // "--duration"
  std::string key;   // "run.duration_s"
  std::string text;  // as typed
};

// Reads and validates a file; throws ScenarioError. Unknown tables and keys are errors
// (a typo must not silently fall back to a default). max_agents is the firmware's capacity.
Scenario load_scenario(const std::string& path, std::uint32_t max_agents,
                       const std::vector<ScenarioOverride>& overrides = {});
Scenario parse_scenario(const std::string& toml_text, const std::string& path_for_errors,
                        std::uint32_t max_agents,
                        const std::vector<ScenarioOverride>& overrides = {});

// What is wrong with a SocketCAN interface name by the rule of [bus] interface (1 to 15
// letters, digits, '_', '-', '.'), or "" when it is fine; for flags that name interfaces.
std::string interface_name_problem(std::string_view name);

const char* to_string(Algorithm a);

}  // namespace swarm::sim
