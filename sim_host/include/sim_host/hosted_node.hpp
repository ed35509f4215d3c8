#pragma once
// One node of hosted-nodes mode without its sockets (docs/HOSTED_NODES.md): a firmware
// instance stepped by the SYNC clock, fed each tick's record (pil/tick_record.hpp) through
// the TickRunner the processor-in-the-loop replay uses (pil/tick_runner.hpp): the record's
// inputs are what the simulator's copy of this node's HAL holds before the step (its port
// included), the outputs what the step did. swarm_node wraps it in SocketCAN; the tests run
// it through an in-process link.
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "firmware/agent_controller.hpp"
#include "hal/linux/clocks.hpp"
#include "pil/tick_runner.hpp"
#include "sim_host/plant_link.hpp"

namespace swarm::sim::hosted {

class NodeRuntime {
 public:
  // key: the swarm key (docs/PROTOCOL.md, "Keys"): the node seals and opens its frames with
  // it; nullptr flies classic frames. Only its schedule is kept, never the bytes.
  NodeRuntime(const fw::AgentConfig& config, std::uint8_t step_ms,
              const can::AesKey* key = nullptr);
  NodeRuntime(const NodeRuntime&) = delete;
  NodeRuntime& operator=(const NodeRuntime&) = delete;

  // A frame from the swarm bus socket (SYNC only passes its filter).
  hal::socketcan::SyncVerdict on_sync(const can::Frame& frame) { return clock_.on_frame(frame); }
  // True once the SYNC clock reads `tick` (the node may step it).
  bool synced_to(hal::Tick tick) const { return clock_.started() && clock_.now() == tick; }

  // Runs one tick: one controller step on the record's inputs (the controller's clock reads
  // in.tick, which the SYNC clock must read too); `out` is what the node reports. False (with
  // `error`) when the SYNC clock does not read in.tick.
  bool step(const ::swarm::pil::TickInputs& in, plant::Done& out, std::string& error);

  const fw::AgentController& controller() const { return runner_->controller(); }
  const hal::socketcan::SyncClock& clock() const { return clock_; }
  // The port's counters after the last step (the simulator's copy, as the controller saw it).
  hal::CanCounters port_counters() const { return runner_->port_counters(); }
  std::uint64_t steps() const { return steps_; }
  // The node's frame security (nullptr without a key).
  const fw::FrameSecurity* security() const { return security_.get(); }

 private:
  hal::socketcan::SyncClock clock_;
  std::unique_ptr<fw::FrameSecurity> security_;  // before the runner's controller, which uses it
  std::unique_ptr<::swarm::pil::ControllerStorage> storage_;
  std::unique_ptr<::swarm::pil::TickRunner> runner_;
  std::uint64_t steps_ = 0;
  AgentReport last_report_;  // as sent in the previous Done
  bool reported_ = false;
};

// The key check value the Hello carries (0 without a key): the first 4 bytes of
// AES-128-CMAC(key, "swarm key check v1"), a message of another length than any frame's
// authenticated data (16 bytes), so it says whether two ends hold the same key without
// revealing it or tagging anything a receiver would accept.
std::uint32_t key_check_value(const can::AesKey* key);

// The Hello of the node flying `config` (node config.id of config.agent_count): its
// configuration's digest (pil/agent_config_codec.hpp), this build's report layout and
// whether (with which key, by its check value) it secures its frames.
plant::Hello hello_of(const fw::AgentConfig& config, std::uint16_t step_ms, std::uint32_t pid,
                      const can::AesKey* key = nullptr);

// The port's counters as JSON (the firmware's: sim_host/diagnostics_json.hpp).
nlohmann::json counters_json(const hal::CanCounters& c);

}  // namespace swarm::sim::hosted
