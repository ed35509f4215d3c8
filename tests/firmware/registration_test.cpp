#include "firmware/registration.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <numeric>
#include <vector>

#include "firmware/agent_config.hpp"
#include "firmware/fmath.hpp"
#include "firmware/formation.hpp"

using namespace swarm::fw;

namespace {

using Xy = std::vector<float>;  // x0, y0, x1, y1, ...

// The V slots 1..n around a leader at (lx, ly) with heading h (firmware/formation.hpp).
Xy v_slots(int n, float lx = 0.0f, float ly = 0.0f, float h = 0.0f, VShape v = {}) {
  Xy out;
  const float c = fm::cos(h), s = fm::sin(h);  // fm: the same inputs on every platform
  for (int slot = 1; slot <= n; ++slot) {
    const Offset o = slot_offset(static_cast<std::uint8_t>(slot), v);
    out.push_back(lx + c * o.forward_m - s * o.left_m);
    out.push_back(ly + s * o.forward_m + c * o.left_m);
  }
  return out;
}

// A straight queue behind the leader at the origin heading +x, spacing 8 m, deterministic
// small lateral offsets (or none).
Xy queue(int n, float lateral = 0.3f) {
  Xy out;
  for (int i = 0; i < n; ++i) {
    out.push_back(-8.0f * static_cast<float>(i));
    out.push_back(i == 0 ? 0.0f : lateral * static_cast<float>((i * 7) % 5 - 2));
  }
  return out;
}

// Points in order `perm`: out[i] = in[perm[i]].
Xy permuted(const Xy& in, const std::vector<int>& perm) {
  Xy out(in.size());
  for (std::size_t i = 0; i < perm.size(); ++i) {
    out[2 * i] = in[2 * static_cast<std::size_t>(perm[i])];
    out[2 * i + 1] = in[2 * static_cast<std::size_t>(perm[i]) + 1];
  }
  return out;
}

std::vector<int> scramble(int n, std::uint32_t seed, bool keep_first) {
  std::vector<int> p(static_cast<std::size_t>(n));
  std::iota(p.begin(), p.end(), 0);
  std::uint32_t s = seed;
  for (int i = n - 1; i > (keep_first ? 1 : 0); --i) {
    s = s * 1664525u + 1013904223u;
    const int lo = keep_first ? 1 : 0;
    const int j = lo + static_cast<int>((s >> 8) % static_cast<std::uint32_t>(i - lo + 1));
    std::swap(p[static_cast<std::size_t>(i)], p[static_cast<std::size_t>(j)]);
  }
  return p;
}

// The sizes of `list` that fit the build's kMaxAgents.
std::vector<int> fitting(std::initializer_list<int> list) {
  std::vector<int> out;
  for (int n : list) {
    if (n <= static_cast<int>(kMaxAgents)) out.push_back(n);
  }
  return out;
}

bool is_permutation(const RegistrationResult& r) {
  std::vector<bool> seen(r.n, false);
  for (int i = 0; i < r.n; ++i) {
    const int s = r.slot_of[static_cast<std::size_t>(i)];
    if (s >= r.n || seen[static_cast<std::size_t>(s)]) return false;
    seen[static_cast<std::size_t>(s)] = true;
  }
  return true;
}

// The object is ~36 KB at kMaxAgents = 64: kept off the test's stack like in the firmware.
std::unique_ptr<Registration> make() {
  return std::make_unique<Registration>();
}

RegistrationResult solve(const Xy& src, const Xy& dst, const RegistrationParams& p = {}) {
  auto reg = make();
  return reg->solve(src.data(), dst.data(), static_cast<std::uint8_t>(src.size() / 2), p);
}

RegistrationParams unpinned() {
  RegistrationParams p;
  p.pin_first = false;
  return p;
}

RegistrationParams anchored() {
  RegistrationParams p;
  p.anchor = 100.0f;
  return p;
}

void expect_identity(const RegistrationResult& r) {
  for (int i = 0; i < r.n; ++i) EXPECT_EQ(r.slot_of[static_cast<std::size_t>(i)], i) << i;
}

}  // namespace

TEST(Registration, PointsOnTheirTargetsKeepTheirSlots) {
  for (int n : fitting({2, 3, 5, 12, 33, static_cast<int>(kMaxAgents)})) {
    const Xy v = v_slots(n, 120.0f, -40.0f, 0.7f);
    for (const RegistrationParams& p : {RegistrationParams{}, unpinned(), anchored()}) {
      const RegistrationResult r = solve(v, v, p);
      ASSERT_EQ(r.n, n);
      expect_identity(r);
      EXPECT_TRUE(r.converged) << n;
    }
  }
}

