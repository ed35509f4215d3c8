#include "sim_host/simulation.hpp"

#include <cmath>
#include <numeric>

#include "sim_host/agent_setup.hpp"

namespace swarm::sim {

struct Simulation::Node final : AgentView {
  // key: the scenario's swarm key ([security]), nullptr for none (classic frames).
  Node(const fw::AgentConfig& c, std::uint32_t tick_us, const can::AesKey* key)
      : hal(tick_us),
        security_(key == nullptr ? nullptr
                                 : std::make_unique<fw::FrameSecurity>(*key, c.id, c.agent_count)),
        controller(c, hal.hal(), security_.get()) {}
  hal::sim::SimHal hal;
  std::unique_ptr<fw::FrameSecurity> security_;  // before the controller, which uses it
  fw::AgentController controller;
  AgentReport report;
  bool reported = false;  // hosted-nodes mode: `report` is the node's state

  const fw::ControllerStatus& status() const override {
    return reported ? report.status : controller.status();
  }
  const fw::FrameSecurityReport* security() const override {
    if (!security_) return nullptr;
    return reported ? &report.security : &security_->report();
  }
  const fw::Diagnostics& diagnostics() const override {
    return reported ? report.diagnostics : controller.diagnostics();
  }
  const fw::SlotTable& slots() const override {
    return reported ? report.slots : controller.slots();
  }
};

std::uint64_t planned_ticks(const Scenario& s) {
  return static_cast<std::uint64_t>(
      std::llround(s.duration_s / (static_cast<double>(s.step_ms) * 1e-3)));
}

Simulation::Simulation(const Scenario& scenario, SimulationOptions options)
    : scenario_(scenario),
      options_(options),
      world_(scenario),
      bus_(CanBusConfig{scenario.bitrate_bps, 256}),
      order_rng_(scenario.seed, 0x0de5u),
      pool_(std::make_unique<WorkerPool>(options.threads)) {
  tick_ns_ = static_cast<std::uint64_t>(scenario_.step_ms) * 1'000'000u;
  dt_s_ = static_cast<double>(scenario_.step_ms) * 1e-3;
  total_ticks_ = planned_ticks(scenario_);
  if (options_.threads == 0) options_.threads = 1;
  can::AesKey key{};
  for (std::size_t b = 0; b < key.size(); ++b) key[b] = scenario_.swarm_key[b];
  for (std::size_t i = 0; i < scenario_.agents; ++i) {
    nodes_.push_back(std::make_unique<Node>(agent_config(scenario_, i), scenario_.step_ms * 1000u,
                                            scenario_.has_swarm_key ? &key : nullptr));
    ports_.push_back(&nodes_.back()->hal.can);
  }
  key.fill(0);  // the nodes hold its schedule; no copy of the bytes stays here
  bus_.reserve_timing(nodes_.size());
  order_.resize(nodes_.size());
  std::iota(order_.begin(), order_.end(), std::size_t{0});
  crashed_at_.assign(nodes_.size(), kNotCrashed);
  if (!scenario_.faults.empty()) {
    faults_ = std::make_unique<FaultInjector>(scenario_.faults, scenario_.seed, nodes_.size());
    bus_.set_faults(faults_.get());
  }
}

double Simulation::crash_time_s(std::size_t i) const {
  return crashed(i) ? static_cast<double>(crashed_at_[i]) * dt_s_ : -1.0;
}

void Simulation::apply_faults() {
  const std::uint64_t t_ns = tick_ * tick_ns_;
  faults_->begin_tick(t_ns);
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    Node& n = *nodes_[i];
    if (!crashed(i) && faults_->crash(i, t_ns) != nullptr) {
      // The controller stops and its CAN controller with it: its queue no longer competes
      // for the bus and nothing reaches it. Its last setpoint stays in the motion mailbox.
      crashed_at_[i] = tick_;
      ports_[i] = nullptr;
    }
    if (faults_->fix_dropped(i, t_ns)) {
      // No fix: the receiver reports nothing it knows (a controller that ignores `valid`
      // flies to the origin, so the fault cannot go unnoticed).
      n.hal.localization.set(hal::LocalizationFix{});
    } else {
      const Vec2 b = faults_->fix_bias(i, t_ns);
      if (b.x != 0.0 || b.y != 0.0) {
        hal::LocalizationFix fix = n.hal.localization.fix();
        fix.x_m = static_cast<float>(static_cast<double>(fix.x_m) + b.x);
        fix.y_m = static_cast<float>(static_cast<double>(fix.y_m) + b.y);
        n.hal.localization.set(fix);
      }
    }
    if (faults_->range_dropped(i, t_ns)) {
      hal::RangeScan& scan = n.hal.range.scan();
      scan.range_m.fill(scan.max_range_m);  // no returns
      scan.valid = false;
    }
  }
}

