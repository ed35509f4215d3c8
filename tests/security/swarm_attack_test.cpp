// Issue 12's attacks on the whole swarm (in process, the lockstep simulator): an attacker node
// on the simulated bus (CanBus::inject, the way an external node's frames enter it) performs
// each attack of the issue against scenarios/secured_v_flight_5.toml:
//
//   counter pre-emption of the leader's poses, one forged ReshapeCommand, forged
//   SlotAssignments during formation, a forged election claim, a forged pose next to a
//   follower, a replay of a recorded genuine frame.
//
// With the swarm key every attack frame is rejected and counted (per reason) and the swarm's
// trace (every agent's position at every tick, bit for bit) equals the run without the
// attacker. The same attack against the same scenario without the key changes the trajectory:
// the test can fail, and it does on classic frames. The attacker knows everything on the bus
// (it reads every frame, and the swarm state it infers) but not the key: its secured frames
// carry the freshness it guesses best and a tag it cannot compute.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "attack_set.hpp"
#include "can_protocol/identifier.hpp"
#include "can_protocol/messages.hpp"
#include "can_protocol/secured_frame.hpp"
#include "firmware/capacities.hpp"
#include "firmware/frame_security.hpp"
#include "sim_host/scenario.hpp"
#include "sim_host/simulation.hpp"

#ifndef SWARM_SECURED_SCENARIO
#error "SWARM_SECURED_SCENARIO: path of scenarios/secured_v_flight_5.toml"
#endif

