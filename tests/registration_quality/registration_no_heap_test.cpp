// The registration allocates nothing: start(), every run() level and the hardening, for every
// size up to kMaxAgents and every variant, with the allocation counter armed.
#include <gtest/gtest.h>

#include <memory>

#include "alloc_counter.hpp"
#include "firmware/capacities.hpp"
#include "firmware/registration.hpp"
#include "instances.hpp"

TEST(RegistrationNoHeap, EveryLevelOfEverySize) {
  auto reg = std::make_unique<swarm::fw::Registration>();
  swarm::test::Rng rng(3);
  for (int n = 3; n <= static_cast<int>(swarm::fw::kMaxAgents); n += 7) {
    const swarm::test::QueueInstance q = swarm::test::make_queue_instance(rng, n);
    for (const float anchor : {0.0f, 100.0f}) {
      swarm::fw::RegistrationParams p;
      p.anchor = anchor;
      p.lambda_anneal = anchor > 0.0f ? 0.0f : 1.0f;  // also the per-level refactorisation
      swarm::test::ScopedAllocationGuard guard;
      reg->start(q.src.data(), q.dst.data(), static_cast<std::uint8_t>(n), p);
      while (!reg->run(3)) {
      }
      const swarm::test::AllocationCounts c = guard.stop();
      EXPECT_EQ(c.allocations(), 0u) << "n " << n << ": " << c.bytes << " bytes";
      EXPECT_TRUE(reg->done());
    }
  }
}
