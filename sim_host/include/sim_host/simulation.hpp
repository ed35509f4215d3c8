#pragma once
// The lockstep simulator: N firmware instances, each behind its own simulated HAL, one
// world, one CAN bus. One tick k:
//
//   prepare_tick()      clock <- k, localization fix and range scan of the world at t_k
//                       into every node's mailboxes
//   step_controllers()  every AgentController::step(), in index order, shuffled, or on
//                       several threads: each touches only its own node, so the order
//                       cannot change the result
//
// With SimulationOptions::threads > 1 a WorkerPool made once per simulation runs the
// per-agent loops of all three phases (sensors, controller steps, plant integration); what
// depends on the order (faults, the step order's shuffle, the bus) stays on the caller's
// thread. Every thread count gives the same bytes.
//   finish_tick()       the world integrates every setpoint over the step; the bus carries
//                       the frames queued in tick k over [t_k, t_k+1): they are received
//                       at tick k+1 at the earliest
//
// The scenario's faults (sim_host/fault_injector.hpp) act in prepare_tick() (sensors, a
// crash), in the controller steps (a crashed controller is not stepped), in finish_tick()
// (a crashed node's vehicle) and inside the bus model.
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "firmware/agent_controller.hpp"
#include "hal/sim/sim_hal.hpp"
#include "sim_host/can_bus.hpp"
#include "sim_host/fault_injector.hpp"
#include "sim_host/rng.hpp"
#include "sim_host/scenario.hpp"
#include "sim_host/worker_pool.hpp"
#include "sim_host/world.hpp"

namespace swarm::sim {

enum class StepOrder { InOrder, Shuffled };

// The ticks a run of the scenario has: its duration in steps, rounded.
std::uint64_t planned_ticks(const Scenario& s);

// What the recorder and the metrics read of agent i's controller: the controller stepped in
// this process, or, in hosted-nodes mode (docs/HOSTED_NODES.md), what the node's own process
// reported for the tick.
class AgentView {
 public:
  virtual const fw::ControllerStatus& status() const = 0;
  virtual const fw::Diagnostics& diagnostics() const = 0;
  virtual const fw::SlotTable& slots() const = 0;
  // The agent's frame security counters and ID-conflict state; nullptr without a swarm key.
  virtual const fw::FrameSecurityReport* security() const { return nullptr; }

 protected:
  ~AgentView() = default;
};

// A node process's state after its step of a tick (hosted-nodes mode).
struct AgentReport {
  fw::ControllerStatus status;
  fw::Diagnostics diagnostics;
  fw::SlotTable slots;
  fw::FrameSecurityReport security;  // all zero without a swarm key
};

struct SimulationOptions {
  StepOrder order = StepOrder::InOrder;
  unsigned threads = 1;  // per-agent work spread over this many threads (0 = 1)
};

class Simulation {
 public:
  Simulation(const Scenario& scenario, SimulationOptions options);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  void prepare_tick();
  void step_controllers();
  // Steps agent i's controller alone (benchmarks time one agent's step; in-order runs only).
  void step_controller(std::size_t i);
  void finish_tick(std::vector<DeliveredFrame>& delivered);
  void step(std::vector<DeliveredFrame>& delivered);

  std::uint64_t tick() const { return tick_; }
  std::uint64_t total_ticks() const { return total_ticks_; }
  bool finished() const { return tick_ >= total_ticks_; }
  double time_s() const { return static_cast<double>(tick_) * dt_s_; }
  double dt_s() const { return dt_s_; }
  std::uint64_t tick_ns() const { return tick_ns_; }

  std::size_t agents() const { return nodes_.size(); }
  const Scenario& scenario() const { return scenario_; }
  const World& world() const { return world_; }
  const fw::AgentController& controller(std::size_t i) const;
  const hal::sim::SimHal& node_hal(std::size_t i) const;
  // Agent i's controller state as the recorder sees it (see AgentView).
  const AgentView& agent(std::size_t i) const;

  // Hosted-nodes mode: the controllers run in other processes. Instead of step_controllers(),
  // the host fills each node's mailboxes with what its process did (node_hal(i) mutable) and
  // hands over the state it reported; from then on agent(i) shows the report, not the
  // controller in this process (which is no longer stepped).
  hal::sim::SimHal& node_hal(std::size_t i);
  void set_report(std::size_t i, const AgentReport& report);
  CanBus& bus() { return bus_; }

  // The simulation's threads, for per-agent work of its observers (the recorder): calls
  // f(first, last) over ranges covering [0, n) exactly once, in no particular order or thread.
  template <typename F>
  void parallel_for(std::size_t n, std::size_t grain, F&& f) const {
    pool_->for_each(n, grain, std::forward<F>(f));
  }
  unsigned threads() const { return pool_->threads(); }
  const CanBus& bus() const { return bus_; }

  // The scenario's faults (nullptr when it has none: nothing is installed).
  const FaultInjector* faults() const { return faults_.get(); }
  // True once agent i's controller has crashed (a crash fault): it is no longer stepped, its
  // CAN controller is off the bus, and its vehicle flies what the fault's `vehicle` says.
  bool crashed(std::size_t i) const {
    return i < crashed_at_.size() && crashed_at_[i] != kNotCrashed;
  }
  // The time agent i's controller crashed, or a negative number.
  double crash_time_s(std::size_t i) const;

 private:
  struct Node;
  // Agents per claim in the cheap loops: a claim costs about as much as one agent's plant step.
  static constexpr std::size_t kSensorGrain = 4;
  static constexpr std::size_t kPlantGrain = 16;

  static constexpr std::uint64_t kNotCrashed = ~std::uint64_t{0};
  void apply_faults();
  hal::MotionSetpoint crashed_setpoint(std::size_t i) const;

  Scenario scenario_;
  SimulationOptions options_;
  World world_;
  CanBus bus_;
  std::unique_ptr<FaultInjector> faults_;
  std::vector<std::uint64_t> crashed_at_;  // tick of the crash, or kNotCrashed
  std::vector<std::unique_ptr<Node>> nodes_;
  std::vector<hal::sim::SimCanPort*> ports_;
  std::vector<std::size_t> order_;
  Rng order_rng_;
  std::uint64_t tick_ = 0;
  std::uint64_t total_ticks_ = 0;
  std::uint64_t tick_ns_ = 0;
  double dt_s_ = 0.0;
  std::unique_ptr<WorkerPool> pool_;  // last: its threads stop before the nodes go
};

}  // namespace swarm::sim
