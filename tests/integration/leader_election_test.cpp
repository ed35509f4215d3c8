// Leader loss (issue 11; docs/ALGORITHM.md "Leader loss"): the reference run (paper.toml, 5
// agents) with the leader lost in V flight (transmitter silent 10..40 s, and crashed at 30 s
// just before the gap), inside the gap with the queue behind it (silent from 36 s to the end)
// and in Turn-Back (crashed at 62 s). The election is checked from the simulation itself (a
// new leader within offline_after plus a tick, never two leaders among the agents whose frames
// reach the bus beyond one state period after a partition heals); the formation and the
// destination from metrics.json, which measures them around the acting leader
// (mission_metrics.hpp): every bound kept, the survivors back in the V around the new leader
// and the new leader at the destination.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "firmware/formation.hpp"
#include "run_helpers.hpp"
#include "sim_host/run_recorder.hpp"
#include "sim_host/world.hpp"

namespace {

using swarm::can::Role;
using swarm::sim::RecorderOptions;
using swarm::sim::Simulation;

struct Lost {
  double fault_from_s;   // the leader lost from here
  double fault_until_s;  // its transmitter back (a partition healed); large: never
  bool crash;            // its controller crashed (not counted as a leader after)
};

struct Flown {
  nlohmann::json metrics;
  double elected_s = -1.0;            // first tick a survivor other than 1 leads
  double two_leaders_s = 0.0;         // time with two transmitting leaders (the healed partition)
  double two_leaders_silent_s = 0.0;  // time with two leaders, one of them silent (partition)
  int final_leaders = 0;              // transmitting leaders at the end
  int final_leader = 0;
  bool followers_agree = true;        // at the end every survivor follows leader()'s agent
  double longest_phase_s = 0.0;       // the acting leader's longest stay out of Formation
  bool old_leader_led_again = false;  // agent 1 led after a successor did
};

Flown fly(const std::string& name, const Lost& lost) {
  const auto s = swarm::test::scenario("scenarios/" + name + ".toml");
  RecorderOptions out;
  out.out_dir = swarm::test::out_dir("leader_" + name);
  out.trace = false;
  Flown f;
  double phase_since = 0.0;
  swarm::can::Phase phase = swarm::can::Phase::Formation;
  f.metrics = swarm::sim::run_scenario(s, {}, out, [&](const Simulation& sim) {
    const double t = sim.time_s();
    // The acting leader: the lowest transmitting, uncrashed agent that leads (rule 1's order).
    for (std::size_t i = 0; i < sim.agents(); ++i) {
      const bool silent = i == 0 && t >= lost.fault_from_s && t < lost.fault_until_s;
      if (sim.crashed(i) || silent || sim.controller(i).status().role != Role::Leader) continue;
      if (i == 0 && f.elected_s > 0.0) f.old_leader_led_again = true;
      const swarm::can::Phase p = sim.controller(i).status().phase;
      if (p != phase) {
        phase = p;
        phase_since = t;
      }
      if (p != swarm::can::Phase::Formation && t - phase_since > f.longest_phase_s) {
        f.longest_phase_s = t - phase_since;
      }
      break;
    }
    int leaders = 0;
    int transmitting = 0;
    int leader = 0;
    for (std::size_t i = 0; i < sim.agents(); ++i) {
      if (sim.crashed(i) || sim.controller(i).status().role != Role::Leader) continue;
      ++leaders;
      leader = static_cast<int>(i) + 1;
      const bool silent = i == 0 && t >= lost.fault_from_s && t < lost.fault_until_s;
      if (!silent) ++transmitting;
      if (i != 0 && f.elected_s < 0.0) f.elected_s = t;
    }
    if (transmitting > 1) f.two_leaders_s += sim.dt_s();
    if (leaders > 1 && transmitting <= 1) f.two_leaders_silent_s += sim.dt_s();
    f.final_leaders = transmitting;
    f.final_leader = leader;
    if (sim.tick() + 1 < sim.total_ticks() || leader == 0) return true;
    for (std::size_t i = 0; i < sim.agents(); ++i) {
      if (static_cast<int>(i) + 1 == leader || sim.crashed(i)) continue;
      if (sim.controller(i).status().leader == 0) f.followers_agree = false;
    }
    return true;
  });
  std::printf(
      "%s: leader lost at %.2f s, new leader at %.2f s (+%.2f s), two transmitting leaders "
      "%.2f s, two leaders with one silent %.2f s, survivors in the V from %s s, at the "
      "destination %s s, min separation %.3f m, min clearance %.3f m, longest phase out of "
      "formation %.2f s\n",
      name.c_str(), lost.fault_from_s, f.elected_s, f.elected_s - lost.fault_from_s,
      f.two_leaders_s, f.two_leaders_silent_s,
      f.metrics["mission"]["reformation_t_s"].dump().c_str(),
      f.metrics["mission"]["destination_t_s"].dump().c_str(),
      f.metrics["safety"]["min_separation_m"].get<double>(),
      f.metrics["safety"]["min_clearance_m"].get<double>(), f.longest_phase_s);
  return f;
}

// What every case must show: every bound kept, a new leader within offline_after (3 s) plus
// 0.1 s, two transmitting leaders for at most one state period (0.1 s) plus a tick, one at
// the end.
void expect_safe_and_elected(const Flown& f, const Lost& lost, const std::string& name) {
  const auto s = swarm::test::scenario("scenarios/" + name + ".toml");
  const auto& safety = f.metrics["safety"];
  EXPECT_TRUE(safety["bounds_kept"].get<bool>()) << safety.dump();
  ASSERT_GT(f.elected_s, 0.0) << "no new leader";
  EXPECT_LE(f.elected_s - lost.fault_from_s, s.offline_after_ms / 1000.0 + 0.1);
  EXPECT_LE(f.two_leaders_s, 0.1 + 0.02);
  EXPECT_EQ(f.final_leaders, 1);
}

// And where the lost leader does not close the way, from metrics.json (around the acting
// leader): re-formed (every survivor within tolerance of its slot around the new leader for
// formation_hold_s) within 60 s of the loss and in the V at the end, and the new leader at
// the destination within 20 s of the reference's arrival (paper.toml: 146.54 s).
void expect_survived(const Flown& f, const Lost& lost, const std::string& name,
                     double reform_within_s = 60.0) {
  expect_safe_and_elected(f, lost, name);
  const auto& mission = f.metrics["mission"];
  ASSERT_TRUE(mission["formation_regained"].get<bool>()) << mission.dump();
  EXPECT_LT(mission["reformation_t_s"].get<double>() - lost.fault_from_s, reform_within_s);
  const auto s = swarm::test::scenario("scenarios/" + name + ".toml");
  EXPECT_LT(f.metrics["formation"]["final_slot_error_max_m"].get<double>(), s.slot_tolerance_m);
  ASSERT_FALSE(mission["destination_t_s"].is_null()) << "the new leader never arrived";
  EXPECT_LT(mission["destination_t_s"].get<double>(), 146.54 + 20.0);
  EXPECT_TRUE(f.followers_agree);
}

// The bounds where the lost leader closes the gap (docs/ALGORITHM.md "Leader loss"): the
// survivors take it as part of the obstacle picture (held_vehicles.hpp): the 8 m gap less its
// disc is narrower than Safe_dist, so the successor goes round the blocks (case 2), a detour
// of about 2 x 36 m at cruise speed (about 48 s). Re-formed within 120 s of the loss and in
// the V at the end, at the destination within 45 s of the reference's arrival (146.54 s), no
// phase out of Formation longer than 90 s, every bound kept, the old leader never leading
// again once succeeded.
void expect_went_round(const Flown& f, const Lost& lost, const std::string& name) {
  expect_safe_and_elected(f, lost, name);
  const auto& mission = f.metrics["mission"];
  ASSERT_TRUE(mission["formation_regained"].get<bool>()) << mission.dump();
  EXPECT_LT(mission["reformation_t_s"].get<double>() - lost.fault_from_s, 120.0);
  const auto s = swarm::test::scenario("scenarios/" + name + ".toml");
  EXPECT_LT(f.metrics["formation"]["final_slot_error_max_m"].get<double>(), s.slot_tolerance_m);
  ASSERT_FALSE(mission["destination_t_s"].is_null()) << "the new leader never arrived";
  EXPECT_LT(mission["destination_t_s"].get<double>(), 146.54 + 45.0);
  EXPECT_LT(f.longest_phase_s, 90.0);
  EXPECT_FALSE(f.old_leader_led_again);
  EXPECT_TRUE(f.followers_agree);
}

// A partition: agent 1 keeps flying and hears everyone while nobody hears it; 2 leads the
// others from 13 s. Agent 1 hears 2 claim the lead for offline_after (3 s) without a break:
// nobody hears it, so it yields and follows 2 (SwarmState rule 3). Heard again at 40 s it says
// follower: 2 keeps the swarm (before: 2 yielded back to it, a second disruption).
TEST(LeaderLoss, LeaderSilentInVFlightYieldsToItsSuccessorWhoKeepsTheSwarm) {
  const Lost lost{10.0, 40.0, false};
  const Flown f = fly("fault_leader_silent", lost);
  expect_survived(f, lost, "fault_leader_silent", 70.0);
  EXPECT_EQ(f.final_leader, 2);
  EXPECT_FALSE(f.old_leader_led_again);
  EXPECT_LT(f.longest_phase_s, 60.0);
}

// The crashed leader hovers at the gap's mouth (104.98, -4.79): a vehicle in the air where
// it was last heard. The survivors keep clear of it (the soft separation constraint and its
// disc in the scan); 2 leads them round the blocks, since the gap it leaves is too narrow.
// (Before: they held in front of the gap for good, no V and no destination.)
TEST(LeaderLoss, LeaderCrashedAtTheGapIsSucceededAndTheSwarmGoesRound) {
  const Lost lost{30.0, 1e9, true};
  const Flown f = fly("fault_leader_crash", lost);
  expect_went_round(f, lost, "fault_leader_crash");
  EXPECT_EQ(f.final_leader, 2);
}

// Silent inside the gap, 36..170 s: 2 leads from 39 s; 1 yields at about 42 s and follows
// (it hears everyone, takes the whole of each separation correction). Its last position in
// the gap is held by the others (they cannot tell it from a crash): they go round it.
TEST(LeaderLoss, LeaderSilentInTheGapYieldsAndTheSurvivorsGoRound) {
  const Lost lost{36.0, 170.0, false};
  const Flown f = fly("fault_leader_silent_gap", lost);
  expect_went_round(f, lost, "fault_leader_silent_gap");
  EXPECT_EQ(f.final_leader, 2);
}

TEST(LeaderLoss, LeaderCrashedInTurnBackIsSucceededAndTheVReformed) {
  const Lost lost{62.0, 1e9, true};
  const Flown f = fly("fault_leader_crash_turnback", lost);
  expect_survived(f, lost, "fault_leader_crash_turnback");
  EXPECT_EQ(f.final_leader, 2);
  EXPECT_LT(f.longest_phase_s, 60.0);
}

// A receiver deaf to the leader alone (agent 2 misses every frame of agent 1 from 10 s; the
// others hear agent 1, agent 1 hears everyone). Agent 2 hears no leader: it elects itself at
// 13 s and claims the lead. Agent 1 hears that claim without a break, but agents 3 to 5 name
// it leader in their Heartbeats: it is heard, and it does not yield (before, rule 3 made it
// yield at 20.8 s, the swarm followed agent 2 and never got through the gap). It leads 3 to
// 5 through the gap, re-forms them and arrives; it takes whole separation corrections while
// agent 2 claims (agent 2 does not know where it is). Agent 2 flies the mission as a swarm of
// one.
TEST(LeaderLoss, AReceiverDeafToTheLeaderAloneDoesNotUnseatIt) {
  const auto s = swarm::test::scenario("scenarios/fault_leader_deaf_receiver.toml");
  int ticks_1_not_leading = 0;
  int ticks_others_leading = 0;  // agents 3 to 5
  std::vector<double> final_slot_error(s.agents, -1.0);
  const nlohmann::json m = swarm::test::fly_without_trace(
      s, "leader_deaf_receiver", [&](const swarm::sim::Simulation& sim) {
        if (sim.time_s() > 1.0 && sim.controller(0).status().role != Role::Leader) {
          ++ticks_1_not_leading;
        }
        for (std::size_t i = 2; i < sim.agents(); ++i) {
          if (sim.controller(i).status().role == Role::Leader) ++ticks_others_leading;
        }
        if (sim.tick() + 1 == sim.total_ticks()) {
          for (std::size_t i = 0; i < sim.agents(); ++i) {
            final_slot_error[i] = swarm::sim::slot_error_m(sim, i, 0);
          }
        }
        return true;
      });
  EXPECT_TRUE(m["safety"]["bounds_kept"].get<bool>()) << m["safety"].dump();
  EXPECT_EQ(ticks_1_not_leading, 0);
  EXPECT_EQ(ticks_others_leading, 0);
  const auto& diag = m["agent_diagnostics"];
  EXPECT_EQ(diag[0]["leader_yields"].get<int>(), 0);
  EXPECT_EQ(diag[1]["leader_elections"].get<int>(), 1);  // agent 2 hears no leader from 13 s
  for (std::size_t i = 2; i < s.agents; ++i) {
    EXPECT_EQ(diag[i]["leader_elections"].get<int>() + diag[i]["leader_yields"].get<int>(), 0)
        << "agent " << i + 1;
    EXPECT_LT(final_slot_error[i], s.slot_tolerance_m) << "agent " << i + 1;
  }
  const auto& mission = m["mission"];
  ASSERT_FALSE(mission["gap_exit_t_s"].is_null()) << mission.dump();
  ASSERT_FALSE(mission["destination_t_s"].is_null()) << mission.dump();
  EXPECT_LT(mission["destination_t_s"].get<double>(), 146.54 + 20.0);
}

}  // namespace
