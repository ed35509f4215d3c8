// Frame loss (issue 11; docs/ALGORITHM.md "Collision avoidance", the age margin): the
// reference run (paper.toml, 5 agents) with 20 % and 30 % random loss at every receiver from
// 10 s (fault_loss_random*.toml) and a Gilbert-Elliott burst loss of mean 50 % for 2 s
// (fault_loss_burst.toml). A neighbour's state carries its age; the separation layer predicts
// it over the gap (its last velocity) and widens its margin with the age, up to
// state_stale_after (0.5 s). Asserted: every bound kept, the V regained, the destination, the
// leader never replaced, and under random loss no agent taken for deaf (bus-silent failsafe:
// 0.5 s with no frame of anyone, which 20 to 30 % loss of about 100 frames a second never
// gives).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <string>

#include "run_helpers.hpp"

namespace {

using swarm::sim::RecorderOptions;
using swarm::sim::Simulation;

struct Flown {
  nlohmann::json metrics;
  float max_age_s = 0.0f;  // the oldest neighbour state any agent flew on
};

Flown fly(const std::string& name) {
  const auto s = swarm::test::scenario("scenarios/" + name + ".toml");
  RecorderOptions out;
  out.out_dir = swarm::test::out_dir("loss_" + name);
  out.trace = false;
  Flown f;
  f.metrics = swarm::sim::run_scenario(s, {}, out, [&](const Simulation& sim) {
    for (std::size_t i = 0; i < sim.agents(); ++i) {
      const auto& c = sim.controller(i);
      const auto& cfg = c.config();
      const float dt = static_cast<float>(sim.dt_s());
      for (std::uint8_t id = 1; id <= sim.agents(); ++id) {
        swarm::fw::NeighbourState st;
        if (id != cfg.id &&
            c.neighbours().state(id, sim.tick(), cfg.state_stale_after_ticks, dt, st)) {
          f.max_age_s = std::max(f.max_age_s, st.age_s);
        }
      }
    }
    return true;
  });
  return f;
}

int sum_over_agents(const Flown& f, const char* reason, const char* what) {
  int n = 0;
  for (const auto& a : f.metrics["agent_diagnostics"]) n += a["failsafe"][reason][what].get<int>();
  return n;
}

void expect_flown_through(const Flown& f, const std::string& name, bool deaf_allowed) {
  const auto s = swarm::test::scenario("scenarios/" + name + ".toml");
  const auto& safety = f.metrics["safety"];
  const auto& mission = f.metrics["mission"];
  int elections = 0;
  for (const auto& a : f.metrics["agent_diagnostics"])
    elections += a["leader_elections"].get<int>();
  std::printf(
      "%s: min separation %.3f m, min clearance %.3f m, oldest neighbour state flown on %.2f s, "
      "V regained %s s, destination %s s, leader-lost failsafe %d steps, bus-silent %d steps "
      "(%d entries), elections %d\n",
      name.c_str(), safety["min_separation_m"].get<double>(),
      safety["min_clearance_m"].get<double>(), static_cast<double>(f.max_age_s),
      mission["reformation_t_s"].dump().c_str(), mission["destination_t_s"].dump().c_str(),
      sum_over_agents(f, "leader_lost", "steps"), sum_over_agents(f, "bus_silent", "steps"),
      sum_over_agents(f, "bus_silent", "entries"), elections);
  EXPECT_TRUE(safety["bounds_kept"].get<bool>()) << safety.dump();
  EXPECT_GE(safety["min_separation_m"].get<double>(), s.separation_m);
  EXPECT_GE(safety["min_clearance_m"].get<double>(), s.clearance_m);
  // The age is bounded by state_stale_after: an older state is not flown on.
  EXPECT_LE(f.max_age_s, s.state_stale_after_ms / 1000.0 + 0.021);
  EXPECT_TRUE(mission["formation_regained"].get<bool>()) << mission.dump();
  ASSERT_FALSE(mission["destination_t_s"].is_null());
  EXPECT_LT(mission["destination_t_s"].get<double>(), 146.54 + 20.0);
  EXPECT_EQ(elections, 0) << "frame loss alone replaced the leader";
  if (!deaf_allowed) {
    EXPECT_EQ(sum_over_agents(f, "bus_silent", "entries"), 0);
  }
}

TEST(FrameLoss, TwentyPercentRandomLossIsFlownThrough) {
  const Flown f = fly("fault_loss_random");
  expect_flown_through(f, "fault_loss_random", false);
  EXPECT_GT(f.max_age_s, 0.2f) << "the loss never aged a state: the test tests nothing";
}

TEST(FrameLoss, ThirtyPercentRandomLossIsFlownThrough) {
  const Flown f = fly("fault_loss_random_30");
  expect_flown_through(f, "fault_loss_random_30", false);
}

// Bursts of about 20 frames lost at a receiver (0.2 s of traffic): a receiver whose burst
// outlasts 0.5 s holds the bus-silent state until it ends (allowed, counted); the rest flies
// on predicted states.
TEST(FrameLoss, FiftyPercentBurstLossForTwoSecondsIsFlownThrough) {
  const Flown f = fly("fault_loss_burst");
  expect_flown_through(f, "fault_loss_burst", true);
}

}  // namespace

