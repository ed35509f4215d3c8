// The [firmware] table: every AgentConfig tuning field set from a scenario file, AgentConfig's
// defaults when absent, the same file:line:key errors as every other key, and
// scenarios/README.md checked against the parameter list.
#include "sim_host/firmware_parameters.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "sim_host/agent_setup.hpp"
#include "sim_host/scenario.hpp"

namespace swarm::sim {
namespace {

constexpr std::uint32_t kMaxAgents = 64;
const std::string kRequired =
    "[scenario]\nname = \"t\"\n[swarm]\nagents = 3\n[mission]\nroute = [[100, 0]]\n";

Scenario parse(const std::string& text) {
  return parse_scenario(text, "t.toml", kMaxAgents);
}

std::string error_of(const std::string& text) {
  try {
    parse(text);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(FirmwareParameters, AbsentKeysGiveAgentConfigDefaults) {
  const Scenario s = parse(kRequired);
  const fw::AgentConfig d{};
  const fw::AgentConfig c = agent_config(s, 1);
  EXPECT_EQ(c.waypoint_radius_m, d.waypoint_radius_m);
  EXPECT_EQ(c.slot_gain_per_s, d.slot_gain_per_s);
  EXPECT_EQ(c.separation_gain_per_s, d.separation_gain_per_s);
  EXPECT_EQ(c.avoid_half_width_m, d.avoid_half_width_m);
  EXPECT_EQ(c.gap_lookahead_m, d.gap_lookahead_m);
  EXPECT_EQ(c.exit_margin_m, d.exit_margin_m);
  EXPECT_EQ(c.detection_range_m, d.detection_range_m);
  EXPECT_EQ(c.obstacle_split_m, d.obstacle_split_m);
  EXPECT_EQ(c.same_gap_lateral_m, d.same_gap_lateral_m);
  EXPECT_EQ(c.same_gap_along_m, d.same_gap_along_m);
  EXPECT_EQ(c.neighbour_reach_m, d.neighbour_reach_m);
  EXPECT_EQ(c.queue_arrived_m, d.queue_arrived_m);
  EXPECT_EQ(c.link_loss_hold_s, d.link_loss_hold_s);
  EXPECT_EQ(c.registration_work_per_step, d.registration_work_per_step);
  EXPECT_EQ(c.slot_frames_per_tick, d.slot_frames_per_tick);
  EXPECT_EQ(c.slot_repeats, d.slot_repeats);
  // The tick periods at the default 20 ms step are AgentConfig's.
  EXPECT_EQ(c.state_period_ticks, d.state_period_ticks);
  EXPECT_EQ(c.heartbeat_period_ticks, d.heartbeat_period_ticks);
  EXPECT_EQ(c.offline_after_ticks, d.offline_after_ticks);
  EXPECT_EQ(c.state_stale_after_ticks, d.state_stale_after_ticks);
  // The paper's parameters and the vehicle's limits: also AgentConfig's defaults.
  EXPECT_EQ(c.safe_dist_m, d.safe_dist_m);
  EXPECT_EQ(c.queue_spacing_m, d.queue_spacing_m);
  EXPECT_EQ(c.slot_tolerance_m, d.slot_tolerance_m);
  EXPECT_EQ(c.separation_m, d.separation_m);
  EXPECT_EQ(c.cruise_speed_mps, d.cruise_speed_mps);
  EXPECT_EQ(c.max_speed_mps, d.max_speed_mps);
  EXPECT_EQ(c.max_accel_mps2, d.max_accel_mps2);
}

// The controller's tuning fields, for comparisons.
std::vector<double> tuning(const fw::AgentConfig& c) {
  return {c.waypoint_radius_m,
          c.slot_gain_per_s,
          c.separation_gain_per_s,
          c.avoid_half_width_m,
          c.gap_lookahead_m,
          c.exit_margin_m,
          c.detection_range_m,
          c.obstacle_split_m,
          c.same_gap_lateral_m,
          c.same_gap_along_m,
          c.neighbour_reach_m,
          c.queue_arrived_m,
          c.link_loss_hold_s,
          static_cast<double>(c.registration_work_per_step),
          static_cast<double>(c.slot_frames_per_tick),
          static_cast<double>(c.slot_repeats),
          static_cast<double>(c.state_period_ticks),
          static_cast<double>(c.heartbeat_period_ticks),
          static_cast<double>(c.offline_after_ticks),
          static_cast<double>(c.state_stale_after_ticks)};
}

TEST(FirmwareParameters, EveryKeyReachesTheAgentConfig) {
  // Each key set to a value inside its range and unlike its default; the controller's
  // configuration must change (and only by that key's parameter).
  const Scenario base = parse(kRequired);
  const std::vector<double> d = tuning(agent_config(base, 0));
  ASSERT_EQ(d.size(), firmware_parameters().size());
  std::size_t index = 0;
  for (const FirmwareParameter& p : firmware_parameters()) {
    const double def = p.get(base);
    double v = p.integer ? std::floor(def / 2.0) + 1.0 : def * 0.5 + 0.25;
    if (p.integer && v == def) v = def + 1.0;
    if (std::string(p.key) == "offline_after_ms") v = 2000;  // still above the heartbeat
    ASSERT_GE(v, p.lo) << p.key;
    ASSERT_LE(v, p.hi) << p.key;
    std::ostringstream text;
    text << kRequired << "[firmware]\n" << p.key << " = " << std::setprecision(17) << v << "\n";
    const Scenario s = parse(text.str());
    EXPECT_EQ(p.get(s), p.integer ? v : static_cast<double>(static_cast<float>(v))) << p.key;
    const std::vector<double> c = tuning(agent_config(s, 0));
    for (std::size_t k = 0; k < c.size(); ++k) {
      // The table's order is tuning()'s: the key's own field changes, no other.
      if (k == index) {
        EXPECT_NE(c[k], d[k]) << p.key << " did not reach AgentConfig";
      } else {
        EXPECT_EQ(c[k], d[k]) << p.key << " changed field " << k;
      }
    }
    ++index;
  }
}

TEST(FirmwareParameters, PeriodsKeepTheirTimeAtAnotherStep) {
  const Scenario s = parse(kRequired + "[run]\nstep_ms = 10\n[firmware]\nstate_period_ms = 250\n");
  const fw::AgentConfig c = agent_config(s, 0);
  EXPECT_EQ(c.state_period_ticks, 25u);
  EXPECT_EQ(c.heartbeat_period_ticks, 100u);  // the default 1000 ms
}

TEST(FirmwareParameters, ErrorsNameFileLineAndKey) {
  EXPECT_EQ(error_of(kRequired + "[firmware]\nslot_gain_per_s = 0\n"),
            "t.toml:8: firmware.slot_gain_per_s: must be > 0 and <= 100 (got 0)");
  EXPECT_EQ(error_of(kRequired + "[firmware]\nslot_repeats = 2.5\n"),
            "t.toml:8: firmware.slot_repeats: must be an integer (got 2.5)");
  EXPECT_EQ(error_of(kRequired + "[firmware]\nslot_frames_per_tick = 17\n"),
            "t.toml:8: firmware.slot_frames_per_tick: must be between 1 and 16 (got 17)");
  EXPECT_EQ(error_of(kRequired + "[firmware]\nslot_gain_per_sec = 1\n"),
            "t.toml:8: firmware.slot_gain_per_sec: unknown key (did you mean 'slot_gain_per_s'?)");
  const std::string e = error_of(kRequired + "[firmware]\noffline_after_ms = 1000\n");
  EXPECT_EQ(e.rfind("t.toml:8: firmware.offline_after_ms: must be longer than "
                    "firmware.heartbeat_period_ms (1000)",
                    0),
            0u)
      << e;
}

// scenarios/README.md's [firmware] table lists exactly the parameters, with their defaults and
// ranges: the document is checked against the one list.
TEST(ScenarioReadme, FirmwareTableMatchesTheParameters) {
  std::ifstream f(std::string(SWARM_SCENARIO_DIR) + "/README.md");
  ASSERT_TRUE(f) << "cannot read scenarios/README.md";
  std::string line;
  bool in = false;
  std::map<std::string, std::pair<std::string, std::string>> rows;  // key -> default, valid
  while (std::getline(f, line)) {
    if (line.rfind("### ", 0) == 0) in = line.find("`[firmware]`") != std::string::npos;
    if (!in || line.rfind("| `", 0) != 0) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line.substr(1));
    std::string cell;
    while (std::getline(ss, cell, '|')) {
      const auto b = cell.find_first_not_of(' ');
      const auto e = cell.find_last_not_of(' ');
      cells.push_back(b == std::string::npos ? "" : cell.substr(b, e - b + 1));
    }
    ASSERT_GE(cells.size(), 5u) << line;
    rows[cells[0].substr(1, cells[0].size() - 2)] = {cells[3], cells[4]};
  }
  const Scenario d = parse(kRequired);
  for (const FirmwareParameter& p : firmware_parameters()) {
    const auto it = rows.find(std::string(p.key));
    ASSERT_NE(it, rows.end()) << p.key << " is not in scenarios/README.md's [firmware] table";
    const double readme_default = std::stod(it->second.first);
    if (p.integer) {
      EXPECT_EQ(readme_default, p.get(d)) << p.key;
    } else {
      EXPECT_EQ(static_cast<float>(readme_default), static_cast<float>(p.get(d))) << p.key;
    }
    std::ostringstream valid;
    valid << (p.lo_inclusive ? "[" : "(") << p.lo << ", " << std::fixed;
    valid.unsetf(std::ios::floatfield);
    valid << static_cast<long long>(p.hi) << "]";
    EXPECT_EQ(it->second.second, valid.str()) << p.key;
    rows.erase(it);
  }
  for (const auto& [key, unused] : rows) ADD_FAILURE() << key << ": documented, not a parameter";
}

}  // namespace
}  // namespace swarm::sim
