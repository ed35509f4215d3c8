#include "sim_host/hosted_node.hpp"

#include <cstring>

#include "pil/agent_config_codec.hpp"

namespace swarm::sim::hosted {

bool ReplicaPort::send(const can::Frame& frame) {
  sent_.push_back(frame);
  return port_.send(frame);
}

bool ReplicaPort::receive(can::Frame& frame) {
  if (!port_.receive(frame)) return false;
  ++received_;
  return true;
}

void ReplicaPort::begin_step() {
  sent_.clear();
  received_ = 0;
}

NodeRuntime::NodeRuntime(const fw::AgentConfig& config, std::uint8_t step_ms)
    : clock_(step_ms),
      controller_(config, hal::Hal{clock_, can_, localization_, range_, motion_}) {}

bool NodeRuntime::step(const plant::TickInput& in, plant::Done& out, std::string& error) {
  if (!synced_to(in.tick)) {
    error = "tick " + std::to_string(in.tick) + ": the SYNC clock reads " +
            (clock_.started() ? std::to_string(clock_.now()) : std::string("nothing yet"));
    return false;
  }
  hal::sim::SimCanPort& p = can_.port();
  if (in.tx_pops > p.tx_depth()) {
    error = "tick " + std::to_string(in.tick) + ": the bus took " + std::to_string(in.tx_pops) +
            " frames but only " + std::to_string(p.tx_depth()) + " are queued (replica diverged)";
    return false;
  }
  for (std::uint16_t i = 0; i < in.tx_pops; ++i) p.pop_tx_head();
  for (const can::Frame& f : in.rx) p.deliver(f);
  for (std::uint32_t i = 0; i < in.bus_errors; ++i) p.count_bus_error();
  localization_.set(in.fix);
  range_.scan() = in.scan;

  can_.begin_step();
  const std::uint32_t commands_before = motion_.commands();
  controller_.step();
  ++steps_;

  out.tick = in.tick;
  out.setpoint = motion_.setpoint();
  out.commands = motion_.commands() - commands_before;
  out.received = can_.received();
  out.sent = can_.sent();
  out.counters = can_.counters();
  out.report.status = controller_.status();
  out.report.diagnostics = controller_.diagnostics();
  out.report.slots = controller_.slots();
  // Blocks equal to the previous report's stay off the link (bytewise: a difference in
  // padding only sends a block that was not needed, never drops one that was).
  out.unchanged = 0;
  if (reported_) {
    const auto same = [](const auto& a, const auto& b) {
      return std::memcmp(&a, &b, sizeof a) == 0;
    };
    if (same(out.report.status, last_report_.status)) out.unchanged |= plant::kSameStatus;
    if (same(out.report.diagnostics, last_report_.diagnostics))
      out.unchanged |= plant::kSameDiagnostics;
    if (same(out.report.slots, last_report_.slots)) out.unchanged |= plant::kSameSlots;
  }
  last_report_ = out.report;
  reported_ = true;
  return true;
}

plant::Hello hello_of(const fw::AgentConfig& config, std::uint16_t step_ms, std::uint32_t pid) {
  plant::Hello h;
  h.node = config.id;
  h.agent_count = config.agent_count;
  h.step_ms = step_ms;
  h.pid = pid;
  h.config_version = pil::kAgentConfigVersion;
  h.config_digest = pil::agent_config_digest(config);
  h.layout = plant::this_build_layout();
  return h;
}

nlohmann::json counters_json(const hal::CanCounters& c) {
  return {{"tx_frames", c.tx_frames},
          {"rx_frames", c.rx_frames},
          {"tx_dropped", c.tx_dropped},
          {"rx_dropped", c.rx_dropped},
          {"bus_errors", c.bus_errors}};
}

}  // namespace swarm::sim::hosted
