// Throughput of the firmware, the lockstep simulator and the bus model.
//   BM_ControllerSteps/N   controller steps per second (items/s) with N agents in V flight
//   BM_SimulationTick/N    whole ticks (sensors, N controller steps, plant, bus); the counter
//                          rtf is the real-time factor (simulated seconds per wall second)
//   BM_BusModel            frames per second through the bus model, queues kept full
#include <benchmark/benchmark.h>

#include <vector>

#include "can_protocol/messages.hpp"
#include "sim_host/simulation.hpp"

namespace {

using namespace swarm;

sim::Scenario v_flight(unsigned agents) {
  sim::Scenario s;
  s.name = "bench";
  s.path = "(bench)";
  s.agents = agents;
  s.duration_s = 1e5;
  s.route = {{100000.0, 0.0}};
  // Obstacles far off the route: the ray casting still runs over them every tick.
  s.obstacles.push_back({"a", {{50.0, 300.0}, {80.0, 300.0}, {80.0, 330.0}, {50.0, 330.0}}});
  s.obstacles.push_back({"b", {{50.0, -330.0}, {80.0, -330.0}, {80.0, -300.0}, {50.0, -300.0}}});
  return s;
}

void warm_up(sim::Simulation& sim, std::vector<sim::DeliveredFrame>& d) {
  for (int i = 0; i < 100; ++i) {
    d.clear();
    sim.step(d);
  }
}

void BM_ControllerSteps(benchmark::State& state) {
  const auto n = static_cast<unsigned>(state.range(0));
  sim::Simulation sim(v_flight(n), {});
  std::vector<sim::DeliveredFrame> d;
  warm_up(sim, d);
  for (auto _ : state) {
    state.PauseTiming();
    d.clear();
    sim.prepare_tick();
    state.ResumeTiming();
    sim.step_controllers();
    state.PauseTiming();
    sim.finish_tick(d);
    state.ResumeTiming();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * n);
}
BENCHMARK(BM_ControllerSteps)->Arg(5)->Arg(16)->Arg(32)->Arg(64)->Unit(benchmark::kMicrosecond);

void BM_SimulationTick(benchmark::State& state) {
  const auto n = static_cast<unsigned>(state.range(0));
  sim::Simulation sim(v_flight(n), {});
  std::vector<sim::DeliveredFrame> d;
  warm_up(sim, d);
  for (auto _ : state) {
    d.clear();
    sim.step(d);
  }
  state.counters["rtf"] =
      benchmark::Counter(sim.dt_s(), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["agents"] = n;
}
BENCHMARK(BM_SimulationTick)->Arg(5)->Arg(16)->Arg(32)->Arg(64)->Unit(benchmark::kMicrosecond);

void BM_BusModel(benchmark::State& state) {
  constexpr std::size_t kPorts = 32;
  std::vector<std::unique_ptr<hal::sim::SimCanPort>> owned;
  std::vector<hal::sim::SimCanPort*> ports;
  for (std::size_t i = 0; i < kPorts; ++i) {
    owned.push_back(std::make_unique<hal::sim::SimCanPort>());
    ports.push_back(owned.back().get());
  }
  sim::CanBus bus(sim::CanBusConfig{1'000'000, 256});
  std::vector<sim::DeliveredFrame> d;
  std::uint64_t t = 0, frames = 0;
  std::uint8_t counter = 0;
  for (auto _ : state) {
    // Refill every queue, then let 20 ms of bus time carry what it can.
    for (std::size_t i = 0; i < kPorts; ++i) {
      while (ports[i]->tx_depth() < 4) {
        can::Frame f;
        can::encode(can::AgentPose{static_cast<float>(t % 1000), 1.0f, 2.0f},
                    static_cast<can::NodeId>(i + 1), counter, f);
        ports[i]->send(f);
      }
      can::Frame sink;
      while (ports[i]->receive(sink)) {
      }
    }
    counter = static_cast<std::uint8_t>((counter + 1) & 0xF);
    d.clear();
    bus.transfer(ports, t, t + 20'000'000, d);
    t += 20'000'000;
    frames += d.size();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(frames));
  state.counters["bus_load"] = bus.stats().load();
}
BENCHMARK(BM_BusModel)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
