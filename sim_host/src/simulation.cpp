#include "sim_host/simulation.hpp"

#include <cmath>
#include <numeric>
#include <thread>

#include "sim_host/agent_setup.hpp"

namespace swarm::sim {

struct Simulation::Node final : AgentView {
  Node(const fw::AgentConfig& c, std::uint32_t tick_us) : hal(tick_us), controller(c, hal.hal()) {}
  hal::sim::SimHal hal;
  fw::AgentController controller;
  AgentReport report;
  bool reported = false;  // hosted-nodes mode: `report` is the node's state

  const fw::ControllerStatus& status() const override {
    return reported ? report.status : controller.status();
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
      order_rng_(scenario.seed, 0x0de5u) {
  tick_ns_ = static_cast<std::uint64_t>(scenario_.step_ms) * 1'000'000u;
  dt_s_ = static_cast<double>(scenario_.step_ms) * 1e-3;
  total_ticks_ = planned_ticks(scenario_);
  if (options_.threads == 0) options_.threads = 1;
  for (std::size_t i = 0; i < scenario_.agents; ++i) {
    nodes_.push_back(std::make_unique<Node>(agent_config(scenario_, i), scenario_.step_ms * 1000u));
    ports_.push_back(&nodes_.back()->hal.can);
  }
  order_.resize(nodes_.size());
  std::iota(order_.begin(), order_.end(), std::size_t{0});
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
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    Node& n = *nodes_[i];
    n.hal.clock.set(static_cast<hal::Tick>(tick_));
    n.hal.localization.set(world_.localize(i));
    world_.scan(i, n.hal.range.scan());
  }
  if (options_.order == StepOrder::Shuffled) {
    for (std::size_t i = order_.size(); i > 1; --i) {
      std::swap(order_[i - 1], order_[order_rng_.below(i)]);
    }
  }
}

void Simulation::step_range(std::size_t first, std::size_t stride) {
  for (std::size_t k = first; k < order_.size(); k += stride) nodes_[order_[k]]->controller.step();
}

void Simulation::step_controller(std::size_t i) {
  nodes_.at(i)->controller.step();
}

void Simulation::step_controllers() {
  if (options_.threads <= 1 || nodes_.size() < 2) {
    step_range(0, 1);
    return;
  }
  const std::size_t workers = std::min<std::size_t>(options_.threads, nodes_.size());
  std::vector<std::thread> pool;
  pool.reserve(workers - 1);
  for (std::size_t w = 1; w < workers; ++w)
    pool.emplace_back([this, w, workers] { step_range(w, workers); });
  step_range(0, workers);
  for (std::thread& t : pool) t.join();
}

void Simulation::finish_tick(std::vector<DeliveredFrame>& delivered) {
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    world_.integrate(i, nodes_[i]->hal.motion.setpoint(), dt_s_);
  }
  const std::uint64_t start = tick_ * tick_ns_;
  bus_.transfer(ports_, start, start + tick_ns_, delivered);
  ++tick_;
}

void Simulation::step(std::vector<DeliveredFrame>& delivered) {
  prepare_tick();
  step_controllers();
  finish_tick(delivered);
}

}  // namespace swarm::sim
