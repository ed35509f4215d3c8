// Bus bits per scenario: a deterministic count (docs/PERFORMANCE.md, "Deterministic counts")
// that must not grow past its bound in tests/data/perf_counts.json. Every bit on the wire,
// stuff bits and interframe space included (metrics.json's bus.bits), for whole runs of the
// reference scenario, the 16-agent V flight and a 64-agent V flight: a message that starts
// going out more often, or a frame that grows, shows here before a real bus saturates.
#include <gtest/gtest.h>

#include <fstream>
#include <iostream>

#include "run_helpers.hpp"

namespace {

nlohmann::json bound(const std::string& key) {
  std::ifstream in(std::string(SWARM_SOURCE_DIR) + "/tests/data/perf_counts.json");
  return nlohmann::json::parse(in)["bus_bits"][key];
}

void check(const std::string& key, swarm::sim::Scenario s) {
  swarm::sim::RecorderOptions out;
  out.out_dir = swarm::test::out_dir("bus_bits_" + key);
  out.trace = false;
  const nlohmann::json m = swarm::sim::run_scenario(s, {swarm::sim::StepOrder::InOrder, 2}, out);
  const auto bits = m["bus"]["bits"].get<std::uint64_t>();
  const auto frames = m["bus"]["frames"].get<std::uint64_t>();
  const nlohmann::json b = bound(key);
  std::cout << key << ": " << frames << " frames, " << bits << " bits, load "
            << m["bus"]["load"].get<double>() << "\n";
  EXPECT_EQ(m["run"]["end"], "complete");
  EXPECT_LE(bits, b["max_bits"].get<std::uint64_t>()) << "more bits on the bus than bounded";
  EXPECT_LE(frames, b["max_frames"].get<std::uint64_t>()) << "more frames than bounded";
  EXPECT_LE(m["bus"]["load"].get<double>(), b["max_load"].get<double>());
}

}  // namespace

TEST(BusBits, ReferenceScenario) {
  check("paper", swarm::test::scenario("scenarios/paper.toml"));
}

TEST(BusBits, VFlight16) {
  check("v_flight_16", swarm::test::scenario("scenarios/v_flight_16.toml"));
}

TEST(BusBits, VFlight64) {
  swarm::sim::Scenario s = swarm::test::scenario("scenarios/v_flight_16.toml");
  s.name = "v_flight_64";
  s.agents = 64;
  s.duration_s = 20.0;
  check("v_flight_64_20s", s);
}
