#pragma once
// Summary statistics of a long series of non-negative values (a follow distance, every tick
// of a run of up to 100 000 s) in memory that does not grow with the number of values:
//   - count, min, max and mean exactly;
//   - quantiles from a histogram with logarithmic buckets (the DDSketch of Masson, Rim and
//     Lee, VLDB 2019): bucket i holds the values in (gamma^(i-1), gamma^i], gamma =
//     (1 + a) / (1 - a), and stands for 2 gamma^i / (gamma + 1), which is within the relative
//     accuracy a of every value in it. Values below kSmallest share one bucket that stands for
//     0 (absolute error below kSmallest).
// quantile(q) interpolates linearly between the two order statistics around rank q (n - 1),
// as numpy's default does; each of the two is within a (relative) or kSmallest (absolute) of
// the exact one, so the quantile is too. Rank 0 and rank n - 1 are the exact min and max.
// Memory: one 8-byte count per bucket between the smallest and the largest value seen (plus
// 256 either side), about ln(max / min) / (2 a) buckets: 3 500 (28 KB) for values between 3 m
// and 60 m, at most 16 600 (133 KB) for 1 mm to 10 km, however many values.
#include <cstdint>
#include <limits>
#include <vector>

namespace swarm::sim {

class StreamingStats {
 public:
  static constexpr double kRelativeAccuracy = 5e-4;
  static constexpr double kSmallest = 1e-3;

  void add(double v);

  std::uint64_t count() const { return n_; }
  double min() const { return min_; }
  double max() const { return max_; }
  double mean() const { return n_ == 0 ? 0.0 : sum_ / static_cast<double>(n_); }
  double quantile(double q) const;  // q in [0, 1]; 0 without values

  std::size_t buckets() const { return counts_.size(); }
  std::size_t memory_bytes() const { return counts_.capacity() * sizeof(std::uint64_t); }

 private:
  double order_statistic(std::uint64_t rank) const;  // the rank-th smallest (0-based)

  std::uint64_t n_ = 0;
  double sum_ = 0.0;  // Kahan-compensated, so that the mean of 10^8 values stays exact
  double sum_carry_ = 0.0;
  double min_ = std::numeric_limits<double>::infinity();
  double max_ = -std::numeric_limits<double>::infinity();
  std::uint64_t small_ = 0;            // values below kSmallest
  std::int64_t first_ = 0;             // bucket index of counts_[0]
  std::vector<std::uint64_t> counts_;  // buckets first_ .. first_ + size - 1
};

}  // namespace swarm::sim
