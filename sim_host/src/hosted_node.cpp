#include "sim_host/hosted_node.hpp"

#include <cstring>

#include "can_protocol/cmac.hpp"
#include "pil/agent_config_codec.hpp"

namespace swarm::sim::hosted {

NodeRuntime::NodeRuntime(const fw::AgentConfig& config, std::uint8_t step_ms,
                         const can::AesKey* key)
    : clock_(step_ms),
      security_(key == nullptr
                    ? nullptr
                    : std::make_unique<fw::FrameSecurity>(*key, config.id, config.agent_count)),
      storage_(std::make_unique<::swarm::pil::ControllerStorage>()),
      runner_(std::make_unique<::swarm::pil::TickRunner>(config, clock_.tick_period_us(), *storage_,
                                                         security_.get())) {}

bool NodeRuntime::step(const ::swarm::pil::TickInputs& in, plant::Done& out, std::string& error) {
  if (!synced_to(in.tick)) {
    error = "tick " + std::to_string(in.tick) + ": the SYNC clock reads " +
            (clock_.started() ? std::to_string(clock_.now()) : std::string("nothing yet"));
    return false;
  }
  runner_->step(in, out.outputs);
  ++steps_;

  const fw::AgentController& c = runner_->controller();
  out.tick = in.tick;
  out.report.status = c.status();
  out.report.diagnostics = c.diagnostics();
  out.report.slots = c.slots();
  out.report.security = security_ ? security_->report() : fw::FrameSecurityReport{};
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
    if (same(out.report.security, last_report_.security)) out.unchanged |= plant::kSameSecurity;
  }
  last_report_ = out.report;
  reported_ = true;
  return true;
}

std::uint32_t key_check_value(const can::AesKey* key) {
  if (key == nullptr) return 0;
  static constexpr char kLabel[] = "swarm key check v1";
  const can::Cmac mac(*key);
  const can::CmacTag tag =
      mac.tag(reinterpret_cast<const std::uint8_t*>(kLabel), sizeof kLabel - 1);
  return static_cast<std::uint32_t>(tag[0]) << 24 | static_cast<std::uint32_t>(tag[1]) << 16 |
         static_cast<std::uint32_t>(tag[2]) << 8 | tag[3];
}

plant::Hello hello_of(const fw::AgentConfig& config, std::uint16_t step_ms, std::uint32_t pid,
                      const can::AesKey* key) {
  plant::Hello h;
  h.keyed = key != nullptr;
  h.key_check = key_check_value(key);
  h.node = config.id;
  h.agent_count = config.agent_count;
  h.step_ms = step_ms;
  h.pid = pid;
  h.config_version = ::swarm::pil::kAgentConfigVersion;
  h.config_digest = ::swarm::pil::agent_config_digest(config);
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
