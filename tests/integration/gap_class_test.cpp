// Gaps too narrow for Safe_dist, and gaps in close succession (issue 9, sections 1 and 2), on
// the scenario files of that class: what the swarm must and must not do, asserted from the
// agents' true positions and the leader's decision every tick.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "run_helpers.hpp"

namespace {

using swarm::can::ReshapeCase;
using swarm::sim::Simulation;

struct Box {
  double x0, x1, y0, y1;
  bool holds(swarm::sim::Vec2 p) const { return p.x > x0 && p.x < x1 && p.y > y0 && p.y < y1; }
};

using swarm::test::fly_without_trace;

struct NarrowCase {
  const char* scenario;
  Box passage;          // the space between the obstacles that is too narrow
  bool never_gap_case;  // narrower than Safe_dist by more than the error from 22 m: never case 3
};

class NarrowGap : public testing::TestWithParam<NarrowCase> {};

}  // namespace

// Nobody flies into a gap narrower than Safe_dist, and the swarm does not queue for it: the
// leader's last word on it is case 2 before it comes near (within 10 m of the passage). Where
// the gap is narrower than Safe_dist by more than the width error from detection range (about
// 0.8 m at 22 m, docs/ALGORITHM.md), case 3 is never decided at all.
TEST_P(NarrowGap, IsNeverFlownThrough) {
  const NarrowCase& c = GetParam();
  const auto s = swarm::test::scenario(std::string("scenarios/") + c.scenario + ".toml");
  std::uint64_t inside_ticks = 0, gap_case_ticks = 0, gap_case_near_ticks = 0;
  std::string first_inside;
  fly_without_trace(s, std::string("narrow_") + c.scenario, [&](const Simulation& sim) {
    for (std::size_t i = 0; i < sim.agents(); ++i) {
      const swarm::sim::Vec2 p = sim.world().vehicle(i).position;
      if (c.passage.holds(p)) {
        if (inside_ticks++ == 0) {
          first_inside =
              "agent " + std::to_string(i + 1) + " at t = " + std::to_string(sim.time_s()) + " s";
        }
      }
    }
    const auto& leader = sim.controller(0);
    if (leader.status().phase != swarm::can::Phase::Formation &&
        leader.navigation().decision().reshape_case == ReshapeCase::Gap) {
      ++gap_case_ticks;
      const swarm::sim::Vec2 p = sim.world().vehicle(0).position;
      const Box near{c.passage.x0 - 10.0, c.passage.x1 + 10.0, c.passage.y0 - 10.0,
                     c.passage.y1 + 10.0};
      if (near.holds(p)) ++gap_case_near_ticks;
    }
    return true;
  });
  EXPECT_EQ(inside_ticks, 0u) << "in the narrow gap: " << first_inside;
  EXPECT_EQ(gap_case_near_ticks, 0u) << "case 3 (queue) near a gap narrower than Safe_dist";
  if (c.never_gap_case) {
    EXPECT_EQ(gap_case_ticks, 0u);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Scenarios, NarrowGap,
    testing::Values(NarrowCase{"narrow_gap", {106.0, 116.0, -2.0, 2.0}, true},
                    NarrowCase{"narrow_gap_5m", {106.0, 116.0, -7.5, -2.5}, true},
                    NarrowCase{"narrow_gap_left_8", {106.0, 116.0, 3.25, 8.75}, false},
                    NarrowCase{"narrow_slot_wall", {106.0, 108.0, -2.5, 2.5}, true},
                    NarrowCase{"narrow_beside_wide", {106.0, 108.0, -2.75, 2.75}, false},
                    NarrowCase{"pillar_behind_gap", {106.0, 112.0, -4.0, 4.0}, false},
                    NarrowCase{"funnel_gap", {106.0, 118.0, -5.0, 5.0}, false}),
    [](const testing::TestParamInfo<NarrowCase>& i) { return std::string(i.param.scenario); });

namespace {

// A wall the swarm must cross through its opening: the plane x = `x` (inside the wall) and
// the opening's extent in y there.
struct Crossing {
  double x, y0, y1;
};

struct PassCase {
  const char* scenario;
  std::vector<Crossing> walls;
};

class GapsInSuccession : public testing::TestWithParam<PassCase> {};

}  // namespace

// Every agent goes through every opening (crosses each wall inside its opening), while the
// leader's decision is case 3 (the queue), and the formation is back after the last one
// (Variant.SafeAndReformed checks the rest: both bounds, the destination).
TEST_P(GapsInSuccession, EveryAgentThroughEveryOpeningInTheQueue) {
  const PassCase& c = GetParam();
  const auto s = swarm::test::scenario(std::string("scenarios/") + c.scenario + ".toml");
  const std::size_t n = s.agents;
  std::vector<std::vector<double>> crossed_at(n, std::vector<double>(c.walls.size(), NAN));
  std::vector<double> last_x(n, -1e9);
  std::uint64_t crossings_outside_gap_case = 0;
  const nlohmann::json m =
      fly_without_trace(s, std::string("succession_") + c.scenario, [&](const Simulation& sim) {
        const bool gap_case =
            sim.controller(0).navigation().decision().reshape_case == ReshapeCase::Gap;
        for (std::size_t i = 0; i < n; ++i) {
          const swarm::sim::Vec2 p = sim.world().vehicle(i).position;
          for (std::size_t w = 0; w < c.walls.size(); ++w) {
            if (last_x[i] < c.walls[w].x && p.x >= c.walls[w].x && std::isnan(crossed_at[i][w])) {
              crossed_at[i][w] = p.y;
              if (!gap_case) ++crossings_outside_gap_case;
            }
          }
          last_x[i] = p.x;
        }
        return true;
      });
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t w = 0; w < c.walls.size(); ++w) {
      const double y = crossed_at[i][w];
      EXPECT_FALSE(std::isnan(y)) << "agent " << i + 1 << " never crossed wall " << w + 1;
      EXPECT_GT(y, c.walls[w].y0) << "agent " << i + 1 << " crossed wall " << w + 1 << " at y "
                                  << y;
      EXPECT_LT(y, c.walls[w].y1) << "agent " << i + 1 << " crossed wall " << w + 1 << " at y "
                                  << y;
    }
  }
  EXPECT_EQ(crossings_outside_gap_case, 0u) << "an opening crossed outside the queue";
  EXPECT_TRUE(m["mission"]["formation_regained"].get<bool>()) << m["mission"].dump();
}

