#pragma once
// Our own seeded generator: the standard library's distributions differ between
// implementations, so every random number of a run comes from here.
#include <cstdint>

namespace swarm::sim {

// xoshiro256** seeded through splitmix64 (Blackman & Vigna).
class Rng {
 public:
  explicit Rng(std::uint64_t seed, std::uint64_t stream = 0);
  std::uint64_t next_u64();
  double uniform();                       // [0, 1), 53 bits
  double uniform(double lo, double hi);   // [lo, hi)
  std::uint64_t below(std::uint64_t n);   // [0, n), unbiased (n > 0)
  double normal();                        // standard normal (Box-Muller, our own)

 private:
  std::uint64_t s_[4];
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace swarm::sim
