#pragma once
// Our own seeded generator: the standard library's distributions differ between
// implementations, so every random number of a run comes from here.
#include <array>
#include <cstdint>

namespace swarm::sim {

// xoshiro256** seeded through splitmix64 (Blackman & Vigna).
class Rng {
 public:
  explicit Rng(std::uint64_t seed, std::uint64_t stream = 0);
  // A generator in exactly this xoshiro256** state (not all zero), bypassing the seeding:
  // lets a test check the core against the reference sequence.
  static Rng from_state(const std::array<std::uint64_t, 4>& state);
  std::uint64_t next_u64();
  double uniform();                      // [0, 1), 53 bits
  double uniform(double lo, double hi);  // [lo, hi)
  std::uint64_t below(std::uint64_t n);  // [0, n), unbiased (n > 0; below(0) returns 0)
  double normal();  // standard normal (Box-Muller, our own); draws come in pairs, the
                    // second is cached for the next call

 private:
  std::uint64_t s_[4];
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace swarm::sim
