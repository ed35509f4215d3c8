#include "sim_host/live_run.hpp"

#include <cstdio>
#include <filesystem>

#include "sim_host/interrupt.hpp"
#include "sim_host/run_outputs.hpp"
#include "sim_host/socketcan_link.hpp"

namespace swarm::sim {
namespace {

// After the last tick, the kernel's echoes of its frames are awaited this long.
constexpr int kSettleMs = 200;

void write_json(const std::string& dir, const char* name, const nlohmann::json& j) {
  write_file_atomically((std::filesystem::path(dir) / name).string(), j.dump(2) + "\n");
}

// Clears what an earlier run left, once the interfaces are open (a run that cannot start
// leaves the folder as it was).
void clear_folder(const std::string& dir, LiveOutcome& out) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir + ": cannot create: " + ec.message());
  out.removed = remove_earlier_outputs(dir, true);
}

LiveOutcome run_mirror(const Scenario& scenario, const SimulationOptions& options,
                       const RecorderOptions& outputs, const TickObserver& observer,
                       const LiveOptions& live) {
  LiveOutcome out;
  SocketCanGateway gateway;
  if (!gateway.open(live.can, live.filter, scenario.has_swarm_key, out.error)) {
    out.status = kExitInterface;
    return out;
  }
  clear_folder(outputs.out_dir, out);
  MirrorHooks hooks(gateway, live.lockstep.realtime, scenario.step_ms);
  out.metrics = run_scenario(scenario, options, outputs, observer, hooks);
  hooks.settle(kSettleMs);
  out.link_summary = hooks.stats().summary(live.can);
  const bool interrupted = out.metrics["run"]["end"] == to_string(RunEnd::Interrupted);
  nlohmann::json j = {{"run_id", out.metrics["run"]["id"]},
                      {"mode", "mirror"},
                      {"interface", live.can},
                      {"completed", hooks.error().empty() && !interrupted},
                      {"error", hooks.error()},
                      {"swarm_bus", hooks.stats().json()},
                      {"kernel", gateway.kernel_json()}};
  write_json(outputs.out_dir, "live.json", j);
  std::vector<std::string> files = recorder_outputs(outputs);
  files.push_back("live.json");
  write_manifest(outputs.out_dir, out.metrics["run"], files);
  if (!hooks.error().empty()) {
    out.status = kExitInterface;
    out.error = hooks.error();
  } else if (interrupted) {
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
  if (!gateway.open(live.can, live.filter, scenario.has_swarm_key, out.error)) {
    out.status = kExitInterface;
    return out;
  }
  NodeProcesses processes;
  SocketCanNodeLink link;
  if (!link.open(live.plant, scenario.agents, live.spawn.empty() ? nullptr : &processes,
                 out.error)) {
    out.status = kExitInterface;
    return out;
  }
  clear_folder(outputs.out_dir, out);
  if (!live.spawn.empty() &&
      !processes.spawn(live.spawn, live.node_args, scenario.agents, outputs.out_dir, out.error)) {
    out.status = kExitInterface;
    return out;
  }
  LockstepOptions lockstep = live.lockstep;
  if (!lockstep.log) {
    lockstep.log = [](const std::string& s) { std::fprintf(stderr, "swarm_sim: %s\n", s.c_str()); };
  }
  LockstepMaster master(scenario, link, &gateway, lockstep);
  // hosted.json, then the manifest over every output, the node processes' files included.
  const auto report = [&](bool completed, const nlohmann::json& run, bool recorded) {
    nlohmann::json j = master.json();
    j["run_id"] = run["id"];
    j["interface"] = live.can;
    j["plant_interface"] = live.plant;
    j["completed"] = completed;
    j["kernel"] = gateway.kernel_json();
    std::vector<std::string> files;
    if (recorded) files = recorder_outputs(outputs);
    files.push_back("hosted.json");
    if (processes.count() > 0) {
      nlohmann::json outcomes = nlohmann::json::array();
      for (const std::string& s : processes.outcomes()) outcomes.push_back(s);
      j["node_processes"] = outcomes;
      for (std::size_t i = 1; i <= scenario.agents; ++i) {
        files.push_back("node_" + std::to_string(i) + ".log");
        files.push_back("node_" + std::to_string(i) + ".json");
      }
    }
    write_json(outputs.out_dir, "hosted.json", j);
    write_manifest(outputs.out_dir, run, files);
  };
  if (!master.handshake()) {
    master.finish(plant::EndReason::Aborted);
    processes.stop(1000);
    const bool interrupted = interrupt_requested();
    out.status = interrupted ? kExitInterrupted : kExitInterface;
    out.error = "hosted nodes: " + master.error();
    report(false,
           run_record(scenario, interrupted ? RunEnd::Interrupted : RunEnd::NotStarted, 0,
                      planned_ticks(scenario), master.error()),
           false);
    return out;
  }
  try {
    out.metrics = run_scenario(scenario, options, outputs, observer, master);
  } catch (...) {
    master.finish(plant::EndReason::Aborted);
    throw;
  }
  const bool interrupted = out.metrics["run"]["end"] == to_string(RunEnd::Interrupted);
  const bool ok = !master.failed() && !interrupted;
  if (const GatewayStats* g = master.settle_gateway(kSettleMs)) {
    out.link_summary = g->summary(live.can);
  }
  master.finish(ok ? plant::EndReason::Complete : plant::EndReason::Aborted);
  processes.stop(5000);
  report(ok, out.metrics["run"], true);
  if (master.failed()) {
    out.status = kExitNode;
    out.error = master.error();
    if (processes.count() > 0) out.error += " (node logs: " + outputs.out_dir + "/node_*.log)";
  } else if (interrupted) {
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