namespace {

// A missed command is recovered (issue 11): every frame to agent 4 is lost from 16.0 to
// 16.45 s, while the leader starts its gap episode (16.36 s) and sends its first
// ReshapeCommand. The leader repeats the command every state period while the episode lasts
// (broadcast.hpp), which is what a late joiner needs: agent 4 takes the leader's epoch and
// phase within one state period (0.1 s) plus a tick of the window's end, and never before it
// (it really missed it); the others within a period of the leader. Then the queue, the V and
// the destination as in the reference.
TEST(FrameLoss, AFollowerThatMissedTheReshapeCommandJoinsTheEpisodeWithinAPeriod) {
  const auto s = swarm::test::scenario("scenarios/fault_missed_command.toml");
  RecorderOptions out;
  out.out_dir = swarm::test::out_dir("loss_fault_missed_command");
  out.trace = false;
  double leader_s = -1.0;
  std::array<double, 6> joined_s{-1.0, -1.0, -1.0, -1.0, -1.0, -1.0};
  const nlohmann::json metrics = swarm::sim::run_scenario(s, {}, out, [&](const Simulation& sim) {
    const auto& leader = sim.controller(0).status();
    if (leader_s < 0.0 && leader.phase != swarm::can::Phase::Formation) leader_s = sim.time_s();
    if (leader_s < 0.0) return true;
    for (std::size_t i = 1; i < sim.agents() && i < joined_s.size(); ++i) {
      const auto& st = sim.controller(i).status();
      if (joined_s[i] < 0.0 && st.epoch == leader.epoch && st.phase != swarm::can::Phase::Formation)
        joined_s[i] = sim.time_s();
    }
    return true;
  });
  std::printf("fault_missed_command: the leader's episode from %.2f s; joined by", leader_s);
  for (std::size_t i = 1; i < 5; ++i) std::printf(" agent %zu at %.2f s", i + 1, joined_s[i]);
  std::printf("; min separation %.3f m, destination %s s\n",
              metrics["safety"]["min_separation_m"].get<double>(),
              metrics["mission"]["destination_t_s"].dump().c_str());
  ASSERT_GT(leader_s, 16.0);
  ASSERT_LT(leader_s, 16.45) << "the episode no longer starts inside the loss window";
  for (std::size_t i = 1; i < 5; ++i) {
    ASSERT_GT(joined_s[i], 0.0) << "agent " << i + 1 << " never joined";
    if (i == 3) {
      EXPECT_GE(joined_s[i], 16.45) << "agent 4 heard the command inside the loss window";
      EXPECT_LE(joined_s[i], 16.45 + 0.1 + 0.02);
    } else {
      EXPECT_LE(joined_s[i] - leader_s, 0.1 + 0.02);
    }
  }
  EXPECT_TRUE(metrics["safety"]["bounds_kept"].get<bool>());
  EXPECT_TRUE(metrics["mission"]["formation_regained"].get<bool>());
  ASSERT_FALSE(metrics["mission"]["destination_t_s"].is_null());
  EXPECT_LT(metrics["mission"]["destination_t_s"].get<double>(), 146.54 + 5.0);
}

// Every frame to agent 3 lost while the leader sends the Turn-Back slot table (40.82 s, each
// agent's frame three times): agent 3 misses the whole set. The leader sends the table in
// force again every heartbeat period while Turn-Back lasts (broadcast.cpp), so agent 3 holds
// it within a period of the loss's end. Without the repeat it never did: it stayed in the
// queue, the leader in Turn-Back, and the V was never regained.
TEST(FrameLoss, AFollowerThatMissedTheSlotTableTakesItFromTheRepeat) {
  const auto s = swarm::test::scenario("scenarios/fault_missed_slots.toml");
  RecorderOptions out;
  out.out_dir = swarm::test::out_dir("loss_fault_missed_slots");
  out.trace = false;
  double table_s = -1.0;  // the leader's table of this Turn-Back in force
  std::array<double, 6> held_s{-1.0, -1.0, -1.0, -1.0, -1.0, -1.0};
  const auto same_table = [](const swarm::fw::SlotTable& a, const swarm::fw::SlotTable& b,
                             std::uint8_t n) {
    for (std::uint8_t id = 1; id <= n; ++id) {
      if (a.slot_of(id) != b.slot_of(id)) return false;
    }
    return true;
  };
  const nlohmann::json metrics = swarm::sim::run_scenario(s, {}, out, [&](const Simulation& sim) {
    const auto& leader = sim.controller(0);
    const auto n = static_cast<std::uint8_t>(sim.agents());
    if (table_s < 0.0 && leader.status().phase == swarm::can::Phase::TurnBack) {
      bool reordered = false;  // the V's table is the identity: the registration's is not
      for (std::uint8_t id = 1; id <= n; ++id) reordered |= leader.slots().slot_of(id) != id;
      if (reordered) table_s = sim.time_s();
    }
    if (table_s < 0.0) return true;
    for (std::size_t i = 1; i < sim.agents() && i < held_s.size(); ++i) {
      if (held_s[i] < 0.0 && same_table(sim.controller(i).slots(), leader.slots(), n))
        held_s[i] = sim.time_s();
    }
    return true;
  });
  std::printf("fault_missed_slots: the leader's table from %.2f s; held by", table_s);
  for (std::size_t i = 1; i < 5; ++i) std::printf(" agent %zu at %.2f s", i + 1, held_s[i]);
  std::printf("; V regained %s s, destination %s s\n",
              metrics["mission"]["reformation_t_s"].dump().c_str(),
              metrics["mission"]["destination_t_s"].dump().c_str());
  ASSERT_GT(table_s, 40.5);
  ASSERT_LT(table_s, 40.98) << "the table is no longer sent inside the loss window";
  for (std::size_t i = 1; i < 5; ++i) {
    ASSERT_GT(held_s[i], 0.0) << "agent " << i + 1 << " never held the leader's table";
    if (i == 2) {
      EXPECT_GE(held_s[i], 40.98) << "agent 3 heard the table inside the loss window";
      EXPECT_LE(held_s[i], 40.98 + 1.0 + 0.1) << "not within a heartbeat period";
    } else {
      EXPECT_LE(held_s[i] - table_s, 0.1);
    }
  }
  EXPECT_TRUE(metrics["safety"]["bounds_kept"].get<bool>());
  EXPECT_TRUE(metrics["mission"]["formation_regained"].get<bool>()) << metrics["mission"].dump();
  ASSERT_FALSE(metrics["mission"]["destination_t_s"].is_null());
  EXPECT_LT(metrics["mission"]["destination_t_s"].get<double>(), 146.54 + 5.0);
}

}  // namespace
