#pragma once
// Scenario text for the parser's tests: lines joined so that line numbers read off the list,
// and the check that an error names its file:line and every fragment.
#include <gtest/gtest.h>

#include <cstdint>
#include <initializer_list>
#include <string>

#include "sim_host/scenario.hpp"

namespace swarm::sim::test {

// Line k of the result is element k - 1.
inline std::string doc(std::initializer_list<const char*> lines) {
  std::string s;
  for (const char* l : lines) {
    s += l;
    s += '\n';
  }
  return s;
}

inline constexpr std::uint32_t kParserMaxAgents = 64;

inline Scenario parse(const std::string& text) {
  return parse_scenario(text, "t.toml", kParserMaxAgents);
}

// The error starts with "t.toml:LINE:" (or whatever prefix) and names every fragment.
inline void expect_error(const std::string& text, const std::string& prefix,
                         std::initializer_list<const char*> fragments) {
  try {
    parse(text);
    ADD_FAILURE() << "no error; expected " << prefix;
  } catch (const ScenarioError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(prefix, 0), 0u) << "message: " << msg << "\nexpected prefix: " << prefix;
    for (const char* f : fragments) {
      EXPECT_NE(msg.find(f), std::string::npos) << "message: " << msg << "\nmissing: " << f;
    }
  }
}

}  // namespace swarm::sim::test