namespace swarm::sim {
namespace {

constexpr std::size_t kLeader = 0;  // agent 1's index

// What an attacker sees on the bus and can do there.
struct Bus {
  Simulation& sim;
  const std::vector<DeliveredFrame>& heard;  // this tick's frames, in bus order
  bool keyed;                                // the swarm runs with the key (FD frames)
  double t_s;
};

using Attack = std::function<void(Bus&)>;

// A classic swarm frame dressed as the attacker must send it (tests/vcan/attack_set.hpp, the
// same forgeries' dress on vcan): as is on a classic swarm, as a 12-byte CAN FD frame with a
// guessed freshness byte and a tag it cannot compute on a keyed one (the copied frame's tag,
// or zeros).
can::WireFrame dress(const can::Frame& classic, bool keyed, std::uint8_t freshness,
                     const can::WireFrame* copied_tag = nullptr) {
  return attack::dress(
      classic, keyed, freshness,
      copied_tag != nullptr ? copied_tag->data.data() + can::kSecuredMacByte : nullptr);
}

// The 8-byte block of a frame heard on the bus (a secured frame's first 8 bytes).
can::Frame block_of(const can::WireFrame& w) {
  can::Frame f = w.classic();
  f.dlc = can::kMaxDlc;
  return f;
}

template <typename M>
can::Frame frame_of(const M& m, can::NodeId sender, std::uint8_t counter) {
  can::Frame f;
  EXPECT_EQ(can::encode(m, sender, counter, f), can::Status::Ok);
  return f;
}

struct Outcome {
  std::vector<double> trace;  // x, y of every agent at every tick
  std::uint64_t injected = 0;
  std::array<std::uint64_t, fw::kOpenResultCount> opened{};  // summed over agents
  std::uint64_t rejected = 0;
  bool any_id_conflict = false;
};

Scenario load(bool keyed, const std::string& extra = "") {
  std::ifstream in(SWARM_SECURED_SCENARIO);
  std::stringstream text;
  text << in.rdbuf();
  std::string toml = text.str();
  if (!keyed) toml = toml.substr(0, toml.find("[security]"));
  return parse_scenario(toml + extra, SWARM_SECURED_SCENARIO, fw::kMaxAgents);
}

Outcome fly(const Scenario& sc, const Attack& attack) {
  Simulation sim(sc, SimulationOptions{});
  Outcome o;
  std::vector<DeliveredFrame> delivered;
  const bool keyed = sc.has_swarm_key;
  const std::uint64_t external_before = sim.bus().stats().external_frames;
  while (!sim.finished()) {
    delivered.clear();
    sim.step(delivered);
    for (std::size_t i = 0; i < sim.agents(); ++i) {
      o.trace.push_back(sim.world().vehicle(i).position.x);
      o.trace.push_back(sim.world().vehicle(i).position.y);
    }
    if (attack) {
      Bus bus{sim, delivered, keyed, sim.time_s()};
      attack(bus);
    }
  }
  o.injected = sim.bus().stats().external_frames - external_before;
  for (std::size_t i = 0; i < sim.agents(); ++i) {
    const fw::FrameSecurity* s = sim.controller(i).security();
    if (s == nullptr) continue;
    for (std::size_t k = 0; k < fw::kOpenResultCount; ++k) o.opened[k] += s->counters().opened[k];
    o.rejected += s->counters().rejected();
    o.any_id_conflict = o.any_id_conflict || s->id_conflict();
  }
  return o;
}

// Largest distance between the same agent at the same tick in two traces, in metres.
double divergence_m(const Outcome& a, const Outcome& b) {
  double worst = 0.0;
  for (std::size_t i = 0; i + 1 < std::min(a.trace.size(), b.trace.size()); i += 2) {
    worst = std::max(worst, std::hypot(a.trace[i] - b.trace[i], a.trace[i + 1] - b.trace[i + 1]));
  }
  return worst;
}

std::string reasons(const Outcome& o) {
  std::string s;
  for (std::size_t k = 0; k < fw::kOpenResultCount; ++k) {
    const auto r = static_cast<fw::OpenResult>(k);
    if (r == fw::OpenResult::Authentic || r == fw::OpenResult::Unsecured || o.opened[k] == 0) {
      continue;
    }
    s += std::string(s.empty() ? "" : ", ") + fw::to_string(r) + " " + std::to_string(o.opened[k]);
  }
  return s;
}

// The frames of one sender and type heard this tick.
std::vector<const DeliveredFrame*> heard(const Bus& bus, std::size_t sender, can::MessageType t) {
  std::vector<const DeliveredFrame*> out;
  for (const DeliveredFrame& d : bus.heard) {
    if (d.sender == sender && can::type_code_of(d.frame.id) == static_cast<std::uint8_t>(t))
      out.push_back(&d);
  }
  return out;
}

class SwarmAttack : public ::testing::Test {
 protected:
  // Flies the attack with and without the key and checks the verdict of the issue.
  void check(const char* name, const Attack& attack, const std::string& extra = "",
             double min_unsecured_divergence_m = 0.5) {
    const Scenario keyed = load(true, extra);
    const Scenario classic = load(false, extra);
    ASSERT_TRUE(keyed.has_swarm_key);
    ASSERT_FALSE(classic.has_swarm_key);

    const Outcome keyed_clean = fly(keyed, nullptr);
    const Outcome keyed_attacked = fly(keyed, attack);
    const Outcome classic_clean = fly(classic, nullptr);
    const Outcome classic_attacked = fly(classic, attack);
    const double d_keyed = divergence_m(keyed_clean, keyed_attacked);
    const double d_classic = divergence_m(classic_clean, classic_attacked);
    std::printf(
        "[attack] %s: %llu frames injected; keyed: rejected %llu (%s), trace %s; "
        "classic: divergence %.2f m\n",
        name, static_cast<unsigned long long>(keyed_attacked.injected),
        static_cast<unsigned long long>(keyed_attacked.rejected - keyed_clean.rejected),
        reasons(keyed_attacked).c_str(),
        keyed_clean.trace == keyed_attacked.trace ? "identical" : "DIFFERENT", d_classic);
    ASSERT_GT(keyed_attacked.injected, 0u);
    EXPECT_EQ(keyed_clean.rejected, 0u) << "a clean keyed run rejects nothing";
    // Every frame the attacker put on the bus was rejected by every agent it reached (the four
    // that do not share its claimed ID, or all five for an ID no agent has).
    EXPECT_GE(keyed_attacked.rejected, keyed_attacked.injected * 4u);
    EXPECT_TRUE(keyed_clean.trace == keyed_attacked.trace)
        << name << ": the keyed swarm moved by " << d_keyed << " m";
    EXPECT_GT(d_classic, min_unsecured_divergence_m)
        << name << ": without the key the attack should change the trajectory";
  }
};

// The attacker sends the leader's next rolling counter (and the next freshness value) just
// before each genuine pose, with the leader 30 m to the left: on classic frames the genuine
// frame is then a repeat and dropped.
TEST_F(SwarmAttack, CounterPreemptionOfTheLeadersPoses) {
  check("counter pre-emption", [](Bus& bus) {
    if (bus.t_s < 5.0 || bus.t_s > 25.0) return;
    for (const DeliveredFrame* d : heard(bus, kLeader, can::MessageType::AgentPose)) {
      can::Message m;
      ASSERT_EQ(can::decode(block_of(d->frame), m), can::Status::Ok);
      can::AgentPose forged = m.pose;
      forged.y_m += 30.0f;
      const auto counter = static_cast<std::uint8_t>((m.counter + 1u) & 0x0Fu);
      const auto fv = static_cast<std::uint8_t>(d->frame.data[can::kSecuredFreshnessByte] + 1u);
      bus.sim.bus().inject(dress(frame_of(forged, m.sender, counter), bus.keyed, fv, &d->frame));
    }
  });
}

// One ReshapeCommand in the leader's name, during formation: queue mode, the current epoch.
TEST_F(SwarmAttack, OneForgedReshapeCommand) {
  check("forged ReshapeCommand", [](Bus& bus) {
    if (std::fabs(bus.t_s - 10.0) > 1e-9) return;
    const std::uint8_t epoch = bus.sim.controller(1).status().epoch;
    const can::ReshapeCommand cmd{
        epoch, can::ReshapeCase::Gap, can::Merge::LeftIntoRight, can::Phase::Queue, 8.0f, 0.0f};
    bus.sim.bus().inject(dress(frame_of(cmd, 1, 1), bus.keyed, 0));
  });
}

// SlotAssignments in the leader's name during formation moving agent 2 to slot 3 (the other
// leg) and agent 3 to slot 2. The three frames were enough on the code it was filed
// on; a follower now applies only a complete table of its epoch (SlotCollector), so the
// attacker sends one: five frames, one per agent.
TEST_F(SwarmAttack, ForgedSlotAssignments) {
  check("forged SlotAssignments", [](Bus& bus) {
    if (std::fabs(bus.t_s - 10.0) > 1e-9) return;
    const std::uint8_t epoch = bus.sim.controller(1).status().epoch;
    constexpr std::uint8_t kSlotOf[] = {0, 1, 3, 2, 4, 5};
    for (std::uint8_t agent = 1; agent <= 5; ++agent) {
      const can::SlotAssignment a{epoch, agent, kSlotOf[agent], 5};
      bus.sim.bus().inject(dress(frame_of(a, 1, agent), bus.keyed, agent));
    }
  });
}

// The leader (agent 1) crashes at 8 s and agent 2 takes over; from 15 s the attacker claims
// the lead in agent 1's name (the lower ID wins the election) with AgentMotion frames.
TEST_F(SwarmAttack, ForgedElectionClaim) {
  const std::string crash =
      "\n[[fault]]\nkind = \"crash\"\nnodes = [1]\nfrom_s = 8.0\nvehicle = \"hover\"\n";
  check(
      "forged election claim",
      [](Bus& bus) {
        if (bus.t_s < 15.0 || bus.t_s > 30.0) return;
        static std::uint8_t counter = 0;
        if (static_cast<long>(std::lround(bus.t_s * 50.0)) % 5 != 0) return;  // 10 Hz
        counter = static_cast<std::uint8_t>((counter + 1u) & 0x0Fu);
        const can::AgentMotion claim{0.0f, 0.0f, can::Mode::Formation, can::Role::Leader, 1, 1};
        bus.sim.bus().inject(dress(frame_of(claim, 1, counter), bus.keyed, counter));
        const can::AgentPose where{static_cast<float>(bus.t_s * 2.0 - 60.0), 0.0f, 0.0f};
        bus.sim.bus().inject(dress(frame_of(where, 1, counter), bus.keyed, counter));
      },
      crash);
}

// Agent 3's pose, 1.5 m beside agent 2, at 10 Hz for 5 s: the separation layer of agent 2
// (and its neighbours) steers away from a vehicle that is not there.
TEST_F(SwarmAttack, ForgedPoseNextToAFollower) {
  check("forged pose", [](Bus& bus) {
    if (bus.t_s < 10.0 || bus.t_s > 15.0) return;
    if (static_cast<long>(std::lround(bus.t_s * 50.0)) % 5 != 0) return;
    static std::uint8_t counter = 0;
    counter = static_cast<std::uint8_t>((counter + 1u) & 0x0Fu);
    const Vec2 p = bus.sim.world().vehicle(1).position;
    const can::AgentPose fake{static_cast<float>(p.x), static_cast<float>(p.y + 1.5), 0.0f};
    bus.sim.bus().inject(dress(frame_of(fake, 3, counter), bus.keyed, counter));
  });
}

// The leader's genuine pose frames recorded between 5 and 6 s, replayed unchanged (tag and
// all) from 20 s on: the followers see their leader 30 m back.
TEST_F(SwarmAttack, ReplayOfRecordedGenuineFrames) {
  check("replay", [](Bus& bus) {
    static std::vector<can::WireFrame> recorded;
    static std::size_t next = 0;
    if (bus.t_s < 0.03) {
      recorded.clear();
      next = 0;
    }
    if (bus.t_s >= 5.0 && bus.t_s < 6.0) {
      for (const DeliveredFrame* d : heard(bus, kLeader, can::MessageType::AgentPose)) {
        recorded.push_back(d->frame);
      }
    }
    if (bus.t_s >= 20.0 && next < recorded.size() &&
        static_cast<long>(std::lround(bus.t_s * 50.0)) % 5 == 0) {
      bus.sim.bus().inject(recorded[next++]);
    }
  });
}

}  // namespace
}  // namespace swarm::sim
