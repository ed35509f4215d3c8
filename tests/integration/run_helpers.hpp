#pragma once
// Shared by the integration tests: scenario paths, output folders and file comparison.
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

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace swarm::test
