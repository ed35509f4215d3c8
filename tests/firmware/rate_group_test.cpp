#include "firmware/rate_group.hpp"

#include <gtest/gtest.h>

using namespace swarm::fw;

TEST(RateGroup, DecimatesWithPhase) {
  int due = 0, due_phase = 0;
  for (swarm::hal::Tick t = 0; t < 100; ++t) {
    due += rate_due(t, 5, 0) ? 1 : 0;
    due_phase += rate_due(t, 5, 3) ? 1 : 0;
  }
  EXPECT_EQ(due, 20);
  EXPECT_EQ(due_phase, 20);
  EXPECT_TRUE(rate_due(2, 5, 3));
  EXPECT_FALSE(rate_due(0, 5, 3));
  EXPECT_FALSE(rate_due(0, 0, 0));  // period 0: never
}

TEST(StepClock, CountsSkippedTicksAndRefusesRepeats) {
  StepClock c;
  EXPECT_EQ(c.advance(10), StepClock::Verdict::First);
  EXPECT_EQ(c.advance(11), StepClock::Verdict::OnTime);
  EXPECT_EQ(c.advance(11), StepClock::Verdict::Repeated);
  EXPECT_EQ(c.advance(14), StepClock::Verdict::Overrun);
  EXPECT_EQ(c.overruns(), 2u);
  EXPECT_EQ(c.last(), 14u);
}
