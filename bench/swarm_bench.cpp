// Throughput of the firmware, the lockstep simulator and the bus model.
//   BM_ControllerSteps/N   controller steps per second (items/s) with N agents in V flight
//   BM_SimulationTick/N    whole ticks (sensors, N controller steps, plant, bus); the counter
//                          rtf is the real-time factor (simulated seconds per wall second)
//   BM_BusModel            frames per second through the bus model, queues kept full
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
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
      can::WireFrame sink;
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

// The reference gap scenario scaled to n agents: the blocks reach beyond the V's legs.
sim::Scenario gap_scenario(unsigned agents) {
  sim::Scenario s = v_flight(agents);
  s.spacing_m = 15.0;
  s.start = {59.5, 0.0};
  s.cruise_speed_mps = 1.5;
  s.max_speed_mps = 3.0;
  s.max_accel_mps2 = 1.5;
  s.sensor_range_m = 22.0;
  s.queue_spacing_m = 7.0;
  const double reach = 15.0 * 0.58 * (agents / 2) + 20.0;
  s.obstacles = {{"left", {{106.0, -1.0}, {116.0, -1.0}, {116.0, reach}, {106.0, reach}}},
                 {"right", {{106.0, -reach}, {116.0, -reach}, {116.0, -9.0}, {106.0, -9.0}}}};
  s.route = {{1000.0, 0.0}};
  s.duration_s = 70.0 + 1.5 * agents;
  return s;
}

// The leader's worst step over a whole DFRPSR gap passage, Turn-Back registration included:
// one iteration is one run; counters give the worst and mean leader step and the worst step
// while the registration was annealing (microseconds of this host).
void BM_LeaderStepWorstCase(benchmark::State& state) {
  const auto n = static_cast<unsigned>(state.range(0));
  double worst = 0, worst_registering = 0, sum = 0;
  std::uint64_t steps = 0, registering_steps = 0;
  for (auto _ : state) {
    sim::Simulation sim(gap_scenario(n), {});
    std::vector<sim::DeliveredFrame> d;
    while (!sim.finished()) {
      d.clear();
      sim.prepare_tick();
      const bool registering = !sim.controller(0).registration().done() &&
                               sim.controller(0).status().phase == can::Phase::TurnBack;
      const auto t0 = std::chrono::steady_clock::now();
      sim.step_controller(0);
      const double us =
          std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
      for (std::size_t i = 1; i < sim.agents(); ++i) sim.step_controller(i);
      sim.finish_tick(d);
      worst = std::max(worst, us);
      sum += us;
      ++steps;
      if (registering) {
        worst_registering = std::max(worst_registering, us);
        ++registering_steps;
      }
    }
  }
  state.counters["agents"] = n;
  state.counters["worst_step_us"] = worst;
  state.counters["worst_registering_step_us"] = worst_registering;
  state.counters["mean_step_us"] = steps ? sum / static_cast<double>(steps) : 0.0;
  state.counters["registering_steps"] =
      static_cast<double>(registering_steps) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_LeaderStepWorstCase)
    ->Arg(5)
    ->Arg(16)
    ->Arg(32)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
