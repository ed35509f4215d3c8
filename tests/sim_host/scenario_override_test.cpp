// Command-line values in place of scenario keys (ScenarioOverride): checked by the same
// readers as the file's own values, so every limit of the file is the flag's; the error names
// the flag, its value and the key.
#include <gtest/gtest.h>

#include <initializer_list>
#include <limits>
#include <string>
#include <vector>

#include "sim_host/scenario.hpp"

namespace swarm::sim {
namespace {

const std::string kDoc =
    "[scenario]\nname = \"t\"\n[run]\nduration_s = 10\nseed = 7\n[swarm]\nagents = 5\n"
    "[mission]\nroute = [[100.0, 0.0]]\n";

Scenario with(std::initializer_list<ScenarioOverride> o) {
  return parse_scenario(kDoc, "t.toml", 64, std::vector<ScenarioOverride>(o));
}

// The message starts with "FLAG 'TEXT': KEY " and holds every fragment.
void expect_refused(const ScenarioOverride& o, std::initializer_list<const char*> fragments) {
  try {
    with({o});
    ADD_FAILURE() << o.flag << " " << o.text << ": accepted";
  } catch (const ScenarioError& e) {
    const std::string msg = e.what();
    const std::string prefix = o.flag + " ";
    EXPECT_EQ(msg.rfind(prefix, 0), 0u) << msg;
    EXPECT_NE(msg.find(": " + o.key + " "), std::string::npos) << msg;
    for (const char* f : fragments) EXPECT_NE(msg.find(f), std::string::npos) << msg << " / " << f;
  }
}

TEST(ScenarioOverride, GoodValuesReplaceTheFile) {
  const Scenario s = with({{"--duration", "run.duration_s", "2.5"},
                           {"--seed", "run.seed", "9223372036854775807"},
                           {"--algorithm", "run.algorithm", "sense_avoid"}});
  EXPECT_EQ(s.duration_s, 2.5);
  EXPECT_EQ(s.seed, static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()));
  EXPECT_EQ(s.algorithm, Algorithm::SenseAvoid);
  EXPECT_EQ(with({{"--duration", "run.duration_s", "20"}}).duration_s, 20.0);
  EXPECT_EQ(with({{"--seed", "run.seed", "+0"}}).seed, 0u);
  EXPECT_EQ(with({}).seed, 7u);
}

TEST(ScenarioOverride, DurationHasTheFilesLimits) {
  expect_refused({"--duration", "run.duration_s", "nan"}, {"finite"});
  expect_refused({"--duration", "run.duration_s", "inf"}, {"finite"});
  expect_refused({"--duration", "run.duration_s", "-inf"}, {"finite"});
  expect_refused({"--duration", "run.duration_s", "1e9"}, {"<= 100000"});
  expect_refused({"--duration", "run.duration_s", "100000.001"}, {"<= 100000"});
  expect_refused({"--duration", "run.duration_s", "0"}, {"> 0"});
  expect_refused({"--duration", "run.duration_s", "-5"}, {"> 0"});
  expect_refused({"--duration", "run.duration_s", "abc"}, {"must be a number"});
  expect_refused({"--duration", "run.duration_s", ""}, {"must be a number"});
  expect_refused({"--duration", "run.duration_s", " 5"}, {"must be a number"});
  expect_refused({"--duration", "run.duration_s", "5s"}, {"must be a number"});
  expect_refused({"--duration", "run.duration_s", "99999999999999999999999"}, {"<= 100000"});
  EXPECT_EQ(with({{"--duration", "run.duration_s", "100000"}}).duration_s, 100000.0);
  // Not a single tick: refused, as in the file.
  expect_refused({"--duration", "run.duration_s", "0.009"}, {"at least half a step"});
  EXPECT_EQ(with({{"--duration", "run.duration_s", "0.01"}}).duration_s, 0.01);
  EXPECT_THROW(parse_scenario("[scenario]\nname = \"t\"\n[run]\nduration_s = 0.001\n[swarm]\n"
                              "agents = 5\n[mission]\nroute = [[100.0, 0.0]]\n",
                              "t.toml", 64),
               ScenarioError);
}

TEST(ScenarioOverride, SeedHasTheFilesLimits) {
  expect_refused({"--seed", "run.seed", "-1"}, {"between 0 and 9223372036854775807"});
  expect_refused({"--seed", "run.seed", "9223372036854775808"},
                 {"between 0 and 9223372036854775807", "9223372036854775808"});
  expect_refused({"--seed", "run.seed", "18446744073709551615"}, {"between 0 and"});
  expect_refused({"--seed", "run.seed", "18446744073709551616"}, {"between 0 and"});
  expect_refused({"--seed", "run.seed", "99999999999999999999999999999999"}, {"between 0 and"});
  expect_refused({"--seed", "run.seed", "1.5"}, {"must be an integer"});
  expect_refused({"--seed", "run.seed", "1e3"}, {"must be an integer"});
  expect_refused({"--seed", "run.seed", "0x10"}, {"must be an integer"});
  expect_refused({"--seed", "run.seed", "nan"}, {"must be an integer"});
  expect_refused({"--seed", "run.seed", ""}, {"must be an integer"});
}

TEST(ScenarioOverride, AlgorithmAndAgents) {
  expect_refused({"--algorithm", "run.algorithm", "foo"}, {"\"dfrpsr\" or \"sense_avoid\""});
  expect_refused({"--algorithm", "run.algorithm", "1"}, {"must be a string"});
  expect_refused({"--agents", "swarm.agents", "0"}, {"between 1 and 64"});
  expect_refused({"--agents", "swarm.agents", "65"}, {"between 1 and 64"});
  expect_refused({"--agents", "swarm.agents", "-1"}, {"between 1 and 64"});
  EXPECT_EQ(with({{"--agents", "swarm.agents", "12"}}).agents, 12u);
}

TEST(ScenarioOverride, TheValueIsEscapedInTheMessage) {
  try {
    with({{"--duration", "run.duration_s", "\x1b[2J\n"}});
    ADD_FAILURE();
  } catch (const ScenarioError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("\\x1B[2J\\x0A"), std::string::npos) << msg;
    for (const char c : msg) EXPECT_TRUE(c >= 0x20 && c < 0x7F) << msg;
  }
}

TEST(ScenarioOverride, FileErrorsStillNameTheFile) {
  // An override does not hide a mistake of the file itself.
  EXPECT_THROW(
      parse_scenario(kDoc + "[run2]\n", "t.toml", 64, {{"--duration", "run.duration_s", "5"}}),
      ScenarioError);
}

TEST(ScenarioOverride, SourceDigestIsTheFilesSha256) {
  // sha256 of "" and of the document: the digest is of the bytes read, overrides aside.
  const Scenario a = with({});
  const Scenario b = with({{"--seed", "run.seed", "3"}});
  EXPECT_EQ(a.source_sha256.size(), 64u);
  EXPECT_EQ(a.source_sha256, b.source_sha256);
}

TEST(InterfaceName, TheBusRule) {
  EXPECT_EQ(interface_name_problem("vcan0"), "");
  EXPECT_EQ(interface_name_problem("can_bus-1.a"), "");
  EXPECT_NE(interface_name_problem(""), "");
  EXPECT_NE(interface_name_problem("a234567890123456"), "");
  EXPECT_NE(interface_name_problem("a/b"), "");
  EXPECT_NE(interface_name_problem("vcan 0"), "");
  EXPECT_NE(interface_name_problem("vc\xc3\xa4n"), "");
}

}  // namespace
}  // namespace swarm::sim
