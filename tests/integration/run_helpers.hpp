#pragma once
// Shared by the integration tests: scenario paths, output folders and file comparison.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "firmware/capacities.hpp"
#include "sim_host/run.hpp"
#include "sim_host/scenario.hpp"

namespace swarm::test {

inline sim::Scenario scenario(const std::string& relative) {
  return sim::load_scenario(std::string(SWARM_SOURCE_DIR) + "/" + relative,
                            static_cast<std::uint32_t>(fw::kMaxAgents));
}

inline std::string out_dir(const std::string& name) {
  const std::filesystem::path p = std::filesystem::path(SWARM_TEST_OUT_DIR) / name;
  std::filesystem::remove_all(p);
  return p.string();
}

// Flies `s` through run_scenario with outputs under out_dir(name), without trace.csv (these
// tests assert on metrics.json and on what the observer sees every tick).
inline nlohmann::json fly_without_trace(const sim::Scenario& s, const std::string& name,
                                        const sim::TickObserver& observer = {}) {
  sim::RecorderOptions out;
  out.out_dir = out_dir(name);
  out.trace = false;
  return sim::run_scenario(s, {}, out, observer);
}

// A fault-campaign scene as the campaign tool wrote it (tests/integration/data/
// faults_<scene>.toml), cut to `duration_s` and flown without trace under out_dir(prefix_scene);
// its outcome printed in one line, for the log of a failing run.
inline nlohmann::json fly_campaign_scene(const std::string& scene, double duration_s,
                                         const std::string& prefix) {
  auto s = scenario("tests/integration/data/faults_" + scene + ".toml");
  s.duration_s = duration_s;
  auto m = fly_without_trace(s, prefix + "_" + scene);
  const auto& mission = m["mission"];
  const auto& safety = m["safety"];
  std::printf("%s: gap exit %s s, destination %s s, min separation %.3f m, min clearance %.3f m\n",
              scene.c_str(), mission["gap_exit_t_s"].dump().c_str(),
              mission["destination_t_s"].dump().c_str(), safety["min_separation_m"].get<double>(),
              safety["min_clearance_m"].get<double>());
  return m;
}

// Both bounds kept over the whole run: the flag and each bound's count of violating ticks.
inline void expect_bounds_kept(const nlohmann::json& safety) {
  EXPECT_TRUE(safety["bounds_kept"].get<bool>()) << safety.dump();
  EXPECT_EQ(safety["separation_violation_ticks"].get<int>(), 0);
  EXPECT_EQ(safety["clearance_violation_ticks"].get<int>(), 0);
}

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace swarm::test