hal::MotionSetpoint Simulation::crashed_setpoint(std::size_t i) const {
  const hal::MotionSetpoint last = nodes_[i]->hal.motion.setpoint();
  const Fault* f = faults_->crash(i, tick_ * tick_ns_);
  if (f == nullptr || f->vehicle == CrashedVehicle::LastSetpoint) return last;
  const double since = static_cast<double>(tick_ - crashed_at_[i]) * dt_s_;
  if (since < f->hold_s) return last;
  // The autopilot's offboard-loss action: brake and hold position, heading kept.
  return hal::MotionSetpoint{0.0f, 0.0f, static_cast<float>(world_.vehicle(i).heading_rad)};
}

Simulation::~Simulation() = default;

const fw::AgentController& Simulation::controller(std::size_t i) const {
  return nodes_.at(i)->controller;
}
const hal::sim::SimHal& Simulation::node_hal(std::size_t i) const {
  return nodes_.at(i)->hal;
}
hal::sim::SimHal& Simulation::node_hal(std::size_t i) {
  return nodes_.at(i)->hal;
}
const AgentView& Simulation::agent(std::size_t i) const {
  return *nodes_.at(i);
}
void Simulation::set_report(std::size_t i, const AgentReport& report) {
  Node& n = *nodes_.at(i);
  n.report = report;
  n.reported = true;
}

void Simulation::prepare_tick() {
  // Each agent's sensors read the world and its own noise streams only (World::localize,
  // World::scan): any thread may serve any agent.
  pool_->for_each(nodes_.size(), kSensorGrain, [this](std::size_t first, std::size_t last) {
    for (std::size_t i = first; i < last; ++i) {
      Node& n = *nodes_[i];
      n.hal.clock.set(static_cast<hal::Tick>(tick_));
      n.hal.localization.set(world_.localize(i));
      world_.scan(i, n.hal.range.scan());
    }
  });
  if (faults_) apply_faults();
  if (options_.order == StepOrder::Shuffled) {
    for (std::size_t i = order_.size(); i > 1; --i) {
      std::swap(order_[i - 1], order_[order_rng_.below(i)]);
    }
  }
}

void Simulation::step_controller(std::size_t i) {
  if (!crashed(i)) nodes_.at(i)->controller.step();
}

void Simulation::step_controllers() {
  // One controller per claim: steps differ in cost (the leader's registration), and a claim
  // is cheap against a step.
  pool_->for_each(order_.size(), 1, [this](std::size_t first, std::size_t last) {
    for (std::size_t k = first; k < last; ++k) {
      const std::size_t i = order_[k];
      if (crashed_at_[i] != kNotCrashed) continue;
      nodes_[i]->controller.step();
      bus_.time_queue(nodes_[i]->hal.can, i);  // the arbitration after the loop finds it done
    }
  });
}

void Simulation::finish_tick(std::vector<DeliveredFrame>& delivered) {
  const std::uint64_t start = tick_ * tick_ns_;
  const auto plant = [this](std::size_t i) {  // moves vehicle i alone
    world_.integrate(i, crashed(i) ? crashed_setpoint(i) : nodes_[i]->hal.motion.setpoint(), dt_s_);
  };
  if (faults_) {
    // The plant, then the bus with its faults (serial: a fault decides per receiver, in bus
    // order, whether a frame arrives).
    pool_->for_each(nodes_.size(), kPlantGrain, [&plant](std::size_t first, std::size_t last) {
      for (std::size_t i = first; i < last; ++i) plant(i);
    });
    bus_.transfer(ports_, start, start + tick_ns_, delivered);
  } else {
    // The bus reads the transmit queues and writes the receive queues, the plant reads the
    // setpoints and moves the vehicles: independent, so the arbitration (serial) goes first
    // and each agent's plant step and frame delivery share one parallel loop (some 1 700
    // deliveries a tick at 64 agents, a quarter of the bus model's time, no longer serial).
    const std::size_t from = delivered.size();
    const bool deferred = bus_.transfer_deferred(ports_, start, start + tick_ns_, delivered);
    pool_->for_each(nodes_.size(), kPlantGrain, [&](std::size_t first, std::size_t last) {
      for (std::size_t i = first; i < last; ++i) {
        plant(i);
        if (deferred) CanBus::deliver(ports_, i, delivered, from);
      }
    });
    if (deferred) bus_.finish_delivery(ports_);
  }
  ++tick_;
}

void Simulation::step(std::vector<DeliveredFrame>& delivered) {
  prepare_tick();
  step_controllers();
  finish_tick(delivered);
}

}  // namespace swarm::sim
