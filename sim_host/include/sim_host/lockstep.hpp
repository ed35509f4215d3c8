#pragma once
// The simulator's side of the live modes (docs/HOSTED_NODES.md), independent of
// sockets: the transports are interfaces, implemented over SocketCAN (socketcan_link.hpp) and
// in-process for the tests (LoopbackLink below).
//
//   MirrorHooks     the in-process lockstep as always; every frame the bus model completes is
//                   also written to a real interface, and frames others put there join the
//                   simulated bus as an external node
//   LockstepMaster  hosted-nodes mode: each agent's firmware runs in its own process; per tick
//                   k the simulator sends each node its inputs, a SYNC(k) on the swarm bus,
//                   waits for every node's step, and feeds what they did into its bus model
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

#include "sim_host/hosted_node.hpp"
#include "sim_host/plant_link.hpp"
#include "sim_host/run.hpp"

namespace swarm::sim {

// The swarm bus interface (vcan0): frames out, frames others sent in.
class BusGateway {
 public:
  virtual ~BusGateway() = default;
  // Must not lose a frame: waits for buffer space; false (error() says why) if it cannot.
  // Classic and CAN FD frames (the secured frames of a keyed scenario).
  virtual bool send(std::span<const can::WireFrame> frames) = 0;
  // Up to `max` frames others put on the interface since the last call.
  virtual void receive(std::vector<can::WireFrame>& out, std::size_t max) = 0;
  // Error frames and kernel drops seen so far.
  virtual hal::CanCounters counters() const = 0;
  virtual std::string error() const = 0;
  // The frames written that the kernel looped back to the gateway itself: it delivers a frame
  // to every socket on the interface alike, so when this equals the frames written, every
  // frame reached the interface's readers (a reader that misses some dropped them in its own
  // receive buffer). 0 where the gateway cannot tell.
  virtual std::uint64_t echoed() const { return 0; }
  // Times a write found no buffer space and waited (it never drops a frame).
  virtual std::uint64_t write_retries() const { return 0; }
  // Takes in what arrives within timeout_ms (the last tick's echoes), discarding frames from
  // others: the run has ended.
  virtual void settle(int timeout_ms) { (void)timeout_ms; }
};

// The simulator's wiring to the node processes.
class NodeLink {
 public:
  virtual ~NodeLink() = default;
  // Plant-link frames to the nodes, in order; false (error() says why) if they could not all
  // be sent.
  virtual bool send(std::span<const plant::PlantFrame> frames) = 0;
  // Plant-link frames from the nodes, waiting up to timeout_ms for the first one.
  virtual void receive(std::vector<plant::PlantFrame>& out, int timeout_ms) = 0;
  // The SYNC frame of a tick, after the tick's inputs. Links whose nodes hear SYNC on the
  // swarm-bus gateway (where LockstepMaster also sends it) do nothing here.
  virtual bool send_sync(const can::Frame& frame) = 0;
  // True once node `id`'s process has ended, with how (for processes the link started).
  virtual bool exited(can::NodeId id, std::string& how) {
    (void)id;
    (void)how;
    return false;
  }
  virtual std::string error() const = 0;
};

// Runs the ticks at a multiple of real time (factor 1: one tick per step_ms); 0 = unpaced.
class Pacer {
 public:
  Pacer(double factor, std::uint32_t step_ms);
  void wait_for_tick(std::uint64_t tick);

 private:
  double factor_;
  std::uint32_t step_ms_;
  std::chrono::steady_clock::time_point start_;
};

// Statistics of the swarm-bus interface during a run.
struct GatewayStats {
  std::uint64_t mirrored = 0;          // bus-model frames written to the interface
  std::uint64_t sync_frames = 0;       // SYNC frames written (hosted-nodes mode)
  std::uint64_t external_frames = 0;   // frames others sent, injected into the bus model
  std::uint64_t external_refused = 0;  // ... refused: the bus model's external queue was full
  std::uint64_t error_frames = 0;      // error frames seen (counted on every node's port)
  std::uint64_t kernel_drops = 0;      // frames the kernel dropped: socket buffer full
  std::uint64_t echoed = 0;            // frames written and looped back (BusGateway::echoed)
  std::uint64_t write_retries = 0;     // writes that waited for buffer space
  std::uint64_t written() const { return mirrored + sync_frames; }
  nlohmann::json json() const;
  // One line for the user: frames written, how many the kernel looped back, what that means.
  std::string summary(const std::string& iface) const;
};

// Mirrors one tick's frames to the gateway and takes in what others sent.
class GatewayPump {
 public:
  explicit GatewayPump(BusGateway& gateway, std::size_t max_in_per_tick = 1024)
      : gateway_(gateway), max_in_(max_in_per_tick) {}
  // Frames injected from the interface are not written back (they are there already).
  bool pump(Simulation& sim, const std::vector<DeliveredFrame>& delivered, std::string& error);
  bool sync(const can::Frame& frame, std::string& error);
  // After the last tick: waits up to timeout_ms for the kernel's last echoes.
  void settle(int timeout_ms);
  const GatewayStats& stats() const { return stats_; }

