// The [security] table of a scenario (issue 12): key_file, relative to the scenario file, read
// at load; every way it can be wrong is a file:line:key error that never quotes the file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "sim_host/scenario.hpp"

namespace swarm::sim {
namespace {

namespace fs = std::filesystem;

const char* const kKeyHex = "2b7e151628aed2a6abf7158809cf4f3c";

class ScenarioKey : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        fs::temp_directory_path() /
        ("swarm_scenario_key_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
         "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "keys");
  }
  void TearDown() override { fs::remove_all(dir_); }

  void write(const std::string& name, const std::string& text) const {
    std::ofstream(dir_ / name, std::ios::binary) << text;
  }
  // The scenario path used for errors and for resolving key_file; line 8 is the key_file line.
  std::string path() const { return (dir_ / "s.toml").string(); }
  Scenario parse(const std::string& security_lines) const {
    const std::string text =
        "[scenario]\nname = \"k\"\n[swarm]\nagents = 3\n[mission]\nroute = [[100, 0]]\n" +
        security_lines;
    return parse_scenario(text, path(), 64);
  }
  void expect_error(const std::string& security_lines, const std::string& prefix,
                    const std::string& fragment) const {
    try {
      parse(security_lines);
      ADD_FAILURE() << "no error; expected " << prefix;
    } catch (const ScenarioError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.rfind(prefix, 0), 0u) << msg;
      EXPECT_NE(msg.find(fragment), std::string::npos) << msg << "\nmissing: " << fragment;
      EXPECT_EQ(msg.find("2b7e1516"), std::string::npos) << "quotes the key: " << msg;
      EXPECT_EQ(msg.find("09cf4f3c"), std::string::npos) << "quotes the key: " << msg;
    }
  }

  fs::path dir_;
};

TEST_F(ScenarioKey, NoSecurityTableNoKey) {
  const Scenario sc = parse("");
  EXPECT_FALSE(sc.has_swarm_key);
  EXPECT_TRUE(sc.key_file.empty());
}

TEST_F(ScenarioKey, KeyFileRelativeToTheScenarioEitherCaseWithOrWithoutNewline) {
  const std::array<std::uint8_t, 16> want = {0x2b, 0x7e, 0x15, 0x16, 0x28, 0xae, 0xd2, 0xa6,
                                             0xab, 0xf7, 0x15, 0x88, 0x09, 0xcf, 0x4f, 0x3c};
  for (const std::string& text : {std::string(kKeyHex) + "\n", std::string(kKeyHex),
                                  std::string("2B7E151628AED2A6ABF7158809CF4F3C\n")}) {
    write("keys/swarm.key", text);
    const Scenario sc = parse("[security]\nkey_file = \"keys/swarm.key\"\n");
    EXPECT_TRUE(sc.has_swarm_key);
    EXPECT_EQ(sc.swarm_key, want);
    EXPECT_EQ(sc.key_file, "keys/swarm.key");
  }
  write("keys/swarm.key", std::string(kKeyHex) + "\n");
  const Scenario abs =
      parse("[security]\nkey_file = \"" + (dir_ / "keys/swarm.key").string() + "\"\n");
  EXPECT_EQ(abs.swarm_key, want);
}

TEST_F(ScenarioKey, EveryBadKeyFileIsAnErrorAtItsLine) {
  const std::string at = path() + ":8: security.key_file: ";
  const std::string line = "[security]\nkey_file = \"keys/k.key\"\n";
  expect_error(line, at, "cannot open");
  write("keys/k.key", std::string(kKeyHex).substr(0, 31) + "\n");
  expect_error(line, at, "only 31 digits before the newline");
  write("keys/k.key", std::string(kKeyHex).substr(0, 30));
  expect_error(line, at, "only 30 characters");
  write("keys/k.key", "");
  expect_error(line, at, "the file is empty");
  write("keys/k.key", std::string(kKeyHex) + "\r\n");
  expect_error(line, at, "goes on after the 32 digits");
  write("keys/k.key", std::string(kKeyHex) + "\n" + kKeyHex + "\n");
  expect_error(line, at, "goes on after the 32 digits");
  write("keys/k.key", std::string(kKeyHex) + "0\n");
  expect_error(line, at, "goes on after the 32 digits");
  write("keys/k.key", "x" + std::string(kKeyHex).substr(1) + "\n");
  expect_error(line, at, "character 1 is not a hexadecimal digit");
  write("keys/k.key", std::string(32, '0') + "\n");
  expect_error(line, at, "all-zero key");
  expect_error("[security]\nkey_file = \"keys\"\n", at, "is a directory");
  expect_error("[security]\nkey_file = \"\"\n", at, "must not be empty");
  expect_error("[security]\nkey_file = 5\n", at, "must be a string");
  expect_error("[security]\nkeyfile = \"x\"\n",
               path() + ":8: security.keyfile: ", "did you mean 'key_file'");
}

}  // namespace
}  // namespace swarm::sim
