// Failsafe states (issue 11; docs/ALGORITHM.md "Failsafe"): every failsafe is a named reason
// (can::FailsafeReason), counted per reason in the diagnostics (metrics.json
// agent_diagnostics[].failsafe) and carried by the Heartbeat's Failsafe signal.
//
// The bus silent: an agent that hears no other agent for state_stale_after (0.5 s) after it
// was in a swarm brakes to a hover where it is, through the safety filter (its neighbours held
// where they were last heard), elects nobody, and flies on as soon as it hears one again. The
// reference run (paper.toml, 5 agents) with agent 3 babbling identifier 0 (the highest
// priority) for 5 s from 35 s (fault_babble.toml) and with agent 2 in bus-off 60..63 s
// (fault_bus_errors.toml).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "can_protocol/messages.hpp"
#include "candump_format.hpp"
#include "run_helpers.hpp"
#include "sim_host/world.hpp"

namespace {

using swarm::can::FailsafeReason;
using swarm::sim::RecorderOptions;
using swarm::sim::Simulation;

constexpr std::size_t kAgents = 5;

struct Held {
  double first_in_s = -1.0;         // first step in the reason's failsafe
  double last_in_s = -1.0;          // last step in it
  double max_speed_late_mps = 0.0;  // fastest, from 1.5 s after entry to leaving it
};

struct Flown {
  nlohmann::json metrics;
  std::array<Held, kAgents> bus_silent{};
  std::string out_dir;
};

Flown fly(const std::string& name) {
  const auto s = swarm::test::scenario("scenarios/" + name + ".toml");
  RecorderOptions out;
  out.out_dir = swarm::test::out_dir("failsafe_" + name);
  out.trace = false;
  Flown f;
  f.out_dir = out.out_dir;
  f.metrics = swarm::sim::run_scenario(s, {}, out, [&](const Simulation& sim) {
    const double t = sim.time_s();
    for (std::size_t i = 0; i < sim.agents() && i < kAgents; ++i) {
      if (sim.crashed(i) || sim.controller(i).status().failsafe != FailsafeReason::BusSilent) {
        continue;
      }
      Held& h = f.bus_silent[i];
      if (h.first_in_s < 0.0) h.first_in_s = t;
      h.last_in_s = t;
      const auto& v = sim.world().vehicle(i).velocity;
      if (t >= h.first_in_s + 1.5)
        h.max_speed_late_mps = std::max(h.max_speed_late_mps, std::hypot(v.x, v.y));
    }
    return true;
  });
  return f;
}

const nlohmann::json& failsafe_of(const Flown& f, std::size_t agent) {
  return f.metrics["agent_diagnostics"][agent]["failsafe"];
}

void expect_safe(const Flown& f, const std::string& name) {
  const auto s = swarm::test::scenario("scenarios/" + name + ".toml");
  const auto& safety = f.metrics["safety"];
  EXPECT_TRUE(safety["bounds_kept"].get<bool>()) << safety.dump();
  EXPECT_GE(safety["min_separation_m"].get<double>(), s.separation_m);
  EXPECT_GE(safety["min_clearance_m"].get<double>(), s.clearance_m);
}

// Every agent hears nobody while the babbler holds the bus: each is in the bus-silent failsafe
// from within state_stale_after (0.5 s) plus a tick of the babble's start, hovering (at most
// 0.5 m/s from 1.5 s on: it brakes from 4 m/s at half of 2 m/s^2), without electing anyone,
// and out of it within 0.1 s of the babble's end; the mission then resumes: the V regained
// and the destination within 10 s of the reference's (146.54 s; the hold costs about 5 s).
TEST(Failsafe, ABabblingNodeHoldsEveryAgentInTheBusSilentStateAndTheMissionResumes) {
  const Flown f = fly("fault_babble");
  expect_safe(f, "fault_babble");
  for (std::size_t i = 0; i < kAgents; ++i) {
    const Held& h = f.bus_silent[i];
    std::printf(
        "fault_babble agent %zu: bus silent %.2f..%.2f s, %s, speed from 1.5 s in %.2f m/s\n",
        i + 1, h.first_in_s, h.last_in_s, failsafe_of(f, i)["bus_silent"].dump().c_str(),
        h.max_speed_late_mps);
    ASSERT_GT(h.first_in_s, 0.0) << "agent " << i + 1 << " never held the bus-silent state";
    EXPECT_GE(h.first_in_s, 35.0);
    EXPECT_LE(h.first_in_s, 35.0 + 0.5 + 0.02);
    EXPECT_LT(h.last_in_s, 40.0 + 0.1);
    EXPECT_GE(h.last_in_s, 39.9);
    EXPECT_LE(h.max_speed_late_mps, 0.5);
    EXPECT_EQ(failsafe_of(f, i)["bus_silent"]["entries"].get<int>(), 1);
    EXPECT_EQ(f.metrics["agent_diagnostics"][i]["leader_elections"].get<int>(), 0)
        << "an agent that hears nobody elected a leader";
  }
  const auto& mission = f.metrics["mission"];
  EXPECT_TRUE(mission["formation_regained"].get<bool>()) << mission.dump();
  ASSERT_FALSE(mission["destination_t_s"].is_null());
  EXPECT_LT(mission["destination_t_s"].get<double>(), 146.54 + 10.0);
}

// Bus-off of agent 2 alone (60..63 s): it alone holds the bus-silent state, from within
// 0.5 s plus a tick, and leaves it within 0.1 s of the bus coming back; the others, who hear
// each other, never do. Unheard for 3 s, it is out of the membership and, heard again, leads
// for a tick before it hears the leader's claim; yielding, it goes back to the slot table it
// followed (before: it kept its own, with itself in slot 1, and rode beside the leader to the
// end, pushing it 50 m off the route: no V, no destination). Then the V and the destination.
TEST(Failsafe, ANodeInBusOffAloneHoldsTheBusSilentStateUntilTheBusComesBack) {
  const Flown f = fly("fault_bus_errors");
  expect_safe(f, "fault_bus_errors");
  for (std::size_t i = 0; i < kAgents; ++i) {
    const Held& h = f.bus_silent[i];
    std::printf("fault_bus_errors agent %zu: bus silent %.2f..%.2f s, %s\n", i + 1, h.first_in_s,
                h.last_in_s, failsafe_of(f, i)["bus_silent"].dump().c_str());
    if (i != 1) {
      EXPECT_LT(h.first_in_s, 0.0) << "agent " << i + 1 << " hears the others";
      continue;
    }
    ASSERT_GT(h.first_in_s, 0.0);
    EXPECT_GE(h.first_in_s, 60.0);
    EXPECT_LE(h.first_in_s, 60.0 + 0.5 + 0.02);
    EXPECT_LT(h.last_in_s, 63.0 + 0.1);
    EXPECT_GE(h.last_in_s, 62.9);
  }
  const auto& mission = f.metrics["mission"];
  EXPECT_TRUE(mission["formation_regained"].get<bool>()) << mission.dump();
  EXPECT_LT(f.metrics["formation"]["final_slot_error_max_m"].get<double>(), 1.0);
  ASSERT_FALSE(mission["destination_t_s"].is_null()) << mission.dump();
  EXPECT_LT(mission["destination_t_s"].get<double>(), 146.54 + 10.0);
}

// The leader crashed at 30 s (fault_leader_crash.toml): the followers without its state hold
// the leader-lost failsafe until the election, and their Heartbeats say so on the bus
// (decoded from frames.log); the counts in metrics.json are that failsafe's steps.
TEST(Failsafe, TheLeaderLostFailsafeIsCountedAndOnTheBus) {
  const Flown f = fly("fault_leader_crash");
  expect_safe(f, "fault_leader_crash");
  std::array<int, kAgents + 1> said{};  // Heartbeats with Failsafe = leader_lost, by sender
  std::ifstream log(f.out_dir + "/frames.log");
  std::string line, error;
  while (std::getline(log, line)) {
    swarm::tools::CandumpRecord r;
    if (!swarm::tools::parse_candump_line(line, r, error)) continue;
    swarm::can::Message m;
    if (swarm::can::decode(r.frame(), m) != swarm::can::Status::Ok) continue;
    if (m.type != swarm::can::MessageType::Heartbeat || m.sender > kAgents) continue;
    if (m.heartbeat.failsafe == FailsafeReason::LeaderLost) {
      EXPECT_EQ(m.heartbeat.mode, swarm::can::Mode::Failsafe);
      ++said[m.sender];
    }
  }
  int counted = 0;
  for (std::size_t i = 1; i < kAgents; ++i) {
    const auto& lost = failsafe_of(f, i)["leader_lost"];
    std::printf("fault_leader_crash agent %zu: leader lost %s, %d heartbeats said so\n", i + 1,
                lost.dump().c_str(), said[i + 1]);
    counted += lost["steps"].get<int>();
    EXPECT_EQ(lost["steps"].get<int>(),
              f.metrics["agent_diagnostics"][i]["leader_lost_steps"].get<int>());
    // A heartbeat a second: one said so for every 50 steps held, give or take one.
    EXPECT_NEAR(said[i + 1], lost["steps"].get<int>() / 50.0, 1.01);
  }
  EXPECT_GT(counted, 0) << "nobody held the leader-lost failsafe";
}

}  // namespace