TEST(Registration, APermutedCopyIsRecovered) {
  for (int n : fitting({4, 7, 16, 31, static_cast<int>(kMaxAgents)})) {
    const Xy v = v_slots(n, -300.0f, 80.0f, -2.0f);
    for (bool pin : {true, false}) {
      const std::vector<int> perm = scramble(n, static_cast<std::uint32_t>(n), pin);
      RegistrationParams p;
      p.pin_first = pin;
      const RegistrationResult r = solve(permuted(v, perm), v, p);
      ASSERT_TRUE(is_permutation(r));
      for (int i = 0; i < n; ++i) {
        EXPECT_EQ(r.slot_of[static_cast<std::size_t>(i)], perm[static_cast<std::size_t>(i)])
            << "n " << n << " pin " << pin << " point " << i;
      }
    }
  }
}

TEST(Registration, ShiftedAndRotatedTargetsStillMatchTheShape) {
  // The agents hold a scrambled V; the target V is the same shape moved by a few metres and
  // turned a little: the registration recovers the correspondence (for a pure translation it
  // is also the travel-optimal assignment).
  const int n = std::min(15, static_cast<int>(kMaxAgents));
  const Xy v = v_slots(n);
  const std::vector<int> perm = scramble(n, 99u, false);
  const Xy x = permuted(v, perm);
  for (const float dx : {-6.0f, 0.0f, 7.0f}) {
    for (const float rot : {-0.15f, 0.0f, 0.2f}) {
      const Xy moved = v_slots(n, dx, 0.5f * dx, rot);
      for (const RegistrationParams& p : {unpinned(), anchored()}) {
        RegistrationParams q = p;
        q.pin_first = false;
        const RegistrationResult r = solve(x, moved, q);
        ASSERT_TRUE(is_permutation(r));
        for (int i = 0; i < n; ++i) {
          EXPECT_EQ(r.slot_of[static_cast<std::size_t>(i)], perm[static_cast<std::size_t>(i)])
              << "dx " << dx << " rot " << rot << " anchor " << q.anchor << " point " << i;
        }
      }
    }
  }
}

TEST(Registration, ExactlyCollinearQueueAndCollinearTargets) {
  // Agents on one line (the queue), and in a second case targets on one line too: the TPS
  // system has a rank-deficient affine part; the ridge keeps it solvable.
  for (int n : fitting({3, 9, 40})) {
    const Xy x = queue(n, 0.0f);
    const RegistrationResult r = solve(x, v_slots(n));
    EXPECT_TRUE(is_permutation(r)) << n;
    EXPECT_EQ(r.slot_of[0], 0);
    // Targets on a line ahead of the queue, in scrambled order: the only sensible answer is the
    // order-preserving one (front agent to the front target).
    Xy line;
    for (int j = 0; j < n; ++j) {
      line.push_back(100.0f - 8.0f * static_cast<float>(j));
      line.push_back(20.0f);
    }
    const std::vector<int> perm = scramble(n, 5u, false);
    const Xy dst = permuted(line, perm);  // target j is at line position perm[j]
    for (const RegistrationParams& p : {unpinned(), anchored()}) {
      RegistrationParams q = p;
      q.pin_first = false;
      const RegistrationResult s = solve(x, dst, q);
      ASSERT_TRUE(is_permutation(s));
      for (int i = 0; i < n; ++i) {
        const int slot = s.slot_of[static_cast<std::size_t>(i)];
        EXPECT_EQ(perm[static_cast<std::size_t>(slot)], i) << "n " << n << " point " << i;
      }
    }
  }
}

