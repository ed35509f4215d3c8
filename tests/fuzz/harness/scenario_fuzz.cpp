// libFuzzer harness of the scenario reader (docs/FUZZING.md): the input is a scenario file's
// text, parsed by exactly the function swarm_sim, swarm_node and swarm_pil_record use
// (sim::parse_scenario). Beyond "no crash, no sanitizer report" it aborts (a finding) when
//   - the reader throws anything but sim::ScenarioError (an uncaught std::out_of_range or a
//     toml++ exception would end a user's run with a stack trace instead of file:line: key);
//   - the message of a ScenarioError does not start with the file's name and a colon, is not
//     one line of printable ASCII, or is longer than kMaxMessage (what it quotes of the input
//     is escaped and cut: tools/text_escape.hpp);
//   - a scenario it accepts breaks a bound the rest of the program relies on (agents within
//     1..kMaxAgents, a positive step, finite durations, a route), or cannot be flown: every
//     agent's configuration (sim::agent_config) and a Simulation are built and stepped for a
//     few ticks, so an accepted file with, say, a degenerate obstacle or an extreme rate
//     period is caught where it would crash the simulator rather than where it was read.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "firmware/capacities.hpp"
#include "sim_host/agent_setup.hpp"
#include "sim_host/scenario.hpp"
#include "sim_host/simulation.hpp"

namespace {

using namespace swarm;

constexpr const char* kPath = "fuzz.toml";
constexpr std::size_t kMaxMessage = 1024;
constexpr std::uint64_t kTicksRun = 4;

void check(bool ok) {
  if (!ok) std::abort();
}

void check_message(const std::string& what) {
  const std::string prefix = std::string(kPath) + ":";
  check(what.compare(0, prefix.size(), prefix) == 0);
  check(what.size() <= kMaxMessage);
  for (const char c : what) check(c >= 0x20 && c < 0x7f);
}

void check_accepted(const sim::Scenario& s) {
  check(s.agents >= 1 && s.agents <= fw::kMaxAgents);
  check(s.step_ms > 0);
  check(std::isfinite(s.duration_s) && s.duration_s > 0.0);
  check(!s.route.empty());
  for (std::size_t i = 0; i < s.agents; ++i) {
    const fw::AgentConfig cfg = sim::agent_config(s, i);
    check(cfg.id == i + 1 && cfg.agent_count == s.agents);
  }
  sim::Simulation sim(s, sim::SimulationOptions{});
  std::vector<sim::DeliveredFrame> delivered;
  for (std::uint64_t t = 0; t < kTicksRun && !sim.finished(); ++t) sim.step(delivered);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const sim::Scenario s = sim::parse_scenario(text, kPath, fw::kMaxAgents);
    check_accepted(s);
  } catch (const sim::ScenarioError& e) {
    check_message(e.what());
  }
  return 0;
}
