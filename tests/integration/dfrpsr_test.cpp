// DFRPSR on the reference scenario and its variants: what the paper shows, asserted.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "run_helpers.hpp"

namespace {

using swarm::sim::Algorithm;
using swarm::sim::RecorderOptions;
using swarm::sim::Simulation;

nlohmann::json run(const swarm::sim::Scenario& s, const std::string& name,
                   const swarm::sim::TickObserver& observer = {}) {
  RecorderOptions out;
  out.out_dir = swarm::test::out_dir(name);
  out.trace = false;
  return swarm::sim::run_scenario(s, {}, out, observer);
}

// No collision, nobody left behind, formation regained, destination reached.
void expect_safe_and_reformed(const nlohmann::json& m, const swarm::sim::Scenario& s) {
  const auto& safety = m["safety"];
  EXPECT_GE(safety["min_separation_m"].get<double>(), s.separation_m) << safety.dump();
  EXPECT_GE(safety["min_clearance_m"].get<double>(), s.clearance_m) << safety.dump();
  const auto& mission = m["mission"];
  EXPECT_TRUE(mission["formation_regained"].get<bool>()) << mission.dump();
  EXPECT_FALSE(mission["gap_exit_t_s"].is_null()) << "some agent never got past the obstacles";
  EXPECT_FALSE(mission["destination_t_s"].is_null()) << "the leader did not reach the destination";
  for (const auto& a : m["agent_diagnostics"]) {
    EXPECT_TRUE(a["rx_rejected"].empty()) << a.dump();
    EXPECT_EQ(a["tx_refused"].get<std::uint64_t>(), 0u);
  }
  // With noisy sensors (issue 9, section 4) the formation, once regained, stays within the
  // tolerance to the end, the approach to the destination included: noise must not break it.
  if (s.position_noise_m > 0.0 || s.velocity_noise_mps > 0.0 || s.range_noise_m > 0.0) {
    EXPECT_TRUE(mission["formation_held_to_end"].get<bool>()) << mission.dump();
    EXPECT_LE(mission["max_slot_error_after_reformation_m"].get<double>(), s.slot_tolerance_m);
  }
}

// Every scenario shipped in scenarios/ that has obstacles (the straight V flights without
// any are VFlight's): both algorithms fly each, so the baseline the paper compares against is
// held to the same bounds, and a scenario added there is tested without being listed here.
// Scenarios with [[fault]] entries (scenarios/fault_*.toml) are evidence of what faults do to
// a firmware that does not handle them yet (issue 11), not variants: they are left out.
// Under the sanitizers (asan preset, Debug) only swarms of up to kSanitizedMaxAgents fly: the
// same code paths, while a 32-agent passage costs minutes of CI there (two_walls_32: about
// 250 s per algorithm); the default build flies every one.
#ifdef SWARM_SANITIZE
constexpr std::size_t kSanitizedMaxAgents = 12;
#endif

std::vector<std::string> shipped_scenarios() {
  std::vector<std::string> names;
  for (const auto& e :
       std::filesystem::directory_iterator(std::string(SWARM_SOURCE_DIR) + "/scenarios")) {
    if (e.path().extension() != ".toml") continue;
    const std::string name = e.path().stem().string();
    const auto s = swarm::test::scenario("scenarios/" + name + ".toml");
    if (s.obstacles.empty() || !s.faults.empty()) continue;
#ifdef SWARM_SANITIZE
    if (s.agents > kSanitizedMaxAgents) continue;
#endif
    names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  return names;
}

using VariantParam = std::tuple<std::string, Algorithm>;

class Variant : public testing::TestWithParam<VariantParam> {};

std::string variant_name(const testing::TestParamInfo<VariantParam>& info) {
  return std::get<0>(info.param) +
         (std::get<1>(info.param) == Algorithm::SenseAvoid ? "_sense_avoid" : "_dfrpsr");
}

}  // namespace

TEST_P(Variant, SafeAndReformed) {
  const auto& [name, algorithm] = GetParam();
  auto s = swarm::test::scenario("scenarios/" + name + ".toml");
  s.algorithm = algorithm;
  expect_safe_and_reformed(run(s, "variant_" + variant_name({GetParam(), 0})), s);
}

INSTANTIATE_TEST_SUITE_P(Scenarios, Variant,
                         testing::Combine(testing::ValuesIn(shipped_scenarios()),
                                          testing::Values(Algorithm::Dfrpsr,
                                                          Algorithm::SenseAvoid)),
                         variant_name);

// Guards the list above: it holds the scenarios of every class the variants are for (the
// reference and its variants, the crowded passages of issue 9 section 3, the noisy sensors of
// section 4), and nothing without obstacles.
TEST(Variant, EveryShippedScenarioWithObstaclesIsFlown) {
  const std::vector<std::string> names = shipped_scenarios();
  std::vector<const char*> expected = {"paper",
                                       "gap_left",
                                       "gap_right",
                                       "narrow_gap",
                                       "two_gaps",
                                       "crowd_n8_deep",
                                       "crowd_n12_wide",
                                       "noise_fix",
                                       "noise_fix_range",
                                       "noise_fix_velocity",
                                       "paper_obsang_pos",
                                       "paper_chained",
                                       "paper_obsang_pos_chained"};
#ifndef SWARM_SANITIZE
  for (const char* big : {"n15", "crowd_n16_gap_right", "crowd_n20_gap_left", "crowd_n32"}) {
    expected.push_back(big);
  }
#endif
  for (const char* e : expected) {
    EXPECT_NE(std::find(names.begin(), names.end(), e), names.end()) << e;
  }
  EXPECT_EQ(std::find(names.begin(), names.end(), "v_flight_5"), names.end());
  EXPECT_EQ(std::find(names.begin(), names.end(), "fault_leader_crash"), names.end());
}

TEST(Reference, DfrpsrRegainsTheFormationBeforeSenseAndAvoid) {
  auto s = swarm::test::scenario("scenarios/paper.toml");
  const nlohmann::json d = run(s, "ref_dfrpsr");
  s.algorithm = Algorithm::SenseAvoid;
  const nlohmann::json b = run(s, "ref_sense_avoid");
  ASSERT_TRUE(d["mission"]["formation_regained"].get<bool>());
  ASSERT_TRUE(b["mission"]["formation_regained"].get<bool>());
  EXPECT_LT(d["mission"]["reformation_t_s"].get<double>(),
            b["mission"]["reformation_t_s"].get<double>());
  // The queue goes through the gap in one line: the left leg merged into the right one
  // (ObsAng < 0), so agent 3 followed 2 and 5 followed 4 at some point.
  std::map<std::pair<int, int>, bool> pairs;
  for (const auto& p : d["mission"]["follow_distance"]) pairs[{p["agent"], p["followed"]}] = true;
  EXPECT_TRUE(pairs.count({3, 2}));
  EXPECT_TRUE(pairs.count({5, 4}));
}

// The paper's numbers point to the gap on the ObsAng > 0 side with four agents
// (scenarios/paper_obsang_pos.toml): the right leg merges into the left one, UAV 2 follows
// UAV 3, UAV 3 flies directly behind the leader, and UAV 2 remains the leader of UAV 4.
TEST(Reference, ObsAngPositiveMergesTheRightLegAndKeepsUav2AheadOfUav4) {
  const auto s = swarm::test::scenario("scenarios/paper_obsang_pos.toml");
  const nlohmann::json d = run(s, "ref_obsang_pos");
  expect_safe_and_reformed(d, s);
  std::map<std::pair<int, int>, bool> pairs;
  for (const auto& p : d["mission"]["follow_distance"]) pairs[{p["agent"], p["followed"]}] = true;
  EXPECT_TRUE(pairs.count({2, 3}));   // 2 behind 3 in the queue 1, 3, 2, 4
  EXPECT_TRUE(pairs.count({3, 1}));   // 3 directly behind the leader
  EXPECT_FALSE(pairs.count({3, 2}));  // the left leg did not merge into the right one
  EXPECT_TRUE(pairs.count({4, 2}));   // UAV 2 remained the leader for UAV 4
}

// The variants of the paper's run change only what their headers say: a chained file is its
// base with [swarm] slot_reference = "chained", nothing else (comments, name and description
// aside).
static std::string settings_of(const std::string& relative, bool* has_chained) {
  std::ifstream in(std::string(SWARM_SOURCE_DIR) + "/" + relative);
  EXPECT_TRUE(in) << relative;
  std::string line, out;
  *has_chained = false;
  while (std::getline(in, line)) {
    const std::string code = line.substr(0, line.find('#'));
    if (code.find_first_not_of(" \t") == std::string::npos) continue;
    if (code.rfind("name =", 0) == 0 || code.rfind("description =", 0) == 0) continue;
    if (code.rfind("slot_reference = \"chained\"", 0) == 0) {
      *has_chained = true;
      continue;
    }
    out += code + "\n";
  }
  return out;
}

TEST(Reference, ChainedVariantsDifferFromTheirBaseOnlyInTheSlotReference) {
  for (const auto& [base, chained] :
       {std::pair<const char*, const char*>{"scenarios/paper.toml", "scenarios/paper_chained.toml"},
        {"scenarios/paper_obsang_pos.toml", "scenarios/paper_obsang_pos_chained.toml"}}) {
    bool base_chained = true, variant_chained = false;
    const std::string b = settings_of(base, &base_chained);
    const std::string c = settings_of(chained, &variant_chained);
    EXPECT_FALSE(base_chained) << base;
    EXPECT_TRUE(variant_chained) << chained;
    EXPECT_EQ(b, c) << chained << " differs from " << base;
    EXPECT_EQ(swarm::test::scenario(chained).slot_reference, swarm::sim::SlotReference::Chained);
  }
}

// The chained V on the paper's 5-agent run: wherever an agent of the second rank (slots 4, 5)
// flies its V slot or its Turn-Back slot, its target is one spacing back along the leg from
// the agent in the slot ahead, and that agent is the leader it reports. With the leader
// reference the same point is missed by metres in Turn-Back: the choice is exercised.
TEST(Reference, ChainedVTargetsTheSlotBehindTheAgentAhead) {
  double worst_chained = 0.0, worst_leader = 0.0;
  std::size_t samples = 0;
  for (const char* file : {"scenarios/paper_chained.toml", "scenarios/paper.toml"}) {
    const auto s = swarm::test::scenario(file);
    const bool chained = s.slot_reference == swarm::sim::SlotReference::Chained;
    const swarm::fw::VShape v = swarm::sim::formation_shape(s);
    run(s, chained ? "ref_chained_target" : "ref_leader_target",
        [&](const Simulation& sim) -> bool {
          for (std::size_t i = 1; i < sim.agents(); ++i) {
            const auto& st = sim.controller(i).status();
            const auto& slots = sim.agent(i).slots();
            const std::uint8_t slot = slots.slot_of(static_cast<swarm::can::NodeId>(i + 1));
            if (slot < 4 || !st.target_valid || st.avoiding) continue;
            if (st.mode != swarm::can::Mode::Formation && st.mode != swarm::can::Mode::TurnBack) {
              continue;
            }
            const auto ahead = slots.agent_of(swarm::fw::immediate_leader_slot(slot));
            if (ahead < 1) {
              ADD_FAILURE() << "slot " << int(slot) << " has nobody ahead";
              return false;
            }
            const auto& a = sim.world().vehicle(ahead - 1u);
            const swarm::fw::Offset o = swarm::fw::offset_from_immediate_leader(slot, v);
            const double c = std::cos(a.heading_rad), sn = std::sin(a.heading_rad);
            const double ex = a.position.x + c * o.forward_m - sn * o.left_m - st.target.x;
            const double ey = a.position.y + sn * o.forward_m + c * o.left_m - st.target.y;
            const double err = std::hypot(ex, ey);
            if (chained) {
              EXPECT_EQ(st.leader, ahead) << "agent " << i + 1 << " tick " << sim.tick();
              worst_chained = std::max(worst_chained, err);
              ++samples;
            } else {
              worst_leader = std::max(worst_leader, err);
            }
          }
          return true;
        });
  }
  EXPECT_GT(samples, 1000u);
  // The neighbour's pose is a 10 Hz broadcast extrapolated to the tick (0.44 m at worst
  // measured on this run): within a metre; the leader reference misses it by 5.6 m.
  EXPECT_LT(worst_chained, 1.0);
  EXPECT_GT(worst_leader, 2.0);
}

// The reference geometry grown to the firmware's maximum swarm. It is laid out for 5 agents,
// so the swarm does not re-form within it (docs/MCU.md), but nobody may hit an obstacle or a
// neighbour, and the leader's Turn-Back registration at full size must finish. At 64 agents
// this found a crash (the avoidance returns buffer) and agents that the neighbour corrections
// after avoidance steered into a block (minimum clearance -5 m).
TEST(Reference, TheLargestSwarmHitsNothing) {
#ifdef SWARM_SANITIZE
  GTEST_SKIP() << "64 agents: minutes under the sanitizers; the default build flies it";
#endif
  auto s = swarm::test::scenario("scenarios/paper.toml");
  s.agents = static_cast<std::uint32_t>(swarm::fw::kMaxAgents);
  // A follower that has turned back stays turned back for the episode: sliding back over the
  // exit line (pushed by avoidance or a neighbour) must not send it back to chase its
  // temporary leader, which has left the queue itself.
  std::vector<swarm::can::Mode> last(s.agents, swarm::can::Mode::Standby);
  std::uint64_t fell_back = 0;
  const nlohmann::json m = run(s, "ref_max_agents", [&](const Simulation& sim) {
    for (std::size_t i = 1; i < sim.agents(); ++i) {
      const swarm::can::Mode now = sim.controller(i).status().mode;
      if (last[i] == swarm::can::Mode::TurnBack &&
          (now == swarm::can::Mode::Queue || now == swarm::can::Mode::Reshape)) {
        ++fell_back;
      }
      last[i] = now;
    }
    return true;
  });
  EXPECT_EQ(fell_back, 0u);
  const auto& safety = m["safety"];
  EXPECT_EQ(safety["clearance_violation_ticks"].get<std::uint64_t>(), 0u) << safety.dump();
  EXPECT_GE(safety["min_clearance_m"].get<double>(), s.clearance_m) << safety.dump();
  EXPECT_GE(safety["min_separation_m"].get<double>(), s.separation_m) << safety.dump();
  // Every agent's slot came out of the registration: the leader sent the set.
  EXPECT_GE(m["bus"]["frames_by_message"]["SlotAssignment"].get<std::uint64_t>(),
            static_cast<std::uint64_t>(s.agents));
  for (const auto& a : m["agent_diagnostics"]) {
    EXPECT_TRUE(a["rx_rejected"].empty()) << a.dump();
    EXPECT_EQ(a["tx_refused"].get<std::uint64_t>(), 0u);
    EXPECT_EQ(a["overruns"].get<std::uint64_t>(), 0u);
  }
}

TEST(Reference, FollowersReshapeOnTheLeadersMessageBeforeTheirOwnDetection) {
  const auto s = swarm::test::scenario("scenarios/paper.toml");
  std::map<std::size_t, std::uint64_t> reshape_tick, detect_tick;
  run(s, "ref_order", [&](const Simulation& sim) {
    for (std::size_t i = 1; i < sim.agents(); ++i) {
      const auto& c = sim.controller(i);
      if (!reshape_tick.count(i) && c.status().phase != swarm::can::Phase::Formation) {
        reshape_tick[i] = sim.tick();
      }
      if (!detect_tick.count(i) && c.detection().obs_flag) detect_tick[i] = sim.tick();
    }
    return true;
  });
  for (std::size_t i = 1; i < s.agents; ++i) {
    ASSERT_TRUE(reshape_tick.count(i)) << "agent " << i + 1 << " never reshaped";
    ASSERT_TRUE(detect_tick.count(i)) << "agent " << i + 1 << " never saw the obstacles";
    EXPECT_LT(reshape_tick[i], detect_tick[i]) << "agent " << i + 1;
  }
}

TEST(Reference, PsrLifeCycleEndsInFormationWithAConsistentSlotTable) {
  const auto s = swarm::test::scenario("scenarios/paper.toml");
  std::vector<swarm::can::Phase> leader_phases;
  bool consistent = true;
  run(s, "ref_psr", [&](const Simulation& sim) {
    const auto phase = sim.controller(0).status().phase;
    if (leader_phases.empty() || leader_phases.back() != phase) leader_phases.push_back(phase);
    // Whenever the followers hold an assignment, it is the leader's (no two in one slot).
    if (sim.tick() % 50 == 0) {
      for (std::size_t i = 1; i < sim.agents(); ++i) {
        for (std::uint8_t a = 1; a <= sim.agents(); ++a) {
          if (sim.controller(i).slots().slot_of(a) != sim.controller(0).slots().slot_of(a) &&
              sim.controller(i).status().phase == swarm::can::Phase::Formation) {
            consistent = false;
          }
        }
      }
    }
    return true;
  });
  using P = swarm::can::Phase;
  EXPECT_EQ(leader_phases, (std::vector<P>{P::Formation, P::Reshape, P::TurnBack, P::Formation}));
  EXPECT_TRUE(consistent);
}
