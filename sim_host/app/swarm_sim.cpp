// swarm_sim: runs a scenario with one firmware instance per agent in lockstep and writes
// the candump log, the per-tick trace and the metrics summary.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "cli_flags.hpp"
#include "firmware/capacities.hpp"
#include "live_cli.hpp"
#include "sim_host/interrupt.hpp"
#include "sim_host/run.hpp"
#include "sim_host/run_outputs.hpp"
#include "sim_host/scenario.hpp"
#include "sim_host/simulation.hpp"

namespace {

// Exit codes (also in --help and README.md; the live modes' 5, 6 and 130 are in live_run.hpp).
constexpr int kExitOk = 0;
constexpr int kExitUsage = 2;        // bad flags, or a scenario file that cannot be used
constexpr int kExitOutput = 3;       // an output file could not be written
constexpr int kExitInternal = 4;     // anything else
constexpr int kExitBoundBroken = 7;  // the run completed but broke a safety bound

constexpr const char* kExitHelp =
    "Exit status: 0 run completed, every safety bound kept; 2 usage or scenario error; 3 "
    "output error; 4 internal error; 5 SocketCAN interface error or hosted nodes not up; 6 a "
    "hosted node failed mid-run; 7 the run completed but broke a safety bound (separation or "
    "clearance; metrics.json safety.bounds_kept is false); 130 interrupted (SIGINT/SIGTERM: "
    "the run stopped at a tick boundary, its outputs are whole and say so). An interrupted or "
    "failed run that also broke a bound exits with the interruption's or failure's status.";

std::string metres(const nlohmann::json& v) {
  if (!v.is_number()) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", v.get<double>());
  return buf;
}

std::string number(const nlohmann::json& v) {
  if (v.is_number_float()) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v.get<double>());
    return buf;
  }
  return v.is_number() ? v.dump() : "-";
}

