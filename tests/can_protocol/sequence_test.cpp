// The receiver's rolling-counter check (sequence.hpp).
#include <gtest/gtest.h>

#include "can_protocol/sequence.hpp"

namespace swarm::can {
namespace {

Sequence step(SequenceCheck& c, std::uint8_t counter, std::uint8_t* lost_out = nullptr) {
  std::uint8_t lost = 0xAA;
  const Sequence s = c.check(counter, lost);
  if (lost_out != nullptr) *lost_out = lost;
  if (s != Sequence::Lost) {
    EXPECT_EQ(lost, 0) << "lost is cleared unless Lost";
  }
  return s;
}

TEST(SequenceCheck, FirstThenFresh) {
  SequenceCheck c;
  EXPECT_EQ(step(c, 5), Sequence::First);
  EXPECT_EQ(step(c, 6), Sequence::Fresh);
  EXPECT_EQ(step(c, 7), Sequence::Fresh);
}

TEST(SequenceCheck, AnyCounterIsFirst) {
  for (std::uint8_t v = 0; v < 16; ++v) {
    SequenceCheck c;
    EXPECT_EQ(step(c, v), Sequence::First);
    EXPECT_EQ(step(c, static_cast<std::uint8_t>((v + 1) & 0xF)), Sequence::Fresh);
  }
}

TEST(SequenceCheck, LostCountsMissingFrames) {
  SequenceCheck c;
  std::uint8_t lost = 0;
  step(c, 0);
  EXPECT_EQ(step(c, 2, &lost), Sequence::Lost);
  EXPECT_EQ(lost, 1);
  EXPECT_EQ(step(c, 5, &lost), Sequence::Lost);
  EXPECT_EQ(lost, 2);
  EXPECT_EQ(step(c, 6), Sequence::Fresh);
}

TEST(SequenceCheck, RepeatedIsRejectedAndKeepsState) {
  SequenceCheck c;
  step(c, 3);
  EXPECT_EQ(step(c, 3), Sequence::Repeated);
  EXPECT_EQ(step(c, 3), Sequence::Repeated);
  EXPECT_EQ(step(c, 4), Sequence::Fresh);  // still relative to 3
}

TEST(SequenceCheck, ResyncBeyondMaxDelta) {
  for (std::uint8_t delta = kMaxCounterDelta + 1; delta < 16; ++delta) {
    SequenceCheck c;
    step(c, 10);
    EXPECT_EQ(step(c, static_cast<std::uint8_t>((10 + delta) & 0xF)), Sequence::Resync)
        << int{delta};
    // Resync adopts the new counter.
    EXPECT_EQ(step(c, static_cast<std::uint8_t>((11 + delta) & 0xF)), Sequence::Fresh);
  }
  // One step backwards (an old frame) is a jump of 15.
  SequenceCheck c;
  step(c, 8);
  EXPECT_EQ(step(c, 7), Sequence::Resync);
}

TEST(SequenceCheck, WrapsFifteenToZero) {
  SequenceCheck c;
  std::uint8_t lost = 0;
  step(c, 14);
  EXPECT_EQ(step(c, 15), Sequence::Fresh);
  EXPECT_EQ(step(c, 0), Sequence::Fresh);
  EXPECT_EQ(step(c, 15), Sequence::Resync);
  EXPECT_EQ(step(c, 2, &lost), Sequence::Lost);  // 15 -> 2 across the wrap
  EXPECT_EQ(lost, 2);
}

TEST(SequenceCheck, FullCycleIsAllFresh) {
  SequenceCheck c;
  step(c, 0);
  for (int i = 1; i < 100; ++i)
    ASSERT_EQ(step(c, static_cast<std::uint8_t>(i & 0xF)), Sequence::Fresh);
}

TEST(SequenceCheck, LossOfExactlySixteenIsInvisible) {
  // Known limit: a 4-bit counter cannot tell 16 lost frames from none.
  SequenceCheck c;
  step(c, 4);
  EXPECT_EQ(step(c, static_cast<std::uint8_t>((4 + 1 + 16) & 0xF)), Sequence::Fresh);
}

TEST(SequenceCheck, UpperNibbleIgnored) {
  SequenceCheck c;
  step(c, 0x13);
  EXPECT_EQ(step(c, 0x04), Sequence::Fresh);
  EXPECT_EQ(step(c, 0xF4), Sequence::Repeated);
}

TEST(SequenceCheck, ResetStartsOver) {
  SequenceCheck c;
  step(c, 1);
  step(c, 2);
  c.reset();
  EXPECT_EQ(step(c, 2), Sequence::First);
  EXPECT_EQ(step(c, 3), Sequence::Fresh);
}

constexpr bool constexpr_usable() {
  SequenceCheck c;
  std::uint8_t lost = 0;
  return c.check(1, lost) == Sequence::First && c.check(2, lost) == Sequence::Fresh &&
         c.check(4, lost) == Sequence::Lost && lost == 1;
}
static_assert(constexpr_usable());

}  // namespace
}  // namespace swarm::can
