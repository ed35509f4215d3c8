// Membership (firmware/membership.hpp, issue 11): a follower silent past its timeout must not
// hold a phase. The reference run (paper.toml, 5 agents) with follower 5 crashed in Reshape,
// silent in Reshape and back later, and silent in Turn-Back and back later
// (scenarios/fault_follower_*.toml). Before membership, the crash left the leader in Reshape to
// the end and the Turn-Back silence left it in Turn-Back to the end (the position metric still
// said "regained" there: the protocol state is asserted here, not only the metric).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "run_helpers.hpp"

namespace {

using swarm::can::Phase;
using swarm::sim::RecorderOptions;
using swarm::sim::Simulation;

struct PhaseSpan {
  Phase phase;
  double from_s;
};

struct Flown {
  nlohmann::json metrics;
  std::vector<PhaseSpan> leader_phases;
  double end_s = 0.0;
  std::array<std::uint8_t, swarm::fw::kMaxAgents + 1> leader_slots{};  // at the end
  bool member5_at_end = false;                                         // the leader's view
  bool tables_agree = true;  // every stepped agent in Formation holds the leader's table
};

Flown fly(const std::string& name) {
  const auto s = swarm::test::scenario("scenarios/" + name + ".toml");
  RecorderOptions out;
  out.out_dir = swarm::test::out_dir("membership_" + name);
  out.trace = false;
  Flown f;
  f.metrics = swarm::sim::run_scenario(s, {}, out, [&](const Simulation& sim) {
    const auto& leader = sim.controller(0);
    const Phase p = leader.status().phase;
    if (f.leader_phases.empty() || f.leader_phases.back().phase != p) {
      f.leader_phases.push_back({p, sim.time_s()});
    }
    f.end_s = sim.time_s();
    if (sim.tick() % 50 == 0 && p == Phase::Formation) {
      for (std::size_t i = 1; i < sim.agents(); ++i) {
        if (sim.crashed(i) || sim.controller(i).status().phase != Phase::Formation) continue;
        for (std::uint8_t a = 1; a <= sim.agents(); ++a) {
          if (sim.controller(i).slots().slot_of(a) != leader.slots().slot_of(a)) {
            f.tables_agree = false;
          }
        }
      }
    }
    for (std::uint8_t a = 1; a <= sim.agents(); ++a) f.leader_slots[a] = leader.slots().slot_of(a);
    f.member5_at_end = leader.membership().member(5);
    return true;
  });
  return f;
}

// What every case must show: both bounds kept, the destination reached, the survivors back in
// the V (mission_metrics leaves crashed agents out: the survivors' true slot errors within the
// tolerance for 5 s), and the leader's phases Formation, Reshape, Turn-Back, Formation, with
// Reshape and Turn-Back each within a bound (reference run: 24.3 s and 22.2 s).
void expect_not_held(const Flown& f, const std::string& name) {
  const auto s = swarm::test::scenario("scenarios/" + name + ".toml");
  const auto& safety = f.metrics["safety"];
  EXPECT_TRUE(safety["bounds_kept"].get<bool>()) << safety.dump();
  EXPECT_GE(safety["min_separation_m"].get<double>(), s.separation_m);
  EXPECT_GE(safety["min_clearance_m"].get<double>(), s.clearance_m);
  const auto& mission = f.metrics["mission"];
  EXPECT_TRUE(mission["formation_regained"].get<bool>()) << mission.dump();
  EXPECT_FALSE(mission["destination_t_s"].is_null()) << mission.dump();
  std::vector<Phase> phases;
  for (const PhaseSpan& p : f.leader_phases) phases.push_back(p.phase);
  ASSERT_EQ(phases, (std::vector<Phase>{Phase::Formation, Phase::Reshape, Phase::TurnBack,
                                        Phase::Formation}))
      << "the leader's phases";
  constexpr double kMaxPhase_s = 40.0;
  EXPECT_LT(f.leader_phases[2].from_s - f.leader_phases[1].from_s, kMaxPhase_s) << "Reshape";
  EXPECT_LT(f.leader_phases[3].from_s - f.leader_phases[2].from_s, kMaxPhase_s) << "Turn-Back";
  EXPECT_TRUE(f.tables_agree);
  for (const PhaseSpan& p : f.leader_phases) {
    std::printf("%s: leader phase %d from %.2f s\n", name.c_str(), static_cast<int>(p.phase),
                p.from_s);
  }
}

// The V shrinks from its tail: the survivors take slots 2..4, the crashed agent keeps the
// outermost slot (5), left empty; it never rejoins.
TEST(Membership, AFollowerCrashedInReshapeDoesNotHoldThePhase) {
  const Flown f = fly("fault_follower_crash");
  expect_not_held(f, "fault_follower_crash");
  EXPECT_EQ(f.leader_slots[5], 5);
  std::vector<std::uint8_t> survivors{f.leader_slots[2], f.leader_slots[3], f.leader_slots[4]};
  std::sort(survivors.begin(), survivors.end());
  EXPECT_EQ(survivors, (std::vector<std::uint8_t>{2, 3, 4}));
  EXPECT_FALSE(f.member5_at_end);
}

// Silent from 30 s (in the queue) to 60 s: registered without it (slot 5 left to it), it
// flies that slot (it still receives) and is a member again once heard at 60 s; its slot
// error counts in the metric (it is not crashed).
TEST(Membership, AFollowerSilentInReshapeIsLeftOutAndRejoins) {
  const Flown f = fly("fault_follower_silent");
  expect_not_held(f, "fault_follower_silent");
  EXPECT_EQ(f.leader_slots[5], 5);
  EXPECT_TRUE(f.member5_at_end);
}

// Silent from 41.5 s, after the registration has placed it, to 60 s: the check that ends
// Turn-Back leaves it out 3 s later (offline_after_ticks) instead of waiting for good.
TEST(Membership, AFollowerSilentInTurnBackDoesNotHoldIt) {
  const Flown f = fly("fault_follower_silent_turnback");
  expect_not_held(f, "fault_follower_silent_turnback");
  EXPECT_TRUE(f.member5_at_end);
  EXPECT_LT(f.leader_phases[3].from_s, 60.0);
}

}  // namespace
