// Straight V flights of 5 and 16 agents for 120 s simulated: the followers hold their slots
// and keep their distance. Bounds (stated in docs/PERFORMANCE.md as well):
//   steady-state slot error (after 20 s)   <= 0.25 m, every follower, every tick
//   minimum inter-agent distance            >= 0.9 x spacing (geometry kept), and above the
//                                              scenario's separation bound
#include <gtest/gtest.h>

#include "run_helpers.hpp"

namespace {

using swarm::sim::RecorderOptions;
using swarm::sim::SimulationOptions;

constexpr double kSlotErrorBoundM = 0.25;

void fly_straight_v(const char* file, const char* name, unsigned expected_agents) {
  const swarm::sim::Scenario s = swarm::test::scenario(file);
  ASSERT_EQ(s.agents, expected_agents);
  ASSERT_GE(s.duration_s, 120.0);
  ASSERT_TRUE(s.obstacles.empty());
  RecorderOptions out;
  out.out_dir = swarm::test::out_dir(name);
  out.trace = false;
  const nlohmann::json m = swarm::sim::run_scenario(s, SimulationOptions{}, out);

  EXPECT_EQ(m["ticks"].get<std::uint64_t>(),
            static_cast<std::uint64_t>(s.duration_s * 1000 / s.step_ms));
  const auto& err = m["formation"]["slot_error_m"];
  ASSERT_GT(err["samples"].get<std::uint64_t>(), 0u);
  EXPECT_LE(err["max"].get<double>(), kSlotErrorBoundM) << err.dump();
  EXPECT_LE(m["formation"]["final_slot_error_max_m"].get<double>(), kSlotErrorBoundM);

  const double min_sep = m["safety"]["min_separation_m"].get<double>();
  EXPECT_GE(min_sep, 0.9 * s.spacing_m);
  EXPECT_GE(min_sep, s.separation_m);
  EXPECT_EQ(m["safety"]["separation_violation_ticks"].get<std::uint64_t>(), 0u);

  // A healthy bus: nothing dropped, nothing rejected, every agent heard everyone.
  EXPECT_EQ(m["bus"]["tx_dropped"].get<std::uint64_t>(), 0u);
  EXPECT_EQ(m["bus"]["rx_dropped"].get<std::uint64_t>(), 0u);
  for (const auto& a : m["agent_diagnostics"]) {
    EXPECT_TRUE(a["rx_rejected"].empty()) << a.dump();
    EXPECT_EQ(a["rx_lost"].get<std::uint64_t>(), 0u);
    EXPECT_EQ(a["overruns"].get<std::uint64_t>(), 0u);
    EXPECT_EQ(a["leader_lost_steps"].get<std::uint64_t>(), 0u);
    // The whole swarm moved on: everyone flew (about) the leader's distance.
    EXPECT_NEAR(a["path_length_m"].get<double>(),
                m["agent_diagnostics"][0]["path_length_m"].get<double>(), 1.0);
  }
}

}  // namespace

TEST(VFlight, FiveAgents120s) {
  fly_straight_v("scenarios/v_flight_5.toml", "v5", 5);
}

TEST(VFlight, SixteenAgents120s) {
  fly_straight_v("scenarios/v_flight_16.toml", "v16", 16);
}
