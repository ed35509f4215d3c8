#include "sim_host/scenario.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <initializer_list>
#include <string>

#include "scenario_text.hpp"
#include "sim_host/world.hpp"
#include "text_escape.hpp"

namespace swarm::sim {
namespace {

using test::doc;
using test::expect_error;
using test::parse;

constexpr std::uint32_t kMaxAgents = test::kParserMaxAgents;

// The three required keys, lines 1-6; tests append from line 7.
#define REQUIRED \
  "[scenario]", "name = \"t\"", "[swarm]", "agents = 3", "[mission]", "route = [[100, 0]]"

TEST(Scenario, FullFileParses) {
  const Scenario s = parse(doc({
      "[scenario]",
      "name = \"full\"",
      "description = \"every key\"",
      "[run]",
      "duration_s = 60",
      "step_ms = 10",
      "seed = 1234567890123",
      "algorithm = \"sense_avoid\"",
      "[swarm]",
      "agents = 7",
      "spacing_m = 12.5",
      "v_angle_deg = 40",
      "start = [5, -3.5]",
      "heading_deg = 45",
      "[vehicle]",
      "max_speed_mps = 5",
      "max_accel_mps2 = 3",
      "max_turn_rate_dps = 120",
      "[mission]",
      "cruise_speed_mps = 2.5",
      "route = [[100, 100], [200.5, 100]]",
      "[sensor]",
      "range_m = 50",
      "range_noise_m = 0.1",
      "[localization]",
      "position_noise_m = 0.2",
      "velocity_noise_mps = 0.05",
      "[bus]",
      "bitrate_bps = 500000",
      "interface = \"can1\"",
      "[dfrpsr]",
      "safe_dist_m = 7",
      "queue_spacing_m = 9",
      "slot_tolerance_m = 0.5",
      "[safety]",
      "separation_m = 2",
      "clearance_m = 0.5",
      "[[obstacle]]",
      "name = \"west\"",
      "vertices = [[150, 80], [160, 80], [160, 95], [150, 95]]",
      "[[obstacle]]",
      "name = \"east\"",
      "vertices = [[150, 105], [160, 105], [155, 120]]",
  }));
  EXPECT_EQ(s.path, "t.toml");
  EXPECT_EQ(s.name, "full");
  EXPECT_EQ(s.description, "every key");
  EXPECT_EQ(s.duration_s, 60.0);
  EXPECT_EQ(s.step_ms, 10u);
  EXPECT_EQ(s.seed, 1234567890123u);
  EXPECT_EQ(s.algorithm, Algorithm::SenseAvoid);
  EXPECT_EQ(s.agents, 7u);
  EXPECT_EQ(s.spacing_m, 12.5);
  EXPECT_EQ(s.v_angle_deg, 40.0);
  EXPECT_EQ(s.start, (Vec2{5.0, -3.5}));
  EXPECT_EQ(s.heading_deg, 45.0);
  EXPECT_EQ(s.max_speed_mps, 5.0);
  EXPECT_EQ(s.max_accel_mps2, 3.0);
  EXPECT_EQ(s.max_turn_rate_dps, 120.0);
  EXPECT_EQ(s.cruise_speed_mps, 2.5);
  ASSERT_EQ(s.route.size(), 2u);
  EXPECT_EQ(s.route[0], (Vec2{100.0, 100.0}));
  EXPECT_EQ(s.route[1], (Vec2{200.5, 100.0}));
  EXPECT_EQ(s.sensor_range_m, 50.0);
  EXPECT_EQ(s.range_noise_m, 0.1);
  EXPECT_EQ(s.position_noise_m, 0.2);
  EXPECT_EQ(s.velocity_noise_mps, 0.05);
  EXPECT_EQ(s.bitrate_bps, 500000u);
  EXPECT_EQ(s.interface, "can1");
  EXPECT_EQ(s.safe_dist_m, 7.0);
  EXPECT_EQ(s.queue_spacing_m, 9.0);
  EXPECT_EQ(s.slot_tolerance_m, 0.5);
  EXPECT_EQ(s.separation_m, 2.0);
  EXPECT_EQ(s.clearance_m, 0.5);
  ASSERT_EQ(s.obstacles.size(), 2u);
  EXPECT_EQ(s.obstacles[0].name, "west");
  ASSERT_EQ(s.obstacles[0].vertices.size(), 4u);
  EXPECT_EQ(s.obstacles[0].vertices[2], (Vec2{160.0, 95.0}));
  EXPECT_EQ(s.obstacles[1].name, "east");
  EXPECT_EQ(s.obstacles[1].vertices.size(), 3u);
}

TEST(Scenario, OmittedKeysTakeTheStructDefaults) {
  const Scenario s = parse(doc({REQUIRED}));
  Scenario d;
  EXPECT_EQ(s.name, "t");
  EXPECT_EQ(s.agents, 3u);
  ASSERT_EQ(s.route.size(), 1u);
  EXPECT_EQ(s.route[0], (Vec2{100.0, 0.0}));
  EXPECT_EQ(s.description, d.description);
  EXPECT_EQ(s.duration_s, d.duration_s);
  EXPECT_EQ(s.step_ms, d.step_ms);
  EXPECT_EQ(s.seed, d.seed);
  EXPECT_EQ(s.algorithm, d.algorithm);
  EXPECT_EQ(s.spacing_m, d.spacing_m);
  EXPECT_EQ(s.v_angle_deg, d.v_angle_deg);
  EXPECT_EQ(s.start, d.start);
  EXPECT_EQ(s.heading_deg, d.heading_deg);
  EXPECT_EQ(s.slot_reference, SlotReference::Leader);
  EXPECT_EQ(s.max_speed_mps, d.max_speed_mps);
  EXPECT_EQ(s.max_accel_mps2, d.max_accel_mps2);
  EXPECT_EQ(s.max_turn_rate_dps, d.max_turn_rate_dps);
  EXPECT_EQ(s.cruise_speed_mps, d.cruise_speed_mps);
  EXPECT_EQ(s.sensor_range_m, d.sensor_range_m);
  EXPECT_EQ(s.range_noise_m, d.range_noise_m);
  EXPECT_EQ(s.position_noise_m, d.position_noise_m);
  EXPECT_EQ(s.velocity_noise_mps, d.velocity_noise_mps);
  EXPECT_EQ(s.bitrate_bps, d.bitrate_bps);
  EXPECT_EQ(s.interface, d.interface);
  EXPECT_EQ(s.safe_dist_m, d.safe_dist_m);
  EXPECT_EQ(s.queue_spacing_m, d.queue_spacing_m);
  EXPECT_EQ(s.slot_tolerance_m, d.slot_tolerance_m);
  EXPECT_EQ(s.separation_m, d.separation_m);
  EXPECT_EQ(s.clearance_m, d.clearance_m);
  EXPECT_TRUE(s.obstacles.empty());
}

TEST(Scenario, IntegersAreAcceptedWhereFloatsAreExpected) {
  const Scenario s = parse(doc({REQUIRED, "[sensor]", "range_m = 30", "range_noise_m = 0"}));
  EXPECT_EQ(s.sensor_range_m, 30.0);
  EXPECT_EQ(s.range_noise_m, 0.0);
}

TEST(Scenario, AlgorithmNames) {
  EXPECT_STREQ(to_string(Algorithm::Dfrpsr), "dfrpsr");
  EXPECT_STREQ(to_string(Algorithm::SenseAvoid), "sense_avoid");
  EXPECT_EQ(parse(doc({REQUIRED, "[run]", "algorithm = \"dfrpsr\""})).algorithm, Algorithm::Dfrpsr);
}

// [swarm] slot_reference: the V slot's reference, leader (default) or chained, and it reaches
// the agents' V shape.
TEST(Scenario, SlotReference) {
  const char* swarm[] = {"[scenario]",         "name = \"t\"", "[mission]",
                         "route = [[100, 0]]", "[swarm]",      "agents = 5"};
  auto with = [&](const char* line) {
    return parse(doc({swarm[0], swarm[1], swarm[2], swarm[3], swarm[4], swarm[5], line}));
  };
  EXPECT_EQ(with("slot_reference = \"leader\"").slot_reference, SlotReference::Leader);
  const Scenario c = with("slot_reference = \"chained\"");
  EXPECT_EQ(c.slot_reference, SlotReference::Chained);
  EXPECT_EQ(formation_shape(c).reference, swarm::fw::SlotReference::Chained);
  EXPECT_EQ(formation_shape(with("")).reference, swarm::fw::SlotReference::Leader);
  expect_error(doc({swarm[0], swarm[1], swarm[2], swarm[3], swarm[4], swarm[5],
                    "slot_reference = \"chain\""}),
               "t.toml:7: swarm.slot_reference:", {"\"leader\" or \"chained\"", "(got \"chain\")"});
  expect_error(
      doc({swarm[0], swarm[1], swarm[2], swarm[3], swarm[4], swarm[5], "slot_reference = 1"}),
      "t.toml:7: swarm.slot_reference:", {"must be a string", "(got 1)"});
}

// --- missing required keys: the table's line -------------------------------------------------

TEST(ScenarioErrors, MissingRequiredKeyNamesTheTableLine) {
  expect_error(doc({"[scenario]", "name = \"t\"", "[mission]", "route = [[1, 0]]", "", "[swarm]",
                    "spacing_m = 10"}),
               "t.toml:6: swarm.agents:", {"required key is missing"});
  expect_error(doc({"[scenario]", "description = \"x\"", "[swarm]", "agents = 3", "[mission]",
                    "route = [[1, 0]]"}),
               "t.toml:1: scenario.name:", {"required key is missing"});
  expect_error(doc({"[scenario]", "name = \"t\"", "[swarm]", "agents = 3", "[mission]",
                    "cruise_speed_mps = 1"}),
               "t.toml:5: mission.route:", {"required key is missing"});
}

TEST(ScenarioErrors, MissingRequiredTable) {
  expect_error(doc({"[scenario]", "name = \"t\"", "[swarm]", "agents = 3"}),
               "t.toml: mission.route:", {"required key is missing", "no [mission] table"});
}

// --- unknown tables and keys ------------------------------------------------------------------

TEST(ScenarioErrors, UnknownKey) {
  expect_error(
      doc({"[scenario]", "name = \"t\"", "[swarm]", "agnets = 3", "[mission]", "route = [[1, 0]]"}),
      "t.toml:4: swarm.agnets:", {"unknown key", "did you mean 'agents'"});
  expect_error(doc({REQUIRED, "[run]", "duration_s = 10", "", "frobnicate = true"}),
               "t.toml:10: run.frobnicate:", {"unknown key"});
  expect_error(
      doc({REQUIRED, "[[obstacle]]", "vertices = [[0, 50], [1, 50], [1, 51]]", "colour = \"red\""}),
      "t.toml:9: obstacle[0].colour:", {"unknown key"});
}

TEST(ScenarioErrors, UnknownTable) {
  expect_error(doc({REQUIRED, "", "[vehical]", "max_speed_mps = 4"}),
               "t.toml:8: [vehical]:", {"unknown table", "did you mean 'vehicle'"});
  expect_error(doc({REQUIRED, "[run.extra]", "x = 1"}), "t.toml:7: run.extra:", {"unknown table"});
}

TEST(ScenarioErrors, KeyOutsideAnyTable) {
  expect_error(doc({"agents = 3", REQUIRED}), "t.toml:1: agents:", {"top level"});
}

TEST(ScenarioErrors, TableOfTheWrongShape) {
  expect_error(doc({REQUIRED, "[obstacle]", "vertices = [[0, 50], [1, 50], [1, 51]]"}),
               "t.toml:7: obstacle:", {"[[obstacle]]"});
  expect_error(doc({"run = 5", REQUIRED}), "t.toml:1: run:", {"must be a table", "(got 5)"});
}

// --- wrong types ------------------------------------------------------------------------------

TEST(ScenarioErrors, WrongType) {
  expect_error(doc({REQUIRED, "[vehicle]", "max_speed_mps = \"fast\""}),
               "t.toml:8: vehicle.max_speed_mps:", {"must be a number", "(got \"fast\")"});
  expect_error(doc({"[scenario]", "name = \"t\"", "[swarm]", "agents = 3.0", "[mission]",
                    "route = [[1, 0]]"}),
               "t.toml:4: swarm.agents:", {"must be an integer", "(got 3.0)"});
  expect_error(
      doc({"[scenario]", "name = 5", "[swarm]", "agents = 3", "[mission]", "route = [[1, 0]]"}),
      "t.toml:2: scenario.name:", {"must be a string", "(got 5)"});
  expect_error(doc({REQUIRED, "[run]", "algorithm = \"a_star\""}),
               "t.toml:8: run.algorithm:", {"\"dfrpsr\" or \"sense_avoid\"", "(got \"a_star\")"});
  expect_error(doc({REQUIRED, "[bus]", "bitrate_bps = true"}),
               "t.toml:8: bus.bitrate_bps:", {"must be an integer", "(got true)"});
}

TEST(ScenarioErrors, BadPoints) {
  expect_error(doc({"[scenario]", "name = \"t\"", "[swarm]", "agents = 3", "[mission]", "route = [",
                    "  [10, 0],", "  [20, nan],", "]"}),
               "t.toml:8: mission.route[1]:", {"finite", "(got nan)"});
  expect_error(doc({"[scenario]", "name = \"t\"", "[swarm]", "agents = 3", "[mission]",
                    "route = [[10, 0, 5]]"}),
               "t.toml:6: mission.route[0]:", {"[x, y]"});
  expect_error(
      doc({"[scenario]", "name = \"t\"", "[swarm]", "agents = 3", "[mission]", "route = []"}),
      "t.toml:6: mission.route:", {"at least one waypoint"});
  expect_error(doc({"[scenario]", "name = \"t\"", "[swarm]", "agents = 3", "start = [0, \"a\"]",
                    "[mission]", "route = [[1, 0]]"}),
               "t.toml:5: swarm.start:", {"numbers", "(got \"a\")"});
  expect_error(doc({"[scenario]", "name = \"t\"", "[swarm]", "agents = 3", "[mission]",
                    "route = [[1e6, 0]]"}),
               "t.toml:6: mission.route[0]:", {"within +-5000 m"});
}

// --- out of range -----------------------------------------------------------------------------

TEST(ScenarioErrors, OutOfRange) {
  expect_error(doc({"[scenario]", "name = \"t\"", "[swarm]", "agents = 65", "[mission]",
                    "route = [[1, 0]]"}),
               "t.toml:4: swarm.agents:", {"between 1 and 64", "(got 65)"});
  expect_error(
      doc({"[scenario]", "name = \"t\"", "[swarm]", "agents = 0", "[mission]", "route = [[1, 0]]"}),
      "t.toml:4: swarm.agents:", {"between 1 and 64", "(got 0)"});
  expect_error(doc({REQUIRED, "[run]", "step_ms = 256"}),
               "t.toml:8: run.step_ms:", {"between 1 and 255", "(got 256)"});
  expect_error(doc({REQUIRED, "[run]", "duration_s = 0"}),
               "t.toml:8: run.duration_s:", {"> 0 and <= 100000", "(got 0)"});
  expect_error(doc({REQUIRED, "[run]", "seed = -1"}), "t.toml:8: run.seed:", {"(got -1)"});
  expect_error(doc({REQUIRED, "[sensor]", "range_noise_m = -0.5"}),
               "t.toml:8: sensor.range_noise_m:", {">= 0", "(got -0.5)"});
  expect_error(doc({REQUIRED, "[vehicle]", "max_speed_mps = inf"}),
               "t.toml:8: vehicle.max_speed_mps:", {"finite", "(got inf)"});
  expect_error(doc({REQUIRED, "[bus]", "bitrate_bps = 5000"}),
               "t.toml:8: bus.bitrate_bps:", {"between 10000 and 1000000", "(got 5000)"});
  expect_error(doc({REQUIRED, "[bus]", "interface = \"a_very_long_name0\""}),
               "t.toml:8: bus.interface:", {"15 characters"});
  expect_error(doc({REQUIRED, "[bus]", "interface = \"\""}),
               "t.toml:8: bus.interface:", {"15 characters"});
  expect_error(doc({REQUIRED, "[bus]", "interface = \"can 0\""}),
               "t.toml:8: bus.interface:", {"letters, digits"});
  expect_error(doc({REQUIRED, "[swarm.x]"}), "t.toml:7: swarm.x:", {"unknown table"});
  expect_error(
      doc({"[scenario]", "name = \"\"", "[swarm]", "agents = 3", "[mission]", "route = [[1, 0]]"}),
      "t.toml:2: scenario.name:", {"must not be empty"});
}

TEST(ScenarioErrors, MaxAgentsComesFromTheCaller) {
  const std::string text = doc(
      {"[scenario]", "name = \"t\"", "[swarm]", "agents = 20", "[mission]", "route = [[1, 0]]"});
  EXPECT_EQ(parse_scenario(text, "t.toml", 32).agents, 20u);
  EXPECT_THROW(parse_scenario(text, "t.toml", 16), ScenarioError);
  // Never more than the 7-bit node IDs allow.
  const std::string many = doc({"[scenario]", "name = \"t\"", "[swarm]", "agents = 128",
                                "spacing_m = 10", "[mission]", "route = [[1, 0]]"});
  EXPECT_THROW(parse_scenario(many, "t.toml", 1000), ScenarioError);
}

TEST(ScenarioErrors, InconsistentValues) {
  // Cruise above the top speed: the cruise line when given...
  expect_error(doc({REQUIRED, "cruise_speed_mps = 5"}),
               "t.toml:7: mission.cruise_speed_mps:", {"vehicle.max_speed_mps"});
  // ... else the top speed's line.
  expect_error(doc({REQUIRED, "[vehicle]", "max_speed_mps = 1.5"}),
               "t.toml:8: vehicle.max_speed_mps:", {"mission.cruise_speed_mps"});
  // A V that starts closer than the separation bound.
  expect_error(doc({"[scenario]", "name = \"t\"", "[swarm]", "agents = 3", "spacing_m = 2",
                    "[mission]", "route = [[1, 0]]"}),
               "t.toml:5: swarm.spacing_m:", {"safety.separation_m"});
  // A queue tighter than the separation bound.
  expect_error(doc({REQUIRED, "[dfrpsr]", "queue_spacing_m = 2"}),
               "t.toml:8: dfrpsr.queue_spacing_m:", {"safety.separation_m"});
}

// --- obstacles --------------------------------------------------------------------------------

TEST(ScenarioErrors, BadObstacles) {
  expect_error(doc({REQUIRED, "[[obstacle]]", "name = \"thin\"", "vertices = [[0, 50], [1, 50]]"}),
               "t.toml:9: obstacle[0].vertices:", {"at least 3 vertices", "(got 2)"});
  expect_error(
      doc({REQUIRED, "[[obstacle]]", "name = \"a\"", "vertices = [[0, 50], [1, 50], [1, 51]]",
           "[[obstacle]]", "vertices = [[0, 60], [1, 61], [2, 62]]"}),
      "t.toml:11: obstacle[1].vertices:", {"no area"});
  expect_error(doc({REQUIRED, "[[obstacle]]",
                    "vertices = [[0, 50], [10, 50], [0, 60], [4, 60]]"}),  // a bow tie
               "t.toml:8: obstacle[0].vertices:", {"cross"});
  expect_error(doc({REQUIRED, "[[obstacle]]", "vertices = [[0, 50], [10, 50], [10, 60], [0, 50]]"}),
               "t.toml:8: obstacle[0].vertices:", {"coincide", "do not repeat the first"});
  expect_error(doc({REQUIRED, "[[obstacle]]", "name = \"x\""}),
               "t.toml:7: obstacle[0].vertices:", {"required key is missing"});
  expect_error(doc({REQUIRED, "[[obstacle]]", "vertices = [[0, 50], [1, 50], \"p\"]"}),
               "t.toml:8: obstacle[0].vertices[2]:", {"[x, y]"});
  expect_error(
      doc({REQUIRED, "[[obstacle]]", "name = \"w\"", "vertices = [[0, 50], [1, 50], [1, 51]]",
           "[[obstacle]]", "name = \"w\"", "vertices = [[0, 60], [1, 60], [1, 61]]"}),
      "t.toml:11: obstacle[1].name:", {"already the name of obstacle[0]"});
  // Multi-line vertex list: the offending vertex's own line.
  expect_error(doc({REQUIRED, "[[obstacle]]", "vertices = [", "  [0, 50],", "  [1, 50],",
                    "  [1, 51],", "  [1, \"x\"],", "]"}),
               "t.toml:12: obstacle[0].vertices[3]:", {"numbers"});
}

TEST(ScenarioErrors, AgentStartingInOrNearAnObstacle) {
  expect_error(
      doc({REQUIRED, "", "[[obstacle]]", "vertices = [[-5, -5], [5, -5], [5, 5], [-5, 5]]"}),
      "t.toml:8: obstacle[0]:", {"agent 1 starts inside it"});
  expect_error(doc({REQUIRED, "[[obstacle]]", "vertices = [[0.5, -5], [5, -5], [5, 5], [0.5, 5]]"}),
               "t.toml:7: obstacle[0]:", {"agent 1 starts 0.5 m", "safety.clearance_m"});
}

// --- TOML syntax ------------------------------------------------------------------------------

TEST(ScenarioErrors, TomlSyntaxError) {
  // "path:line:column: message"
  const auto check = [](const std::string& text, const std::string& line_prefix) {
    try {
      parse(text);
      ADD_FAILURE() << "no error";
    } catch (const ScenarioError& e) {
      const std::string msg = e.what();
      ASSERT_EQ(msg.rfind(line_prefix, 0), 0u) << msg;
      std::size_t k = line_prefix.size();
      const std::size_t digits = k;
      while (k < msg.size() && msg[k] >= '0' && msg[k] <= '9') ++k;
      EXPECT_GT(k, digits) << "no column: " << msg;
      EXPECT_EQ(msg.compare(k, 2, ": "), 0) << msg;
      EXPECT_GT(msg.size(), k + 2) << "no message: " << msg;
    }
  };
  check(doc({"[scenario]", "name = \"t\"", "[swarm]", "agents = = 3"}), "t.toml:4:");
  check(doc({REQUIRED, "[swarm]", "agents = 4"}), "t.toml:7:");  // table defined twice
  check(doc({"[scenario]", "name = \"unterminated", "[swarm]"}), "t.toml:2:");
}

TEST(ScenarioErrors, TomlSyntaxErrorQuotesTheFileEscaped) {
  // toml++ quotes the character it stopped at: a byte of another encoding must reach the
  // terminal as \xNN (found by fuzz.scenario_files), a control character as toml++ escapes it.
  for (const char* bad : {"x = 9.\xD0\x9F", "x = 9.\x1B[2J", "x = \x7F"}) {
    try {
      parse(doc({REQUIRED, "[run]", bad}));
      ADD_FAILURE() << "no error";
    } catch (const ScenarioError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.rfind("t.toml:8:", 0), 0u) << msg;
      for (const char c : msg) EXPECT_TRUE(c >= 0x20 && c < 0x7F) << text::escaped(msg, 400);
    }
  }
}

// --- files ------------------------------------------------------------------------------------

TEST(ScenarioFiles, MissingFile) {
  try {
    load_scenario("/nonexistent/dir/x.toml", kMaxAgents);
    ADD_FAILURE() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("/nonexistent/dir/x.toml: cannot open", 0), 0u)
        << e.what();
  }
}

