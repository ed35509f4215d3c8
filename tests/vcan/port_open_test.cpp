// LinuxCanPort's failures are clear and name the interface, on any kernel.
#include <gtest/gtest.h>

#include <string>

#include "hal/linux/linux_can_port.hpp"

namespace swarm::hal::socketcan {
namespace {

TEST(LinuxCanPortOpen, MissingInterfaceSaysHowToMakeIt) {
  LinuxCanPort p;
  std::string error;
  EXPECT_FALSE(p.open("nosuchcan7", {}, error));
  EXPECT_FALSE(p.is_open());
  EXPECT_NE(error.find("nosuchcan7: no such interface"), std::string::npos) << error;
  EXPECT_NE(error.find("ip link add dev nosuchcan7 type vcan"), std::string::npos) << error;
}

TEST(LinuxCanPortOpen, BadNamesAreRefused) {
  LinuxCanPort p;
  std::string error;
  EXPECT_FALSE(p.open("", {}, error));
  EXPECT_NE(error.find("not a valid interface name"), std::string::npos) << error;
  EXPECT_FALSE(p.open("a-name-far-too-long-for-linux", {}, error));
  EXPECT_NE(error.find("not a valid interface name"), std::string::npos) << error;
}

TEST(LinuxCanPortOpen, AClosedPortNeitherSendsNorReceives) {
  LinuxCanPort p;
  can::Frame f;
  EXPECT_FALSE(p.send(f));
  EXPECT_EQ(p.counters().tx_dropped, 1u);
  EXPECT_FALSE(p.receive_classic(f));
  EXPECT_FALSE(p.wait_readable(0));
}

TEST(FdLength, RoundsUpToValidLengths) {
  EXPECT_EQ(fd_round_len(0), 0);
  EXPECT_EQ(fd_round_len(8), 8);
  EXPECT_EQ(fd_round_len(9), 12);
  EXPECT_EQ(fd_round_len(33), 48);
  EXPECT_EQ(fd_round_len(64), 64);
}

}  // namespace
}  // namespace swarm::hal::socketcan