std::vector<PassCase> pass_cases() {
  std::vector<PassCase> cases = {
      PassCase{"two_gaps", {{111.0, -9.0, -1.0}, {185.0, 1.0, 9.0}}},
      PassCase{"two_walls_left_right", {{101.0, 1.0, 9.0}, {136.0, -9.0, -1.0}}},
      PassCase{"two_walls_tight", {{101.0, -9.0, -1.0}, {121.0, 2.0, 10.0}}},
      PassCase{"two_blocks_loose", {{105.0, -4.0, 4.0}, {165.0, 2.0, 10.0}}},
      PassCase{"narrow_beside_wide", {{107.0, -22.0, -12.0}}}};
#ifndef SWARM_SANITIZE
  // 32 agents: about 250 s under the sanitizers (asan preset, Debug) for the same code paths
  // the smaller swarms take; the default build flies it.
  cases.push_back(PassCase{"two_walls_32", {{101.0, 1.0, 9.0}, {136.0, -9.0, -1.0}}});
#endif
  return cases;
}

INSTANTIATE_TEST_SUITE_P(Scenarios, GapsInSuccession, testing::ValuesIn(pass_cases()),
                         [](const testing::TestParamInfo<PassCase>& i) {
                           return std::string(i.param.scenario);
                         });

namespace {

// One scan's look along one wall does not refuse the passage (firmware/gap_passage.cpp,
// kNarrowLooksToRefuse): fault campaign scene 170 (tests/integration/data/faults_s00170.toml,
// 3 agents, an 8.1 m gap, the leader crashed at 25 s before it). Inside the gap, range noise
// split the left block's inner face into two obstacles for one scan, with a 1.35 m "gap"
// between them beside the successor; it matched the latched passage (its centre 3.2 m off the
// axis, within half the width), so the passage was "too narrow", remembered for the mission,
// and closed round the successor, which hovered in the gap from 63.6 s to the end (main at
// 0163831: no destination, V never regained). Now a narrow look refuses a passage only when
// 3 in a row show it; pillar_behind_gap (NarrowGap.*) still refuses its 3 m ways.
TEST(GapPassage, ALookAlongOneWallDoesNotNarrowThePassage) {
  const auto s = swarm::test::scenario("tests/integration/data/faults_s00170.toml");
  const auto m = fly_without_trace(s, "gap_s00170", {});
  const auto& mission = m["mission"];
  std::printf("s00170: gap exit %s s, V re-formed %s s, destination %s s\n",
              mission["gap_exit_t_s"].dump().c_str(), mission["reformation_t_s"].dump().c_str(),
              mission["destination_t_s"].dump().c_str());
  EXPECT_TRUE(m["safety"]["bounds_kept"].get<bool>());
  ASSERT_FALSE(mission["gap_exit_t_s"].is_null());
  ASSERT_FALSE(mission["destination_t_s"].is_null());
  ASSERT_FALSE(mission["reformation_t_s"].is_null());
  EXPECT_LT(mission["destination_t_s"].get<double>(), s.duration_s);
}

// A passage the leader has entered is not refused by a closer look narrower than Safe_dist,
// and no agent of the queue closes it round itself (GapPassage::track, mark_committed,
// mark_reported_passage). Range noise puts returns inside the true faces, and at the mouth,
// with both faces close and many beams on them, the narrowest look read 0.2 to 1.6 m below
// the true width. On main at e310276 each of these fault-campaign scenes (frame loss only, no
// crash) never got through: s00038 (6.7 m gap, noise 0.17 m) and s00122 (6.2 m, 0.05 m, met
// 5.5 deg off its axis) refused at the mouth at 5.88 and 5.98 m, and the leader hovered in
// the gap in case 2 to the end; s00255 (6.7 m, 0.23 m), with the leader's rule alone, left
// the first follower hovering at the mouth, its own look 5.45 to 5.98 m.
class CommittedPassage : public testing::TestWithParam<const char*> {};

TEST_P(CommittedPassage, NoisyLooksAtTheMouthDoNotStopTheQueue) {
  const std::string name = GetParam();
  const auto s = swarm::test::scenario("tests/integration/data/faults_" + name + ".toml");
  const auto m = fly_without_trace(s, "committed_" + name, {});
  const auto& mission = m["mission"];
  std::printf("%s: gap exit %s s, V re-formed %s s, destination %s s, min separation %s m\n",
              name.c_str(), mission["gap_exit_t_s"].dump().c_str(),
              mission["reformation_t_s"].dump().c_str(), mission["destination_t_s"].dump().c_str(),
              m["safety"]["min_separation_m"].dump().c_str());
  EXPECT_TRUE(m["safety"]["bounds_kept"].get<bool>());
  ASSERT_FALSE(mission["gap_exit_t_s"].is_null());
  ASSERT_FALSE(mission["destination_t_s"].is_null());
  EXPECT_LT(mission["destination_t_s"].get<double>(), s.duration_s);
  EXPECT_TRUE(mission["formation_regained"].get<bool>());
}

INSTANTIATE_TEST_SUITE_P(FaultCampaign, CommittedPassage,
                         testing::Values("s00038", "s00122", "s00255"),
                         [](const testing::TestParamInfo<const char*>& i) {
                           return std::string(i.param);
                         });

}  // namespace