 private:
  BusGateway& gateway_;
  std::size_t max_in_;
  std::vector<can::WireFrame> in_, out_;
  std::uint32_t bus_errors_seen_ = 0;
  GatewayStats stats_;
};

class MirrorHooks final : public TickHooks {
 public:
  MirrorHooks(BusGateway& gateway, double realtime, std::uint32_t step_ms)
      : pump_(gateway), pacer_(realtime, step_ms) {}
  bool after_tick(Simulation& sim, const std::vector<DeliveredFrame>& delivered) override;
  std::string stop_reason() const override { return error_; }
  const std::string& error() const { return error_; }
  void settle(int timeout_ms) { pump_.settle(timeout_ms); }
  const GatewayStats& stats() const { return pump_.stats(); }

 private:
  GatewayPump pump_;
  Pacer pacer_;
  std::string error_;
};

struct LockstepOptions {
  int node_timeout_ms = 2000;    // per tick: a node silent this long is reported (or lost)
  int start_timeout_ms = 10000;  // waiting for every node's Hello
  bool allow_node_loss = false;  // keep flying without a node that died or fell silent
  double realtime = 0.0;         // Pacer factor
  std::function<void(const std::string&)> log;  // notes during the run (a node lost); may be empty
};

// Why the lockstep stopped early, or a node left it.
struct NodeFate {
  bool lost = false;
  std::uint64_t tick = 0;  // tick it failed to answer
  std::string why;
};

class LockstepMaster final : public TickHooks {
 public:
  // `gateway` may be null (no swarm-bus interface: the link carries SYNC itself).
  // Every node's Hello must carry the digest of agent_config(scenario, node index).
  LockstepMaster(const Scenario& scenario, NodeLink& link, BusGateway* gateway,
                 LockstepOptions options);

  // Waits for every node's Hello and checks it; false with error().
  bool handshake();
  bool step_controllers(Simulation& sim) override;
  bool after_tick(Simulation& sim, const std::vector<DeliveredFrame>& delivered) override;
  std::string stop_reason() const override { return error_; }
  // Tells every node to stop (End). Call once, after the run.
  void finish(plant::EndReason reason);
  // The swarm bus gateway's statistics after its last echoes (null without a gateway).
  const GatewayStats* settle_gateway(int timeout_ms);

  const std::string& error() const { return error_; }
  bool failed() const { return !error_.empty(); }
  const std::vector<NodeFate>& fates() const { return fates_; }
  std::size_t lost_nodes() const;
  nlohmann::json json() const;  // OUT/hosted.json

 private:
  struct NodeState {
    plant::Reassembler hello, done;
    bool hello_seen = false;
    plant::Hello hello_msg;
    std::uint64_t config_digest = 0;  // the simulator's: what this node's Hello must carry
    bool answered = false;
    plant::Done answer;
    float hover_heading = 0.0f;
    std::uint64_t late_answers = 0;  // Done for an older tick (after the node was lost)
    std::uint64_t plant_frames_in = 0;
  };

  bool fail(std::string message);
  bool lose(std::size_t i, std::uint64_t tick, const std::string& why);
  bool send_inputs(Simulation& sim);
  bool collect(std::uint64_t tick);
  void take(const plant::PlantFrame& f, std::uint64_t tick);
  bool apply(Simulation& sim, std::size_t i);

  Scenario scenario_;
  NodeLink& link_;
  BusGateway* gateway_;
  std::unique_ptr<GatewayPump> pump_;
  LockstepOptions options_;
  Pacer pacer_;
  std::vector<NodeState> nodes_;
  std::vector<NodeFate> fates_;
  std::vector<plant::PlantFrame> frames_;
  std::unique_ptr<::swarm::pil::TickInputs> inputs_ = std::make_unique<::swarm::pil::TickInputs>();
  std::uint32_t key_check_ = 0;  // the scenario's swarm key's check value (0 without a key)
  std::uint8_t sync_counter_ = 0;
  std::uint64_t ticks_ = 0;
  std::uint64_t unexpected_frames_ = 0;
  std::uint64_t protocol_rejects_ = 0;
  double max_wait_ms_ = 0.0;
  double total_wait_ms_ = 0.0;
  std::string error_;
};

// In-process NodeLink for tests: each node is a NodeRuntime stepped inside send_sync()'s tick,
// through the full encoding, fragmenting and reassembly of the plant link. A node can be made
// to fall silent from a given tick on.
class LoopbackLink final : public NodeLink {
 public:
  // The nodes' configurations are agent_config(scenario, i).
  explicit LoopbackLink(const Scenario& scenario);
  bool send(std::span<const plant::PlantFrame> frames) override;
  void receive(std::vector<plant::PlantFrame>& out, int timeout_ms) override;
  bool send_sync(const can::Frame& frame) override;
  bool exited(can::NodeId id, std::string& how) override;
  std::string error() const override { return error_; }

  void silence_from(can::NodeId id, std::uint64_t tick) { silent_from_.at(id - 1u) = tick; }
  // The node never said Hello (its process did not come up).
  void drop_hello(can::NodeId id);
  void exit_from(can::NodeId id, std::uint64_t tick) { exit_from_.at(id - 1u) = tick; }
  const hosted::NodeRuntime& node(can::NodeId id) const { return *nodes_.at(id - 1u); }

 private:
  void run_ready();

  std::vector<std::unique_ptr<hosted::NodeRuntime>> nodes_;
  std::vector<plant::Reassembler> down_;
  std::vector<bool> have_input_;
  std::vector<::swarm::pil::TickInputs> input_;
  std::vector<std::uint64_t> silent_from_, exit_from_;
  std::deque<plant::PlantFrame> up_;
  std::uint64_t tick_ = 0;
  std::string error_;
};

}  // namespace swarm::sim