TEST(Registration, SmallAndLargestSizes) {
  auto reg = make();
  const Xy v = v_slots(static_cast<int>(kMaxAgents));
  // n = 0 and 1: nothing to register.
  EXPECT_TRUE(reg->solve(v.data(), v.data(), 0, {}).converged);
  EXPECT_EQ(reg->result().n, 0);
  EXPECT_TRUE(reg->done());
  const RegistrationResult& one = reg->solve(v.data(), v.data(), 1, unpinned());
  EXPECT_EQ(one.n, 1);
  EXPECT_EQ(one.slot_of[0], 0);
  // n = 2: two points swap when that is shorter (unpinned), stay when pinned.
  const Xy two_src = {10.0f, 0.0f, 0.0f, 0.0f};
  const Xy two_dst = {0.0f, 0.5f, 10.0f, -0.5f};
  RegistrationResult r2 = solve(two_src, two_dst, unpinned());
  EXPECT_EQ(r2.slot_of[0], 1);
  EXPECT_EQ(r2.slot_of[1], 0);
  r2 = solve(two_src, two_dst);
  EXPECT_EQ(r2.slot_of[0], 0);
  EXPECT_EQ(r2.slot_of[1], 1);
  // n = 3: the two followers of a short queue go to the two legs, nearer agent to ... either
  // way a permutation with the leader pinned.
  const RegistrationResult r3 = solve(queue(3), v_slots(3));
  EXPECT_TRUE(is_permutation(r3));
  EXPECT_EQ(r3.slot_of[0], 0);
  // kMaxAgents, and more than kMaxAgents (clamped).
  const Xy q = queue(static_cast<int>(kMaxAgents));
  const RegistrationResult& big =
      reg->solve(q.data(), v.data(), static_cast<std::uint8_t>(kMaxAgents), {});
  EXPECT_EQ(big.n, kMaxAgents);
  EXPECT_TRUE(is_permutation(big));
  EXPECT_GT(big.temperatures, 50);
  EXPECT_EQ(big.temperatures, reg->levels());
  const RegistrationResult& clamped = reg->solve(q.data(), v.data(), 200, {});
  EXPECT_EQ(clamped.n, kMaxAgents);
  EXPECT_TRUE(is_permutation(clamped));
}

TEST(Registration, BudgetedRunMatchesRunToCompletion) {
  const int n = std::min(20, static_cast<int>(kMaxAgents));
  const std::uint32_t k = static_cast<std::uint32_t>(n);  // nothing pinned in anchored()
  const Xy x = queue(n), v = v_slots(n, 3.0f, 1.0f, 0.1f);
  RegistrationParams annealed_bending;  // refactors the TPS system every level
  annealed_bending.lambda_anneal = 1.0f;
  for (const RegistrationParams& p : {RegistrationParams{}, anchored(), annealed_bending}) {
    auto whole = make();
    const RegistrationResult a = whole->solve(x.data(), v.data(), static_cast<std::uint8_t>(n), p);
    const std::uint32_t total = whole->work();
    EXPECT_GT(total, 0u);
    for (std::uint32_t budget : {1u, 97u, 2500u, 40000u}) {
      auto steps = make();
      steps->start(x.data(), v.data(), static_cast<std::uint8_t>(n), p);
      EXPECT_EQ(steps->work(), 0u);
      std::uint32_t calls = 0, sum = 0, largest = 0;
      bool finished = false;
      while (!finished) {
        finished = steps->run(budget);
        ++calls;
        ASSERT_LT(calls, 1000000u);
        EXPECT_EQ(steps->done(), finished);
        sum += steps->last_run_work();
        largest = std::max(largest, steps->last_run_work());
        // The bound a step relies on: the budget, or one piece where a piece is larger.
        ASSERT_LE(steps->last_run_work(), std::max(budget, Registration::max_chunk_work(k)));
        ASSERT_GT(steps->last_run_work(), 0u);  // every call progresses
      }
      EXPECT_EQ(sum, steps->work());
      EXPECT_EQ(steps->work(), total);  // the same pieces, however they are spread
      // Calls are packed: only the last may end before its budget is nearly used, so the
      // count is close to total / budget (each call leaves less than one piece unused).
      if (budget >= Registration::max_chunk_work(k)) {
        EXPECT_LE(calls, total / (budget - Registration::max_chunk_work(k) + 1) + 1);
        EXPECT_LE(largest, budget);
      }
      EXPECT_TRUE(steps->run(budget));  // done stays done, and costs nothing
      EXPECT_EQ(steps->last_run_work(), 0u);
      const RegistrationResult& b = steps->result();
      EXPECT_EQ(a.slot_of, b.slot_of);
      EXPECT_EQ(a.temperatures, b.temperatures);
      EXPECT_EQ(a.converged, b.converged);
      EXPECT_EQ(std::bit_cast<std::uint32_t>(a.final_temperature),
                std::bit_cast<std::uint32_t>(b.final_temperature));
      EXPECT_EQ(std::bit_cast<std::uint32_t>(a.min_assigned_weight),
                std::bit_cast<std::uint32_t>(b.min_assigned_weight));
    }
  }
  auto idle = make();
  EXPECT_FALSE(idle->done());  // nothing started
  EXPECT_FALSE(idle->run(5));
  EXPECT_EQ(idle->last_run_work(), 0u);
  EXPECT_EQ(idle->run(0), false);
}

