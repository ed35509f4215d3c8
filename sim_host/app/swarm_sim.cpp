// swarm_sim: runs a scenario with one firmware instance per agent in lockstep and writes
// the candump log, the per-tick trace and the metrics summary.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "firmware/capacities.hpp"
#include "live_cli.hpp"
#include "sim_host/run.hpp"
#include "sim_host/scenario.hpp"
#include "sim_host/simulation.hpp"

namespace {

// Exit codes (also in --help).
constexpr int kExitOk = 0;
constexpr int kExitUsage = 2;     // bad flags, or a scenario file that cannot be used
constexpr int kExitOutput = 3;    // an output file could not be written
constexpr int kExitInternal = 4;  // anything else

}  // namespace

int main(int argc, char** argv) {
  using namespace swarm::sim;
  CLI::App app{
      "Runs a DFRPSR swarm scenario: one firmware instance per agent, stepped in lockstep on a "
      "simulated CAN bus.\nWrites OUT/frames.log (candump -L), OUT/trace.csv, OUT/metrics.json."};
  app.footer(
      "Exit status: 0 run completed, 2 usage or scenario error, 3 output error, 4 internal "
      "error, 5 SocketCAN interface error or hosted nodes not up, 6 a hosted node failed "
      "mid-run, 130 interrupted.\nDecode the log with: swarm_decode OUT/frames.log");
  std::string scenario_path, out_dir, order = "in";
  std::uint64_t seed = 0;
  double duration = 0;
  unsigned threads = 1;
  bool quiet = false, no_trace = false;
  app.add_option("-s,--scenario", scenario_path, "scenario file (TOML)")->required();
  app.add_option("-o,--out", out_dir, "output directory (default: out/<scenario name>)");
  auto* seed_opt = app.add_option("--seed", seed, "override the scenario's seed");
  auto* dur_opt = app.add_option("--duration", duration, "override the simulated duration, seconds")
                      ->check(CLI::PositiveNumber);
  app.add_option("--threads", threads, "threads stepping the controllers")
      ->check(CLI::Range(1u, 64u));
  app.add_option("--order", order, "controller step order within a tick")
      ->check(CLI::IsMember({"in", "shuffled"}));
  std::string algorithm;
  app.add_option("--algorithm", algorithm, "override the scenario's algorithm")
      ->check(CLI::IsMember({"dfrpsr", "sense_avoid"}));
  app.add_flag("--no-trace", no_trace, "do not write trace.csv");
  app.add_flag("-q,--quiet", quiet, "no progress lines");
  LiveCli live;
  add_live_options(app, live);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitUsage;
  }

  Scenario scenario;
  try {
    scenario = load_scenario(scenario_path, static_cast<std::uint32_t>(swarm::fw::kMaxAgents));
  } catch (const ScenarioError& e) {
    std::fprintf(stderr, "swarm_sim: %s\n", e.what());
    return kExitUsage;
  }
  if (seed_opt->count() > 0) scenario.seed = seed;
  if (dur_opt->count() > 0) scenario.duration_s = duration;
  if (!algorithm.empty()) {
    scenario.algorithm = algorithm == "sense_avoid" ? Algorithm::SenseAvoid : Algorithm::Dfrpsr;
  }
  if (out_dir.empty()) out_dir = "out/" + scenario.name;

  try {
    SimulationOptions options;
    options.threads = threads;
    options.order = order == "shuffled" ? StepOrder::Shuffled : StepOrder::InOrder;
    RecorderOptions ro;
    ro.out_dir = out_dir;
    ro.trace = !no_trace;
    const auto wall_start = std::chrono::steady_clock::now();
    double simulated_s = 0;
    const auto observer = [&](const Simulation& sim) {
      simulated_s = sim.time_s();
      const std::uint64_t every = std::max<std::uint64_t>(1, sim.total_ticks() / 10);
      if (!quiet && sim.tick() % every == 0) {
        std::fprintf(
            stderr, "swarm_sim: %s t=%.1f/%.1f s (%3.0f%%), %llu frames\n", scenario.name.c_str(),
            sim.time_s(), scenario.duration_s,
            100.0 * static_cast<double>(sim.tick()) / static_cast<double>(sim.total_ticks()),
            static_cast<unsigned long long>(sim.bus().stats().frames));
      }
      return true;
    };
    nlohmann::json m;
    if (live.active()) {
      LiveOutcome r = run_live_cli(live, scenario, scenario_path, options, ro, observer);
      if (r.status != 0) {
        std::fprintf(stderr, "swarm_sim: %s\n", r.error.c_str());
        return r.status;
      }
      m = std::move(r.metrics);
    } else {
      m = run_scenario(scenario, options, ro, observer);
    }
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    if (!quiet) {
      std::fprintf(stderr,
                   "swarm_sim: done in %.2f s wall (real-time factor %.0f); outputs in %s\n"
                   "swarm_sim: min separation %s m, slot error max %s m after %.0f s\n",
                   wall, wall > 0 ? simulated_s / wall : 0.0, out_dir.c_str(),
                   m["safety"].contains("min_separation_m")
                       ? m["safety"]["min_separation_m"].dump().c_str()
                       : "-",
                   m["formation"]["slot_error_m"].value("max", 0.0) == 0.0
                       ? "-"
                       : m["formation"]["slot_error_m"]["max"].dump().c_str(),
                   ro.settle_s);
    }
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "swarm_sim: %s\n", e.what());
    return kExitOutput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "swarm_sim: internal error: %s\n", e.what());
    return kExitInternal;
  }
  return kExitOk;
}
