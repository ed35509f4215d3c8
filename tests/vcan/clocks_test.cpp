// The Linux backend's clocks: SyncClock takes only the master's SYNC frames, in lockstep
// order; LinuxMonotonicClock counts ticks of CLOCK_MONOTONIC. Neither needs CAN in the kernel.
#include "hal/linux/clocks.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "can_protocol/messages.hpp"

namespace swarm::hal::socketcan {
namespace {

can::Frame sync(std::uint32_t tick, std::uint8_t counter, std::uint8_t step_ms = 20,
                can::NodeId sender = can::kMasterNodeId) {
  can::Frame f;
  EXPECT_EQ(can::encode(can::Sync{tick, step_ms}, sender, counter, f), can::Status::Ok);
  return f;
}

TEST(SyncClock, FollowsTheMastersTicks) {
  SyncClock c(20);
  EXPECT_FALSE(c.started());
  EXPECT_EQ(c.tick_period_us(), 20000u);
  EXPECT_EQ(c.on_frame(sync(500, 3)), SyncVerdict::Accepted);  // the first may be any tick
  EXPECT_EQ(c.now(), 500u);
  EXPECT_EQ(c.on_frame(sync(501, 4)), SyncVerdict::Accepted);
  EXPECT_EQ(c.now(), 501u);
  EXPECT_EQ(c.count(SyncVerdict::Accepted), 2u);
}

TEST(SyncClock, RefusesEverythingElseAndCountsIt) {
  SyncClock c(20);
  ASSERT_EQ(c.on_frame(sync(10, 0)), SyncVerdict::Accepted);
  EXPECT_EQ(c.on_frame(sync(10, 0)), SyncVerdict::Repeated);
  EXPECT_EQ(c.on_frame(sync(12, 1)), SyncVerdict::Unexpected);  // a skipped tick
  EXPECT_EQ(c.on_frame(sync(9, 1)), SyncVerdict::Unexpected);   // backwards
  EXPECT_EQ(c.on_frame(sync(11, 1, 25)), SyncVerdict::WrongStep);
  EXPECT_EQ(c.on_frame(sync(11, 1, 20, 3)), SyncVerdict::WrongSender);
  can::Frame bad = sync(11, 1);
  bad.data[3] ^= 0x10;
  EXPECT_EQ(c.on_frame(bad), SyncVerdict::Malformed);
  can::Frame hb;
  ASSERT_EQ(can::encode(can::Heartbeat{}, 2, 0, hb), can::Status::Ok);
  EXPECT_EQ(c.on_frame(hb), SyncVerdict::NotSync);
  EXPECT_EQ(c.now(), 10u);  // none of them moved the clock
  EXPECT_EQ(c.on_frame(sync(11, 1)), SyncVerdict::Accepted);
  EXPECT_EQ(c.count(SyncVerdict::Unexpected), 2u);
  for (std::uint8_t v = 0; v < kSyncVerdictCount; ++v) {
    EXPECT_STRNE(to_string(static_cast<SyncVerdict>(v)), "?");
  }
}

TEST(LinuxMonotonicClock, CountsTicksOfItsPeriod) {
  LinuxMonotonicClock c(1000);  // 1 ms
  EXPECT_EQ(c.tick_period_us(), 1000u);
  const Tick a = c.now();
  std::this_thread::sleep_for(std::chrono::milliseconds(30));
  const Tick b = c.now();
  EXPECT_GE(b - a, 25u);
  EXPECT_LT(b - a, 3000u);
  EXPECT_GE(c.elapsed_us(), 30000u);
}

}  // namespace
}  // namespace swarm::hal::socketcan
