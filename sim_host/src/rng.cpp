#include "sim_host/rng.hpp"

#include <cmath>
#include <numbers>

namespace swarm::sim {

namespace {

constexpr std::uint64_t kGolden = 0x9e3779b97f4a7c15ULL;  // 2^64 / phi, odd

// splitmix64 (Steele, Lea, Flood 2014), as Blackman & Vigna recommend for seeding xoshiro.
std::uint64_t splitmix64(std::uint64_t& x) {
  x += kGolden;
  std::uint64_t z = x;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

constexpr std::uint64_t rotl(std::uint64_t x, int k) {
  return (x << k) | (x >> (64 - k));
}

}  // namespace

// Multiplying the stream by an odd constant is a bijection, so two streams of one seed never
// start splitmix64 from the same point. splitmix64's output function is a bijection too, so
// its four consecutive outputs are never all zero: xoshiro's one forbidden state cannot occur.
Rng::Rng(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t x = seed ^ (stream * kGolden);
  for (std::uint64_t& w : s_) w = splitmix64(x);
}

Rng Rng::from_state(const std::array<std::uint64_t, 4>& state) {
  Rng r(0);
  for (std::size_t i = 0; i < 4; ++i) r.s_[i] = state[i];
  return r;
}

// xoshiro256** 1.0 (Blackman & Vigna 2018).
std::uint64_t Rng::next_u64() {
  const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
  const std::uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return result;
}

double Rng::uniform() {
  // The top 53 bits scaled by 2^-53: every value k * 2^-53, k in [0, 2^53), equally likely.
  return static_cast<double>(next_u64() >> 11) * 0x1.0p-53;
}

double Rng::uniform(double lo, double hi) {
  const double r = lo + (hi - lo) * uniform();
  // lo + (hi - lo) * u can round up to hi; keep the interval half open.
  return r < hi ? r : std::nextafter(hi, lo);
}

std::uint64_t Rng::below(std::uint64_t n) {
  if (n == 0) return 0;
  // 2^64 mod n: rejecting the raw values below it leaves a multiple of n values, so every
  // residue is equally likely. The loop runs more than once with probability < n / 2^64.
  const std::uint64_t threshold = (0 - n) % n;
  for (;;) {
    const std::uint64_t r = next_u64();
    if (r >= threshold) return r % n;
  }
}

double Rng::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  // Box-Muller. u1 in (0, 1] so that the logarithm is finite.
  const double u1 = 1.0 - uniform();
  const double u2 = uniform();
  const double r = std::sqrt(-2.0 * std::log(u1));
  const double theta = 2.0 * std::numbers::pi * u2;
  spare_ = r * std::sin(theta);
  has_spare_ = true;
  return r * std::cos(theta);
}

}  // namespace swarm::sim
