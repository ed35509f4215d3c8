// No heap in the firmware: every AgentController::step() of whole scenarios runs with the
// allocation counter armed (global operator new and the malloc family replaced), and the
// count must stay zero. The host side of the simulator (sensors, plant, bus, logs) runs
// unarmed between the steps.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "firmware/capacities.hpp"
#include "sim_host/scenario.hpp"
#include "sim_host/simulation.hpp"

namespace {

swarm::test::AllocationCounts count_firmware_allocations(const std::string& file) {
  const swarm::sim::Scenario s =
      swarm::sim::load_scenario(std::string(SWARM_SOURCE_DIR) + "/" + file,
                                static_cast<std::uint32_t>(swarm::fw::kMaxAgents));
  swarm::sim::Simulation sim(s, {});
  std::vector<swarm::sim::DeliveredFrame> delivered;
  delivered.reserve(4096);
  swarm::test::AllocationCounts total;
  std::uint64_t steps = 0;
  while (!sim.finished()) {
    delivered.clear();
    sim.prepare_tick();
    swarm::test::arm();
    sim.step_controllers();
    const swarm::test::AllocationCounts c = swarm::test::disarm();
    total.news += c.news;
    total.mallocs += c.mallocs;
    total.bytes += c.bytes;
    steps += sim.agents();
    sim.finish_tick(delivered);
  }
  EXPECT_EQ(steps, sim.total_ticks() * s.agents);
  return total;
}

}  // namespace

TEST(FirmwareNoHeap, VFlightOf16Agents) {
  const auto c = count_firmware_allocations("scenarios/v_flight_16.toml");
  EXPECT_EQ(c.allocations(), 0u) << c.news << " news, " << c.mallocs << " mallocs, " << c.bytes
                                 << " bytes";
}

TEST(FirmwareNoHeap, ObstaclesNoiseAndReshapeCommands) {
  const auto c = count_firmware_allocations("tests/integration/data/noisy_obstacles.toml");
  EXPECT_EQ(c.allocations(), 0u) << c.news << " news, " << c.mallocs << " mallocs";
}

TEST(FirmwareNoHeap, TheCounterSeesAnAllocationInsideTheArmedRegion) {
  // Guards the test above: the same arm/disarm pattern does count a real allocation.
  swarm::test::arm();
  std::vector<int>* v = new std::vector<int>(100);
  const swarm::test::AllocationCounts c = swarm::test::disarm();
  delete v;
  EXPECT_GE(c.allocations(), 1u);  // the compiler may merge the two allocations
}