// The work of a registration grows as k^2 per level (plus k^3 for the factorisation and the
// hardening) and refactoring every level costs more: the meter follows the algorithm.
TEST(Registration, WorkFollowsTheSizeOfTheProblem) {
  if (kMaxAgents < 32) GTEST_SKIP() << "needs kMaxAgents >= 32";
  auto reg = make();
  std::uint32_t previous = 0;
  for (int n : {8, 16, 32}) {
    const Xy x = queue(n), v = v_slots(n);
    reg->solve(x.data(), v.data(), static_cast<std::uint8_t>(n), anchored());
    const std::uint32_t per_level = reg->work() / reg->levels();
    EXPECT_GT(per_level, previous * 3) << n;  // doubling n: at least three times the work
    previous = per_level;
  }
  // A budget of 0 does nothing.
  const Xy x = queue(8), v = v_slots(8);
  reg->start(x.data(), v.data(), 8, anchored());
  EXPECT_FALSE(reg->run(0));
  EXPECT_EQ(reg->work(), 0u);
  EXPECT_FALSE(reg->run(1));
  EXPECT_EQ(reg->work(), 8u);  // one piece, whatever its cost: the first level's set-up
  EXPECT_EQ(reg->stage(), Registration::Stage::Kernel);
}

// The leader's step bound rests on this: at the largest swarm (kMaxAgents - 1 followers
// registered) no piece of work is larger than a step's share, so run() never exceeds it.
// (The TPS update was one piece of 3k^2 + 2(k+3)^2 units, 20 619 at k = 63, above the
// 16 000-unit share; it is now one piece per target and one per side of the solve.)
TEST(Registration, EveryPieceFitsTheLeadersShareAtTheLargestSwarm) {
  const std::uint32_t share = AgentConfig{}.registration_work_per_step;
  for (std::uint32_t k = 2; k < kMaxAgents; ++k) {
    ASSERT_LE(Registration::max_chunk_work(k), share) << k;
  }
  // max_chunk_work is the largest piece a real run does (run(1) does exactly one piece).
  const int n = static_cast<int>(kMaxAgents) - 1;
  const Xy x = queue(n), v = v_slots(n);
  auto reg = make();
  reg->start(x.data(), v.data(), static_cast<std::uint8_t>(n), turn_back_params());
  std::uint32_t largest = 0;
  bool finished = false;
  while (!finished) {
    finished = reg->run(1);
    largest = std::max(largest, reg->last_run_work());
  }
  EXPECT_EQ(largest, Registration::max_chunk_work(static_cast<std::uint32_t>(n)));
}

TEST(Registration, DegenerateInputsStillGiveAPermutation) {
  if (kMaxAgents < 10) GTEST_SKIP() << "needs kMaxAgents >= 10";
  const int n = 10;
  Xy x = queue(n), v = v_slots(n);
  // Two agents on the same spot.
  Xy same = x;
  same[6] = same[4];
  same[7] = same[5];
  EXPECT_TRUE(is_permutation(solve(same, v)));
  EXPECT_TRUE(is_permutation(solve(same, v, unpinned())));
  // Two targets on the same spot, and every point on one spot.
  Xy vv = v;
  vv[8] = vv[10];
  vv[9] = vv[11];
  EXPECT_TRUE(is_permutation(solve(x, vv)));
  const Xy all_same(2 * n, 3.0f);
  EXPECT_TRUE(is_permutation(solve(all_same, all_same, unpinned())));
  EXPECT_TRUE(is_permutation(solve(all_same, v)));
  // NaN, inf and absurd coordinates: replaced, counted, and still a permutation.
  Xy bad = x;
  bad[3] = NAN;
  bad[8] = INFINITY;
  bad[9] = -1.0e30f;
  Xy bad_v = v;
  bad_v[12] = NAN;
  const RegistrationResult r = solve(bad, bad_v);
  EXPECT_TRUE(is_permutation(r));
  EXPECT_EQ(r.non_finite_inputs, 4);
  const Xy all_nan(2 * n, NAN);
  const RegistrationResult rn = solve(all_nan, all_nan, unpinned());
  EXPECT_TRUE(is_permutation(rn));
  EXPECT_EQ(rn.non_finite_inputs, 4 * n);
  // Absurd parameters are sanitised.
  RegistrationParams p;
  p.anneal_rate = NAN;
  p.t_initial = -1e30f;
  p.t_final = 1e30f;
  p.sinkhorn_iterations = 0;
  p.iterations_per_temperature = 0;
  p.lambda = NAN;
  p.regulariser = -1.0f;
  p.anchor = INFINITY;
  EXPECT_TRUE(is_permutation(solve(x, v, p)));
  auto reg = make();
  EXPECT_EQ(reg->solve(nullptr, v.data(), 5, {}).n, 0);
  EXPECT_TRUE(reg->done());
}