// The one line --quiet keeps: how the run ended and whether it kept its safety bounds.
std::string summary_line(const nlohmann::json& m) {
  const nlohmann::json& run = m["run"];
  const nlohmann::json& s = m["safety"];
  std::string line = "swarm_sim: " + run.value("scenario", std::string()) + " (" +
                     run.value("algorithm", std::string()) + ", seed " + number(run["seed"]) +
                     "): " + run.value("end", std::string()) + ", " + number(run["ticks"]) +
                     " of " + number(run["planned_ticks"]) + " ticks; ";
  line += s.contains("min_separation_m")
              ? "min separation " + metres(s["min_separation_m"]) + " m (bound " +
                    number(s["separation_bound_m"]) + " m), "
              : "one agent, ";
  line += s.contains("min_clearance_m")
              ? "min clearance " + metres(s["min_clearance_m"]) + " m (bound " +
                    number(s["clearance_bound_m"]) + " m): "
              : "no obstacles: ";
  if (s.value("bounds_kept", false)) return line + "bounds kept";
  line += "SAFETY BOUND BROKEN:";
  const auto sep = s.value("separation_violation_ticks", std::uint64_t{0});
  const auto clr = s.value("clearance_violation_ticks", std::uint64_t{0});
  if (sep > 0) line += " separation for " + std::to_string(sep) + " agent-pair ticks";
  if (sep > 0 && clr > 0) line += ",";
  if (clr > 0) line += " clearance for " + std::to_string(clr) + " agent ticks";
  return line;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace swarm::sim;
  namespace cli = swarm::cli;
  CLI::App app{
      "Runs a DFRPSR swarm scenario: one firmware instance per agent, stepped in lockstep on a "
      "simulated CAN bus.\nWrites OUT/frames.log (candump -L), OUT/trace.csv, OUT/metrics.json "
      "and, last, OUT/manifest.json (the run identity and every output's size and SHA-256); "
      "outputs an earlier run left in OUT are removed first."};
  app.footer(std::string(kExitHelp) + "\nDecode the log with: swarm_decode OUT/frames.log");
  std::string scenario_path, out_dir, order = "in";
  std::string seed, duration, algorithm;
  unsigned threads = 1;
  bool quiet = false, no_trace = false;
  app.add_option("-s,--scenario", scenario_path, "scenario file (TOML)")
      ->required()
      ->check(cli::non_empty());
  app.add_option("-o,--out", out_dir, "output directory (default: out/<scenario name>)")
      ->check(cli::non_empty());
  // Scenario keys: checked by the scenario reader, with the file's limits.
  auto* seed_opt = app.add_option("--seed", seed, "override the scenario's run.seed (0..2^63-1)")
                       ->option_text("N");
  auto* dur_opt =
      app.add_option("--duration", duration,
                     "override the scenario's run.duration_s, seconds (> 0 and <= 100000)")
          ->option_text("S");
  auto* alg_opt = app.add_option("--algorithm", algorithm,
                                 "override the scenario's run.algorithm (dfrpsr or sense_avoid)")
                      ->option_text("NAME");
  app.add_option(
         "--threads", threads,
         "threads for the per-agent work of a tick (sensors, controllers, plant, recorder); "
         "the outputs are the same bytes for any count")
      ->check(CLI::Range(1u, 64u));
  app.add_option("--order", order, "controller step order within a tick")
      ->check(CLI::IsMember({"in", "shuffled"}));
  app.add_flag("--no-trace", no_trace, "do not write trace.csv");
  app.add_flag("-q,--quiet", quiet,
               "no progress lines; the one-line summary (how the run ended, the safety bounds) "
               "is still printed");
  LiveCli live;
  add_live_options(app, live);
  try {
    swarm::cli::parse(app, argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitUsage;
  }

  std::vector<ScenarioOverride> overrides;
  if (seed_opt->count() > 0) overrides.push_back({"--seed", "run.seed", seed});
  if (dur_opt->count() > 0) overrides.push_back({"--duration", "run.duration_s", duration});
  if (alg_opt->count() > 0) overrides.push_back({"--algorithm", "run.algorithm", algorithm});
  Scenario scenario;
  try {
    scenario =
        load_scenario(scenario_path, static_cast<std::uint32_t>(swarm::fw::kMaxAgents), overrides);
  } catch (const ScenarioError& e) {
    std::fprintf(stderr, "swarm_sim: %s\n", e.what());
    return kExitUsage;
  }
  if (out_dir.empty()) out_dir = "out/" + scenario.name;

  // From here on a signal ends the run at a tick boundary (all modes).
  InterruptGuard interrupt_guard;
  int status = kExitOk;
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
    const auto removed_note = [&](const std::vector<std::string>& removed) {
      if (quiet || removed.empty()) return;
      std::string names;
      for (const std::string& n : removed) names += (names.empty() ? "" : ", ") + n;
      std::fprintf(stderr, "swarm_sim: removed the outputs of an earlier run from %s: %s\n",
                   out_dir.c_str(), names.c_str());
    };
    nlohmann::json m;
    std::string error, link;
    if (live.active()) {
      LiveOutcome r = run_live_cli(live, scenario, scenario_path, options, ro, observer);
      removed_note(r.removed);
      status = r.status;
      error = r.error;
      link = r.link_summary;
      m = std::move(r.metrics);
    } else {
      removed_note(remove_earlier_outputs(out_dir, true));
      m = run_scenario(scenario, options, ro, observer);
      if (m["run"]["end"] == to_string(RunEnd::Interrupted)) status = kExitInterrupted;
    }
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    if (!quiet && m.contains("run")) {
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
    if (m.contains("run")) std::fprintf(stderr, "%s\n", summary_line(m).c_str());
    if (!link.empty()) std::fprintf(stderr, "swarm_sim: %s\n", link.c_str());
    if (!error.empty()) std::fprintf(stderr, "swarm_sim: %s\n", error.c_str());
    if (status == kExitOk && m.contains("safety") && !m["safety"].value("bounds_kept", true)) {
      status = kExitBoundBroken;
    }
  } catch (const ScenarioError& e) {
    std::fprintf(stderr, "swarm_sim: %s\n", e.what());
    return kExitUsage;
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "swarm_sim: %s\n", e.what());
    return kExitOutput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "swarm_sim: internal error: %s\n", e.what());
    return kExitInternal;
  }
  return status;
}