TEST(ScenarioFiles, ErrorsNameTheFile) {
  const std::string path = testing::TempDir() + "scenario_test_bad.toml";
  std::FILE* f = std::fopen(path.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fputs("[scenario]\nname = \"t\"\n[swarm]\nagents = 3\nspacing = 10\n", f);
  std::fclose(f);
  try {
    load_scenario(path, kMaxAgents);
    ADD_FAILURE() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ":5: swarm.spacing:", 0), 0u) << e.what();
  }
  std::remove(path.c_str());
}

#ifdef SWARM_SCENARIO_DIR
TEST(ScenarioFiles, ShippedExamplesLoad) {
  const Scenario five = load_scenario(SWARM_SCENARIO_DIR "/v_flight_5.toml", kMaxAgents);
  EXPECT_EQ(five.agents, 5u);
  EXPECT_EQ(five.spacing_m, 10.0);
  EXPECT_EQ(five.v_angle_deg, 35.0);
  EXPECT_EQ(five.cruise_speed_mps, 2.0);
  EXPECT_EQ(five.bitrate_bps, 1000000u);
  EXPECT_EQ(five.seed, 1u);
  EXPECT_TRUE(five.obstacles.empty());
  ASSERT_FALSE(five.route.empty());
  // The route outlasts the run: the leader never reaches its last waypoint.
  EXPECT_GT(five.route.back().x - five.start.x, five.cruise_speed_mps * five.duration_s);
  const Scenario sixteen = load_scenario(SWARM_SCENARIO_DIR "/v_flight_16.toml", kMaxAgents);
  EXPECT_EQ(sixteen.agents, 16u);
  EXPECT_GT(sixteen.route.back().x - sixteen.start.x,
            sixteen.cruise_speed_mps * sixteen.duration_s);
}
#endif

}  // namespace
}  // namespace swarm::sim
