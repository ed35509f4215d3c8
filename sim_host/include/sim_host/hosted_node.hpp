#pragma once
// One node of hosted-nodes mode without its sockets (docs/HOSTED_NODES.md): a firmware
// instance behind a HAL whose clock is the SYNC tick and whose CAN port is an exact replica of
// the port the simulator's bus model serves for this node. swarm_node wraps it in SocketCAN;
// the tests run it through an in-process link.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "firmware/agent_controller.hpp"
#include "hal/linux/clocks.hpp"
#include "hal/sim/sim_hal.hpp"
#include "sim_host/plant_link.hpp"

namespace swarm::sim::hosted {

// The port the node's firmware sees: a hal::sim::SimCanPort (the class the simulator uses for
// every node, so both copies evolve identically), recording what the firmware did in a step.
class ReplicaPort final : public hal::CanPort {
 public:
  bool send(const can::Frame& frame) override;
  bool receive(can::Frame& frame) override;
  hal::CanCounters counters() const override { return port_.counters(); }

  hal::sim::SimCanPort& port() { return port_; }
  const hal::sim::SimCanPort& port() const { return port_; }
  void begin_step();
  const std::vector<can::Frame>& sent() const { return sent_; }
  std::uint32_t received() const { return received_; }

 private:
  hal::sim::SimCanPort port_;
  std::vector<can::Frame> sent_;
  std::uint32_t received_ = 0;
};

class NodeRuntime {
 public:
  NodeRuntime(const fw::AgentConfig& config, std::uint8_t step_ms);
  NodeRuntime(const NodeRuntime&) = delete;
  NodeRuntime& operator=(const NodeRuntime&) = delete;

  // A frame from the swarm bus socket (SYNC only passes its filter).
  hal::socketcan::SyncVerdict on_sync(const can::Frame& frame) { return clock_.on_frame(frame); }
  // True once the SYNC clock reads `tick` (the node may step it).
  bool synced_to(hal::Tick tick) const { return clock_.started() && clock_.now() == tick; }

  // Runs one tick: the bus side of the port (what the bus did since the last step), the plant
  // inputs, one controller step; `out` is what the node reports. False (with `error`) when
  // the clock does not read in.tick or the input contradicts the replica.
  bool step(const plant::TickInput& in, plant::Done& out, std::string& error);

  const fw::AgentController& controller() const { return controller_; }
  const hal::socketcan::SyncClock& clock() const { return clock_; }
  const hal::sim::SimCanPort& port() const { return can_.port(); }
  std::uint64_t steps() const { return steps_; }

 private:
  hal::socketcan::SyncClock clock_;
  ReplicaPort can_;
  hal::sim::SimLocalization localization_;
  hal::sim::SimRangeSensor range_;
  hal::sim::SimMotion motion_;
  fw::AgentController controller_;
  std::uint64_t steps_ = 0;
  AgentReport last_report_;  // as sent in the previous Done
  bool reported_ = false;
};

// The Hello of the node flying `config` (node config.id of config.agent_count): its
// configuration's digest (pil/agent_config_codec.hpp) and this build's report layout.
plant::Hello hello_of(const fw::AgentConfig& config, std::uint16_t step_ms, std::uint32_t pid);

// The port's counters as JSON (the firmware's: sim_host/diagnostics_json.hpp).
nlohmann::json counters_json(const hal::CanCounters& c);

}  // namespace swarm::sim::hosted
