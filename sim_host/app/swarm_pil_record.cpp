// swarm_pil_record: runs a scenario in the lockstep simulator and records, for the chosen
// agents, every tick's HAL inputs and outputs into processor-in-the-loop traces
// (pil/include/pil/trace_format.hpp), for swarm_fw_pil.elf to replay under QEMU (docs/MCU.md).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <memory>
#include <string>
#include <vector>

#include "cli_flags.hpp"
#include "firmware/capacities.hpp"
#include "sim_host/pil.hpp"
#include "sim_host/scenario.hpp"

namespace {

constexpr int kExitOk = 0;
constexpr int kExitUsage = 2;
constexpr int kExitOutput = 3;

std::string path_for(const std::string& pattern, unsigned agent) {
  std::string p = pattern;
  const auto at = p.find("{agent}");
  if (at != std::string::npos) p.replace(at, 7, std::to_string(agent));
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace swarm::sim;
  CLI::App app{
      "Records processor-in-the-loop traces: the HAL inputs (clock, localization, range scan, "
      "received frames) and outputs (motion setpoint, sent frames) of chosen agents, tick by "
      "tick, from a lockstep run of a scenario."};
  app.footer("Exit status: 0 recorded, 2 usage or scenario error, 3 output error.");
  std::string scenario_path, out, duration, swarm_size;
  std::vector<unsigned> agents;
  bool quiet = false;
  app.add_option("-s,--scenario", scenario_path, "scenario file (TOML)")
      ->required()
      ->check(swarm::cli::non_empty());
  app.add_option("-a,--agent", agents, "agent ID to record (repeatable)")->required();
  app.add_option("-o,--out", out,
                 "trace file; {agent} is replaced by the agent ID (required with several agents)")
      ->required()
      ->check(swarm::cli::non_empty());
  // Scenario keys: checked by the scenario reader, with the file's limits.
  auto* dur_opt = app.add_option("--duration", duration,
                                 "override the scenario's run.duration_s, seconds (> 0 and <= "
                                 "100000)")
                      ->option_text("S");
  auto* size_opt =
      app.add_option("--agents", swarm_size,
                     "override the scenario's swarm.agents (1 to SWARM_MAX_AGENTS; the V grows "
                     "along its legs; for step budgets at the firmware's capacity)")
          ->option_text("N");
  app.add_flag("-q,--quiet", quiet, "no summary lines");
  try {
    swarm::cli::parse(app, argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitUsage;
  }
  if (agents.size() > 1 && out.find("{agent}") == std::string::npos) {
    std::fprintf(stderr, "swarm_pil_record: --out needs {agent} when recording several agents\n");
    return kExitUsage;
  }

  std::vector<ScenarioOverride> overrides;
  if (dur_opt->count() > 0) overrides.push_back({"--duration", "run.duration_s", duration});
  if (size_opt->count() > 0) overrides.push_back({"--agents", "swarm.agents", swarm_size});
  Scenario scenario;
  try {
    scenario =
        load_scenario(scenario_path, static_cast<std::uint32_t>(swarm::fw::kMaxAgents), overrides);
  } catch (const ScenarioError& e) {
    std::fprintf(stderr, "swarm_pil_record: %s\n", e.what());
    return kExitUsage;
  }
  std::vector<std::uint8_t> ids;
  for (unsigned a : agents) {
    if (a < 1 || a > scenario.agents) {
      std::fprintf(stderr, "swarm_pil_record: --agent %u: the swarm has agents 1..%u\n", a,
                   scenario.agents);
      return kExitUsage;
    }
    ids.push_back(static_cast<std::uint8_t>(a));
  }

  try {
    std::vector<std::unique_ptr<pil::FileSink>> files;
    std::vector<swarm::pil::ByteSink*> sinks;
    for (unsigned a : agents) {
      files.push_back(std::make_unique<pil::FileSink>(path_for(out, a)));
      sinks.push_back(files.back().get());
    }
    const std::uint64_t ticks = pil::record_scenario(scenario, ids, sinks);
    for (std::size_t k = 0; k < files.size(); ++k) {
      if (!files[k]->close()) {
        std::fprintf(stderr, "swarm_pil_record: %s: write failed\n",
                     path_for(out, agents[k]).c_str());
        return kExitOutput;
      }
      if (!quiet) {
        std::fprintf(stderr, "swarm_pil_record: %s (%u agents) agent %u: %llu ticks -> %s\n",
                     scenario.name.c_str(), scenario.agents, agents[k],
                     static_cast<unsigned long long>(ticks), path_for(out, agents[k]).c_str());
      }
    }
  } catch (const ScenarioError& e) {
    std::fprintf(stderr, "swarm_pil_record: %s\n", e.what());
    return kExitUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "swarm_pil_record: %s\n", e.what());
    return kExitOutput;
  }
  return kExitOk;
}
