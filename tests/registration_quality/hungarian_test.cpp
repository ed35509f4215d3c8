// The oracle itself: known small cases, and against brute force over every permutation.
#include "hungarian.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "instances.hpp"

using swarm::test::assignment_cost;
using swarm::test::brute_force_assignment;
using swarm::test::hungarian;

namespace {

bool is_permutation(const std::vector<int>& p) {
  std::vector<int> s = p;
  std::sort(s.begin(), s.end());
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] != static_cast<int>(i)) return false;
  }
  return true;
}

}  // namespace

TEST(Hungarian, KnownSmallCases) {
  EXPECT_EQ(hungarian({}, 0), std::vector<int>{});
  EXPECT_EQ(hungarian({5.0}, 1), std::vector<int>{0});
  EXPECT_EQ(hungarian({1.0, 2.0, 2.0, 1.0}, 2), (std::vector<int>{0, 1}));
  EXPECT_EQ(hungarian({3.0, 1.0, 1.0, 3.0}, 2), (std::vector<int>{1, 0}));
  // Textbook 3x3: rows 0,1,2 -> columns 1,0,2, cost 1 + 2 + 2 = 5.
  const std::vector<double> c3 = {4, 1, 3, 2, 0, 5, 3, 2, 2};
  const std::vector<int> a3 = hungarian(c3, 3);
  EXPECT_EQ(a3, (std::vector<int>{1, 0, 2}));
  EXPECT_DOUBLE_EQ(assignment_cost(c3, 3, a3), 5.0);
  // 4x4 with a unique optimum of 1 + 2 + 3 + 4 = 10 on an anti-diagonal-ish pattern.
  const std::vector<double> c4 = {9, 9, 9, 1, 9, 9, 2, 9, 9, 3, 9, 9, 4, 9, 9, 9};
  EXPECT_EQ(hungarian(c4, 4), (std::vector<int>{3, 2, 1, 0}));
  // Negative and equal costs.
  const std::vector<double> neg = {-1, -1, -1, -1};
  EXPECT_TRUE(is_permutation(hungarian(neg, 2)));
  EXPECT_DOUBLE_EQ(assignment_cost(neg, 2, hungarian(neg, 2)), -2.0);
}

TEST(Hungarian, MatchesBruteForceUpToSeven) {
  swarm::test::Rng rng(12345);
  for (int n = 1; n <= 7; ++n) {
    for (int trial = 0; trial < 60; ++trial) {
      std::vector<double> c(static_cast<size_t>(n * n));
      // Integer costs give ties; continuous ones a unique optimum.
      for (double& x : c) x = trial % 2 ? static_cast<double>(rng.integer(0, 5)) : rng.uniform();
      const std::vector<int> h = hungarian(c, n);
      ASSERT_TRUE(is_permutation(h));
      const std::vector<int> b = brute_force_assignment(c, n);
      EXPECT_NEAR(assignment_cost(c, n, h), assignment_cost(c, n, b), 1e-12)
          << "n " << n << " trial " << trial;
    }
  }
}

TEST(Hungarian, QueueInstancesAgainstBruteForce) {
  swarm::test::Rng rng(777);
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 3 + trial % 5;  // 3..7
    const swarm::test::QueueInstance q = swarm::test::make_queue_instance(rng, n);
    const std::vector<double> c = swarm::test::squared_distance_costs(q);
    const std::vector<int> h = hungarian(c, n);
    EXPECT_NEAR(assignment_cost(c, n, h), assignment_cost(c, n, brute_force_assignment(c, n)),
                1e-9 * assignment_cost(c, n, h));
    EXPECT_DOUBLE_EQ(swarm::test::total_squared_travel(q, h), assignment_cost(c, n, h));
  }
}

TEST(QueueInstances, SeededAndShapedAsDescribed) {
  swarm::test::Rng a(5), b(5);
  const swarm::test::QueueInstance qa = swarm::test::make_queue_instance(a, 9);
  const swarm::test::QueueInstance qb = swarm::test::make_queue_instance(b, 9);
  EXPECT_EQ(qa.src, qb.src);
  EXPECT_EQ(qa.dst, qb.dst);
  // The leader is at slot 1; slots 2 and 3 are 10 m from it, legs symmetric.
  EXPECT_EQ(qa.src[0], qa.dst[0]);
  EXPECT_EQ(qa.src[1], qa.dst[1]);
  for (int slot = 2; slot <= 3; ++slot) {
    const double dx = qa.dst[2 * (slot - 1)] - qa.dst[0];
    const double dy = qa.dst[2 * (slot - 1) + 1] - qa.dst[1];
    EXPECT_NEAR(std::hypot(dx, dy), 10.0, 1e-3);
  }
  // Followers 5..10 m apart along the queue (with jitter up to 30 %): the nearest other agent
  // of each is within 13 m plus the lateral noise.
  for (int i = 0; i < 9; ++i) {
    double nearest = 1e9;
    for (int j = 0; j < 9; ++j) {
      if (j == i) continue;
      nearest =
          std::min(nearest, std::hypot(static_cast<double>(qa.src[2 * i] - qa.src[2 * j]),
                                       static_cast<double>(qa.src[2 * i + 1] - qa.src[2 * j + 1])));
    }
    EXPECT_LT(nearest, 15.0) << i;
    EXPECT_GT(nearest, 2.0) << i;
  }
}
