#include "sim_host/live_run.hpp"

#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "sim_host/socketcan_link.hpp"

namespace swarm::sim {
namespace {

volatile std::sig_atomic_t g_interrupted = 0;

extern "C" void on_interrupt(int) {
  g_interrupted = 1;
}

// SIGINT/SIGTERM end the run between two ticks, so the logs end cleanly and the nodes are told.
class InterruptGuard {
 public:
  InterruptGuard() {
    g_interrupted = 0;
    old_int_ = std::signal(SIGINT, on_interrupt);
    old_term_ = std::signal(SIGTERM, on_interrupt);
  }
  ~InterruptGuard() {
    std::signal(SIGINT, old_int_);
    std::signal(SIGTERM, old_term_);
  }
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;

 private:
  void (*old_int_)(int) = nullptr;
  void (*old_term_)(int) = nullptr;
};

void write_json(const std::string& dir, const char* name, const nlohmann::json& j) {
  const std::string path = (std::filesystem::path(dir) / name).string();
  std::ofstream out(path, std::ios::out | std::ios::trunc);
  out << j.dump(2) << '\n';
  if (!out) throw std::runtime_error(path + ": write failed");
}

TickObserver interruptible(const TickObserver& observer) {
  return [observer](const Simulation& sim) {
    if (g_interrupted != 0) return false;
    return !observer || observer(sim);
  };
}

LiveOutcome run_mirror(const Scenario& scenario, const SimulationOptions& options,
                       const RecorderOptions& outputs, const TickObserver& observer,
                       const LiveOptions& live) {
  LiveOutcome out;
  SocketCanGateway gateway;
  if (!gateway.open(live.can, live.filter, out.error)) {
    out.status = kExitInterface;
    return out;
  }
  MirrorHooks hooks(gateway, live.lockstep.realtime, scenario.step_ms);
  InterruptGuard guard;
  out.metrics = run_scenario(scenario, options, outputs, interruptible(observer), hooks);
  nlohmann::json j = {{"mode", "mirror"},
                      {"interface", live.can},
                      {"completed", hooks.error().empty() && g_interrupted == 0},
                      {"error", hooks.error()},
                      {"swarm_bus", hooks.stats().json()}};
  write_json(outputs.out_dir, "live.json", j);
  if (!hooks.error().empty()) {
    out.status = kExitInterface;
    out.error = hooks.error();
  } else if (g_interrupted != 0) {
    out.status = kExitInterrupted;
    out.error = "interrupted; outputs cover the ticks run";
  }
  return out;
}

LiveOutcome run_hosted(const Scenario& scenario, const SimulationOptions& options,
                       const RecorderOptions& outputs, const TickObserver& observer,
                       const LiveOptions& live) {
  LiveOutcome out;
  SocketCanGateway gateway;
  if (!gateway.open(live.can, live.filter, out.error)) {
    out.status = kExitInterface;
    return out;
  }
  std::error_code ec;
  std::filesystem::create_directories(outputs.out_dir, ec);
  NodeProcesses processes;
  SocketCanNodeLink link;
  if (!link.open(live.plant, scenario.agents, live.spawn.empty() ? nullptr : &processes,
                 out.error)) {
    out.status = kExitInterface;
    return out;
  }
  if (!live.spawn.empty() &&
      !processes.spawn(live.spawn, live.node_args, scenario.agents, outputs.out_dir, out.error)) {
    out.status = kExitInterface;
    return out;
  }
  LockstepOptions lockstep = live.lockstep;
  if (!lockstep.log) {
    lockstep.log = [](const std::string& s) { std::fprintf(stderr, "swarm_sim: %s\n", s.c_str()); };
  }
  LockstepMaster master(scenario, live.config_digest, link, &gateway, lockstep);
  InterruptGuard guard;
  const auto report = [&](bool completed) {
    nlohmann::json j = master.json();
    j["interface"] = live.can;
    j["plant_interface"] = live.plant;
    j["completed"] = completed;
    if (processes.count() > 0) {
      nlohmann::json outcomes = nlohmann::json::array();
      for (const std::string& s : processes.outcomes()) outcomes.push_back(s);
      j["node_processes"] = outcomes;
    }
    write_json(outputs.out_dir, "hosted.json", j);
  };
  if (!master.handshake()) {
    master.finish(plant::EndReason::Aborted);
    processes.stop(1000);
    out.status = kExitInterface;
    out.error = "hosted nodes: " + master.error();
    report(false);
    return out;
  }
  try {
    out.metrics = run_scenario(scenario, options, outputs, interruptible(observer), master);
  } catch (...) {
    master.finish(plant::EndReason::Aborted);
    throw;
  }
  const bool ok = !master.failed() && g_interrupted == 0;
  master.finish(ok ? plant::EndReason::Complete : plant::EndReason::Aborted);
  processes.stop(5000);
  report(ok);
  if (master.failed()) {
    out.status = kExitNode;
    out.error = master.error();
    if (processes.count() > 0) out.error += " (node logs: " + outputs.out_dir + "/node_*.log)";
  } else if (g_interrupted != 0) {
    out.status = kExitInterrupted;
    out.error = "interrupted; outputs cover the ticks run";
  }
  return out;
}

}  // namespace

LiveOutcome run_live(const Scenario& scenario, const SimulationOptions& options,
                     const RecorderOptions& outputs, const TickObserver& observer,
                     const LiveOptions& live) {
  return live.hosted ? run_hosted(scenario, options, outputs, observer, live)
                     : run_mirror(scenario, options, outputs, observer, live);
}

}  // namespace swarm::sim