TEST(Registration, OutliersAndAnnealedLambdaVariants) {
  const int n = std::min(12, static_cast<int>(kMaxAgents));
  const Xy x = queue(n), v = v_slots(n, 2.0f, 0.0f, 0.05f);
  RegistrationParams out;
  out.outlier_weight = 0.01f;
  EXPECT_TRUE(is_permutation(solve(x, v, out)));
  RegistrationParams chui;
  chui.lambda_anneal = 1.0f;
  EXPECT_TRUE(is_permutation(solve(x, v, chui)));
  RegistrationParams stiff;
  stiff.lambda = 10.0f;
  stiff.iterations_per_temperature = 3;
  EXPECT_TRUE(is_permutation(solve(x, v, stiff)));
}

TEST(Registration, DeterministicToTheBit) {
  const int n = std::min(37, static_cast<int>(kMaxAgents));
  Xy x = queue(n), v = v_slots(n, 55.5f, -12.25f, 2.5f);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] += 0.01f * static_cast<float>((i * 13) % 7);
  for (const RegistrationParams& p : {RegistrationParams{}, unpinned(), anchored()}) {
    auto a = make();
    auto b = make();
    const RegistrationResult ra = a->solve(x.data(), v.data(), static_cast<std::uint8_t>(n), p);
    // b first solves something else: no state leaks from one registration into the next.
    b->solve(v.data(), x.data(), static_cast<std::uint8_t>(n), anchored());
    const RegistrationResult rb = b->solve(x.data(), v.data(), static_cast<std::uint8_t>(n), p);
    EXPECT_EQ(ra.slot_of, rb.slot_of);
    EXPECT_EQ(ra.temperatures, rb.temperatures);
    EXPECT_EQ(ra.converged, rb.converged);
    EXPECT_EQ(std::bit_cast<std::uint32_t>(ra.final_temperature),
              std::bit_cast<std::uint32_t>(rb.final_temperature));
    EXPECT_EQ(std::bit_cast<std::uint32_t>(ra.min_assigned_weight),
              std::bit_cast<std::uint32_t>(rb.min_assigned_weight));
  }
}

TEST(Registration, ScheduleFollowsTheParameters) {
  const int n = std::min(8, static_cast<int>(kMaxAgents));
  const Xy x = queue(n), v = v_slots(n);
  RegistrationParams p;
  p.t_initial = 400.0f;
  p.t_final = 4.0f;
  p.anneal_rate = 0.9f;
  auto reg = make();
  const RegistrationResult& r = reg->solve(x.data(), v.data(), static_cast<std::uint8_t>(n), p);
  // 400 * 0.9^k >= 4 for k = 0..43.
  EXPECT_EQ(r.temperatures, 44);
  EXPECT_NEAR(r.final_temperature, 400.0 * std::pow(0.9, 43), 1e-2);
  EXPECT_TRUE(is_permutation(r));
}

// A pinned digest of the assignments and weights of a few fixed problems: the same bits on
// every compiler, optimisation level and target (the arithmetic is fm:: math with
// -ffp-contract=off). Update kDigest only when the algorithm or its defaults change on purpose.
TEST(Registration, GoldenDigest) {
  if (kMaxAgents < 21) GTEST_SKIP() << "needs kMaxAgents >= 21";
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a
  auto mix = [&h](std::uint32_t v) {
    h ^= v;
    h *= 1099511628211ull;
  };
  auto reg = make();
  for (int n : {5, 8, 13, 21}) {
    Xy x = queue(n);
    for (std::size_t i = 0; i < x.size(); ++i) x[i] += 0.05f * static_cast<float>((i * 7919) % 13);
    const Xy v = v_slots(n, 4.0f, -2.0f, 0.3f);
    for (const RegistrationParams& p : {RegistrationParams{}, unpinned(), anchored()}) {
      const RegistrationResult& r = reg->solve(x.data(), v.data(), static_cast<std::uint8_t>(n), p);
      for (int i = 0; i < n; ++i) mix(r.slot_of[static_cast<std::size_t>(i)]);
      mix(std::bit_cast<std::uint32_t>(r.min_assigned_weight));
      mix(std::bit_cast<std::uint32_t>(r.final_temperature));
    }
  }
  constexpr std::uint64_t kDigest = 0xeb9873f79d29d01bull;
  EXPECT_EQ(h, kDigest) << std::hex << "digest 0x" << h;
}
